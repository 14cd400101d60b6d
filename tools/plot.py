#!/usr/bin/python3
"""Plots of datnav runs (Debian's python3-matplotlib, no display needed).

  python3 tools/plot.py curves RUN [RUN ...] --out curves.png
      training curves from RUN/log.csv (datnav train): loss, entropy, training
      success and validation SR against environment steps, one line per run;
      for detector runs (datnav train-detector: epoch, train_loss, val_loss)
      the training and validation loss against epochs.
  python3 tools/plot.py results NAME=R.jsonl[,R2.jsonl...] [NAME=...] --out-dir DIR
      SR and SPL by target category and by room type (bar charts, the runs side
      by side, mean +- std over the files of a run, i.e. its seeds), and SR
      against L* buckets; the SR/SPL figures are `datnav metrics --json`'s.

  python3 tools/plot.py memory TABLE.csv [--speed SPEED.csv] --out memory.png
      the memory figure from `datnav table --kind memory --format csv`: SR, SPL
      and SNE on L >= 5 paths, ALL SR, the memory an agent reads and the
      training steps/s against the stored nodes L, one line per stored feature
      (TOMG, object, image), a red star on the best choice of each panel. The
      table's steps/s are each training's own rate as it ran; --speed takes
      them instead from tools/memory-speed.sh's CSV (every row measured one at
      a time on a quiet machine).

--print writes the plotted numbers to stdout. Bad input (a missing or
malformed file) gives one message naming it and exit status 1.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# L* buckets of the SR-vs-L* plot: [low, high] actions, Done included.
LSTAR_BUCKETS = [(1, 4), (5, 9), (10, 14), (15, 19), (20, 10**9)]


class InputError(Exception):
    pass


def bucket_name(low, high):
    return f"{low}+" if high >= 10**9 else f"{low}-{high}"


DETECTOR_COLUMNS = {"epoch", "train_loss", "val_loss"}


def log_path(run):
    # A run folder holding log.csv, or a log file itself (models/detector-cpu.log.csv).
    return run if run.endswith(".csv") and os.path.isfile(run) else os.path.join(run, "log.csv")


def read_rows(path):
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: cannot be read: {e.strerror}")


def is_detector_log(run):
    rows = read_rows(log_path(run))
    return bool(rows) and DETECTOR_COLUMNS.issubset(rows[0].keys())


def read_detector_log(run):
    path = log_path(run)
    rows = read_rows(path)
    out = {k: [] for k in DETECTOR_COLUMNS}
    for i, row in enumerate(rows, start=2):
        try:
            for k in DETECTOR_COLUMNS:
                out[k].append(float(row[k]))
        except (TypeError, ValueError):
            raise InputError(f"{path}:{i}: malformed number")
    return out


def plot_detector_curves(runs, out, show):
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for run in runs:
        log = read_detector_log(run)
        label = os.path.basename(os.path.normpath(run))
        for key, style in (("train_loss", "-"), ("val_loss", "--")):
            ax.plot(log["epoch"], log[key], style, marker="o", ms=3, label=f"{label} {key}")
            if show:
                print(f"{label} {key}: {len(log[key])} points, last {log[key][-1]:.4f}")
    ax.set_title("detector loss (focal + log-box L1)")
    ax.set_xlabel("epoch")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out)


def read_log(run):
    path = log_path(run)
    rows = read_rows(path)
    need = {"env_steps", "loss", "entropy", "episode_success", "validation_sr"}
    if not rows or not need.issubset(rows[0].keys()):
        raise InputError(f"{path}: not a datnav training log (columns {', '.join(sorted(need))})")
    out = {k: [] for k in need}
    for i, row in enumerate(rows, start=2):
        try:
            for k in need:
                out[k].append(float(row[k]))
        except (TypeError, ValueError):
            raise InputError(f"{path}:{i}: malformed number")
    return out


def plot_curves(runs, out, show):
    detector = [is_detector_log(r) for r in runs]
    if any(detector):
        if not all(detector):
            raise InputError("curves: give either datnav train runs or train-detector runs, not both")
        return plot_detector_curves(runs, out, show)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    panels = [("loss", "loss", False), ("entropy", "policy entropy", False),
              ("episode_success", "training success", True),
              ("validation_sr", "validation SR", True)]
    for run in runs:
        log = read_log(run)
        label = os.path.basename(os.path.normpath(run))
        for ax, (key, title, skip_missing) in zip(axes.flat, panels):
            xs, ys = [], []
            for x, y in zip(log["env_steps"], log[key]):
                if skip_missing and y < 0:  # -1: not measured at this update
                    continue
                xs.append(x)
                ys.append(y)
            ax.plot(xs, ys, marker="o" if key == "validation_sr" else None, ms=3, label=label)
            ax.set_title(title)
            ax.set_xlabel("environment steps")
            if show:
                last = f"{ys[-1]:.4f}" if ys else "none"
                print(f"{label} {key}: {len(ys)} points, last {last}")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, out)


def save(fig, out):
    # Written beside the target and renamed when complete: no partial PNG.
    tmp = f"{out}.tmp.{os.getpid()}"
    try:
        fig.savefig(tmp, dpi=110, format="png")
        os.replace(tmp, out)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise InputError(f"{out}: cannot be written: {e.strerror}")
    finally:
        plt.close(fig)


def read_records(path):
    records = []
    try:
        with open(path) as f:
            for i, line in enumerate(f, start=1):
                if not line.strip():
                    continue
                try:
                    r = json.loads(line)
                    records.append((bool(r["success"]), int(r["L"]), int(r["L_star"])))
                except (ValueError, KeyError, TypeError):
                    raise InputError(f"{path}:{i}: malformed result line")
    except OSError as e:
        raise InputError(f"{path}: cannot be read: {e.strerror}")
    return records


def metrics_of(datnav, path):
    try:
        p = subprocess.run([datnav, "metrics", path, "--json"], capture_output=True, text=True)
    except OSError as e:
        raise InputError(f"{datnav}: cannot be run: {e.strerror}")
    if p.returncode != 0:
        raise InputError(p.stderr.strip().removeprefix("datnav: ") or f"{path}: datnav metrics failed")
    return json.loads(p.stdout)


def mean_std(values):
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def parse_run(text):
    name, sep, files = text.partition("=")
    if not sep or not name or not files:
        raise InputError(f"run \"{text}\": expected NAME=results.jsonl[,more.jsonl]")
    return name, files.split(",")


def bars(ax, groups, runs, key, title):
    width = 0.8 / max(len(runs), 1)
    for i, (name, per_group) in enumerate(runs):
        xs = [g + (i - (len(runs) - 1) / 2) * width for g in range(len(groups))]
        means = [per_group.get(g, (float("nan"), 0))[0] for g in groups]
        stds = [per_group.get(g, (0, 0))[1] for g in groups]
        ax.bar(xs, means, width, yerr=stds, capsize=2, label=name)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups, rotation=45, ha="right", fontsize=8)
    ax.set_ylim(0, 1)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)


def plot_results(run_texts, out_dir, datnav, show):
    runs = [parse_run(t) for t in run_texts]
    if not os.path.isdir(out_dir):
        raise InputError(f"{out_dir}: is not a folder")
    written = []
    for breakdown, title in (("by_category", "category"), ("by_room_type", "room type")):
        per_run = {"SR": [], "SPL": []}
        groups = set()
        for name, files in runs:
            metrics = [metrics_of(datnav, f) for f in files]
            for m in metrics:
                groups.update(m[breakdown].keys())
            for key in per_run:
                per_group = {}
                for g in sorted(groups):
                    values = [m[breakdown][g][key] for m in metrics if g in m[breakdown]]
                    if values:
                        per_group[g] = mean_std(values)
                per_run[key].append((name, per_group))
        groups = sorted(groups)
        fig, axes = plt.subplots(1, 2, figsize=(max(8, 0.5 * len(groups) + 4), 4),
                                 constrained_layout=True)
        for ax, key in zip(axes, ("SR", "SPL")):
            bars(ax, groups, per_run[key], key, f"{key} by {title}")
        out = os.path.join(out_dir, f"sr_spl_{breakdown}.png")
        save(fig, out)
        written.append(out)
        if show:
            for key in ("SR", "SPL"):
                for name, per_group in per_run[key]:
                    for g in groups:
                        if g in per_group:
                            print(f"{name} {key} {breakdown} {g}: {per_group[g][0]:.4f}")
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    labels = [bucket_name(lo, hi) for lo, hi in LSTAR_BUCKETS]
    for name, files in runs:
        records = [r for f in files for r in read_records(f)]
        srs = []
        for lo, hi in LSTAR_BUCKETS:
            inside = [s for s, _, lstar in records if lo <= lstar <= hi]
            srs.append(sum(inside) / len(inside) if inside else float("nan"))
            if show:
                sr = f"{srs[-1]:.4f}" if inside else "none"
                print(f"{name} SR L* {bucket_name(lo, hi)}: {sr} ({len(inside)} episodes)")
        ax.plot(labels, srs, marker="o", label=name)
    ax.set_xlabel("L* (optimal actions)")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out = os.path.join(out_dir, "sr_by_lstar.png")
    save(fig, out)
    written.append(out)
    for w in written:
        print(f"wrote {w}")


MEMORY_PANELS = [("L>=5 SR", "SR, L>=5 (%)", max), ("L>=5 SPL", "SPL, L>=5 (%)", max),
                 ("L>=5 SNE", "SNE, L>=5 (%)", max), ("ALL SR", "SR, ALL (%)", max),
                 ("KiB/agent", "memory per agent (KiB)", min),
                 ("Train steps/s", "training env steps/s", max)]


def read_memory_table(path):
    """{feature: {L: {column: (mean, sd)}}} from a memory table CSV."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}")
    if not rows or "Memory" not in rows[0]:
        raise InputError(f"{path}: not a memory table (datnav table --kind memory --format csv)")
    table = {}
    for row in rows:
        name = row["Memory"]
        parts = name.split(" ")
        if len(parts) != 3 or not parts[1].isdigit() or parts[2] != "nodes":
            raise InputError(f"{path}: row '{name}' is not 'FEATURE N nodes'")
        feature, length = parts[0], parts[1]
        cells = {}
        for column, _, _ in MEMORY_PANELS:
            mean, sd = row.get(column + " mean", ""), row.get(column + " sd", "")
            if mean in ("", None):
                continue  # a row not run yet, or no figure
            try:
                cells[column] = (float(mean), float(sd) if sd else 0.0)
            except ValueError:
                raise InputError(f"{path}: row '{name}': bad number '{mean}' in {column}")
        table.setdefault(feature, {})[int(length)] = cells
    return table


SPEED_COLUMNS = ["feature", "L", "variant", "from", "updates", "env_steps", "seconds",
                 "steps_per_s"]


def read_speed(path):
    """{feature label: {L: steps/s}} from tools/memory-speed.sh's CSV."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            header = reader.fieldnames or []
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}")
    if header != SPEED_COLUMNS or not rows:
        raise InputError(f"{path}: not a speed table of tools/memory-speed.sh (header "
                         f"{','.join(SPEED_COLUMNS)} and at least one row)")
    labels = {key: label for key, label, _ in STORED_FEATURES}
    speed = {}
    for n, row in enumerate(rows, start=2):
        try:
            label, length, rate = labels[row["feature"]], int(row["L"]), float(row["steps_per_s"])
        except (KeyError, ValueError, TypeError):
            raise InputError(f"{path}:{n}: bad row (feature tomg/object/image, L an integer, "
                             f"steps_per_s a number)")
        if not rate > 0:
            raise InputError(f"{path}:{n}: steps_per_s must be positive")
        speed.setdefault(label, {})[length] = rate
    return speed


# The stored features of the memory figure: memory-speed.sh's key, the
# table's label and one colour in every panel.
STORED_FEATURES = [("tomg", "TOMG", "C0"), ("object", "Object", "C1"), ("image", "Image", "C2")]
FEATURE_COLOURS = {label: colour for _, label, colour in STORED_FEATURES}


def colour_of(feature):
    return FEATURE_COLOURS.get(feature, "C3")


def plot_memory(path, out, show, speed_path=None):
    table = read_memory_table(path)
    title_of = {}
    if speed_path:
        for feature, by_length in table.items():
            for cells in by_length.values():
                cells.pop("Train steps/s", None)
        for feature, by_length in read_speed(speed_path).items():
            for length, rate in by_length.items():
                table.setdefault(feature, {}).setdefault(length, {})["Train steps/s"] = (rate, 0.0)
        title_of["Train steps/s"] = "training env steps/s (one at a time)"
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    for ax, (column, title, best) in zip(axes.flat, MEMORY_PANELS):
        title = title_of.get(column, title)
        points = []
        for feature, by_length in table.items():
            xs = sorted(l for l in by_length if column in by_length[l])
            if not xs:
                continue
            ys = [by_length[l][column][0] for l in xs]
            es = [by_length[l][column][1] for l in xs]
            ax.errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=feature,
                        color=colour_of(feature))
            points += [(y, x, feature) for x, y in zip(xs, ys)]
            if show:
                for x, y, e in zip(xs, ys, es):
                    print(f"{column}\t{feature}\tL={x}\t{y:.4f}\t{e:.4f}")
        if points:
            y, x, _ = best(points)
            ax.plot([x], [y], marker="*", color="red", markersize=16, linestyle="none")
        if column == "KiB/agent":
            ax.set_yscale("log")
        ax.set_title(title)
        ax.set_xlabel("stored nodes L")
        ax.grid(alpha=0.3)
    # One legend for every feature drawn anywhere (a panel may lack one).
    handles = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    order = [f for f in FEATURE_COLOURS if f in handles] + sorted(
        f for f in handles if f not in FEATURE_COLOURS)
    if order:
        axes.flat[0].legend([handles[f] for f in order], order)
    fig.suptitle("Navigation thinking's memory: stored feature and length (red star: best choice)")
    save(fig, out)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default_datnav = os.environ.get("DATNAV", os.path.join(here, "..", "build", "tools", "datnav"))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("curves", help="training curves from RUN/log.csv")
    c.add_argument("runs", nargs="+", metavar="RUN")
    c.add_argument("--out", required=True, help="output PNG")
    c.add_argument("--print", action="store_true", dest="show")
    r = sub.add_parser("results", help="SR/SPL bars and SR against L*")
    r.add_argument("runs", nargs="+", metavar="NAME=RESULTS.jsonl[,...]")
    r.add_argument("--out-dir", required=True)
    r.add_argument("--datnav", default=default_datnav, help="datnav binary (default $DATNAV)")
    r.add_argument("--print", action="store_true", dest="show")
    m = sub.add_parser("memory", help="the memory figure from a memory table CSV")
    m.add_argument("table", metavar="TABLE.csv")
    m.add_argument("--speed", metavar="SPEED.csv",
                   help="the steps/s panel from tools/memory-speed.sh's CSV instead of the table")
    m.add_argument("--out", required=True, help="output PNG")
    m.add_argument("--print", action="store_true", dest="show")
    args = parser.parse_args()
    try:
        if args.command == "curves":
            plot_curves(args.runs, args.out, args.show)
            print(f"wrote {args.out}")
        elif args.command == "memory":
            plot_memory(args.table, args.out, args.show, args.speed)
            print(f"wrote {args.out}")
        else:
            plot_results(args.runs, args.out_dir, args.datnav, args.show)
    except InputError as e:
        print(f"plot: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
