"""Exits non-zero unless two reproduction folders hold the same records.

    same_records.py DIR_A DIR_B COUNT RUN...

For each RUN (e.g. dat-seed1), DIR/results/RUN.jsonl of both folders must hold
COUNT records and the same ones, in any order. The "agent" field names the
checkpoint by path and the run id hashes it, so both are left out.
"""
import json
import os
import sys


def rows(folder, run):
    out = []
    with open(os.path.join(folder, "results", run + ".jsonl")) as f:
        for line in f:
            r = json.loads(line)
            r.pop("agent", None)
            r.pop("run", None)
            out.append(r)
    return sorted(out, key=lambda r: r["episode_id"])


def main():
    a, b, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    for run in sys.argv[4:]:
        ra, rb = rows(a, run), rows(b, run)
        if len(ra) != count or ra != rb:
            first = [(x, y) for x, y in zip(ra, rb) if x != y][:1]
            sys.exit(f"{run}: {len(ra)} and {len(rb)} records (expected {count}); first difference {first}")


main()
