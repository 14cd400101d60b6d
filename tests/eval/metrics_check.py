#!/usr/bin/env python3
"""Independent implementation of datnav's metric formulas (docs/design.md), standard
library only. Usage: metrics_check.py METRICS_JSON RESULTS.jsonl...
Exits non-zero when any figure differs from datnav's by more than 1e-9."""
import json
import sys


def load(files):
    records, seen = [], set()
    for f in files:
        for line in open(f):
            if line.strip():
                r = json.loads(line)
                if r["episode_id"] not in seen:
                    seen.add(r["episode_id"])
                    records.append(r)
    return records


def metric_set(rs):
    n = len(rs)
    if n == 0:
        return {"episodes": 0, "SR": 0.0, "SPL": 0.0, "SNE": 0.0, "SNE_gt": 0.0, "mean_length": 0.0}
    sr = sum(1.0 for r in rs if r["success"]) / n
    spl = sum((r["L_star"] / max(r["L"], r["L_star"])) for r in rs if r["success"]) / n
    def sne(key):
        total = 0.0
        for r in rs:
            if r["success"]:
                nav = r["L"] - r[key] if r[key] >= 0 else r["L"]
                total += r["L"] / (nav + 1)
        return total / n
    return {"episodes": n, "SR": sr, "SPL": spl, "SNE": sne("seen_step_detector"),
            "SNE_gt": sne("seen_step_gt"), "mean_length": sum(r["L"] for r in rs) / n}


def phase(rs, key):
    n = len(rs)
    search = navigate = 0
    s_act = s_rot = n_act = n_rot = 0
    seen_n = seen_ok = 0
    for r in rs:
        seen = r[key]
        cut = min(seen, r["L"]) if seen >= 0 else r["L"]
        search += cut
        navigate += r["L"] - cut
        if seen >= 0:
            seen_n += 1
            seen_ok += 1 if r["success"] else 0
        for i, a in enumerate(r["actions"]):
            rot = a in ("RotateLeft", "RotateRight")
            if i < cut:
                s_act += 1
                s_rot += rot
            else:
                n_act += 1
                n_rot += rot
    return {
        "path_length_all": sum(r["L"] for r in rs) / n,
        "path_length_search": search / n,
        "path_length_navigate": navigate / n,
        "success_rate_all": sum(1 for r in rs if r["success"]) / n,
        "success_rate_seen": seen_ok / seen_n if seen_n else 0.0,
        "seen_episodes": seen_n,
        "rotation_rate_search": s_rot / s_act if s_act else 0.0,
        "rotation_rate_navigate": n_rot / n_act if n_act else 0.0,
        "lost_after_sight": lost_after_sight(rs),
    }


def lost_after_sight(rs):
    """Share of successes whose detector lost the target after its first sight; -1 unknown."""
    if any("lost_step_detector" not in r for r in rs):
        return -1.0
    wins = [r for r in rs if r["success"]]
    return sum(1 for r in wins if r["lost_step_detector"] >= 0) / len(wins) if wins else 0.0


def compare(name, mine, theirs, failures):
    for k, v in mine.items():
        if abs(v - theirs[k]) > 1e-9:
            failures.append(f"{name}.{k}: python {v!r} vs datnav {theirs[k]!r}")


def main():
    datnav = json.load(open(sys.argv[1]))
    rs = load(sys.argv[2:])
    failures = []
    compare("all", metric_set(rs), datnav["all"], failures)
    compare("L>=5", metric_set([r for r in rs if r["L_star"] >= 5]), datnav["L>=5"], failures)
    compare("phase_ground_truth", phase(rs, "seen_step_gt"), datnav["phase_ground_truth"], failures)
    compare("phase_detector", phase(rs, "seen_step_detector"), datnav["phase_detector"], failures)
    for t in sorted({r["room_type"] for r in rs}):
        compare("by_room_type." + t, metric_set([r for r in rs if r["room_type"] == t]), datnav["by_room_type"][t], failures)
    for c in sorted({r["object_category"] for r in rs}):
        compare("by_category." + c, metric_set([r for r in rs if r["object_category"] == c]), datnav["by_category"][c],
                failures)
    for f in failures:
        print("MISMATCH", f)
    print(f"checked {len(rs)} episodes: {'ok' if not failures else str(len(failures)) + ' mismatches'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
