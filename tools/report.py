#!/usr/bin/python3
"""A static HTML report of datnav evaluations, viewable from disk (no server).

  python3 tools/report.py --scenes LIB --out DIR NAME=RESULTS.jsonl[,SEED2.jsonl...] ...
        [--train RUN ...] [--no-videos] [--render-size 300] [--detector SPEC] [--datnav BIN]

DIR/index.html holds the metrics table of every run (SR, SPL, SNE for ALL and
L* >= 5, from `datnav metrics --json`; mean +- std over a run's files), the
plots of tools/plot.py, a gallery with a trajectory figure (`datnav show`) of
one success and one failure per run, each linked to its video (`datnav
video`), and the exact commands and versions that made them. Pictures and
videos live beside the page under DIR/img and DIR/video; every link is
relative. Bad input gives one message and exit status 1; the page is written
last (atomically), so a failed report leaves no index.html.
"""
import argparse
import html
import json
import math
import os
import shlex
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
METRIC_COLUMNS = [("all", "SR"), ("all", "SPL"), ("all", "SNE"), ("L>=5", "SR"), ("L>=5", "SPL"),
                  ("L>=5", "SNE"), ("all", "episodes"), ("all", "mean_length")]


class ReportError(Exception):
    pass


class Commands:
    """Runs commands, keeping each one for the page."""

    def __init__(self):
        self.run_list = []

    def run(self, argv, env=None):
        self.run_list.append(" ".join(shlex.quote(a) for a in argv))
        try:
            p = subprocess.run(argv, capture_output=True, text=True, env=env)
        except OSError as e:
            raise ReportError(f"{argv[0]}: cannot be run: {e.strerror}")
        if p.returncode != 0:
            message = (p.stderr.strip().splitlines() or [f"exit {p.returncode}"])[-1]
            raise ReportError(message.removeprefix("datnav: ").removeprefix("plot: "))
        return p.stdout


def parse_run(text):
    name, sep, files = text.partition("=")
    if not sep or not name or not files:
        raise ReportError(f"run \"{text}\": expected NAME=results.jsonl[,more.jsonl]")
    if not name.replace("_", "").replace("-", "").isalnum():
        raise ReportError(f"run name \"{name}\": letters, digits, - and _ only")
    return name, files.split(",")


def read_records(path):
    records = []
    try:
        with open(path) as f:
            for i, line in enumerate(f, start=1):
                if line.strip():
                    try:
                        records.append(json.loads(line))
                    except ValueError:
                        raise ReportError(f"{path}:{i}: malformed result line")
    except OSError as e:
        raise ReportError(f"{path}: cannot be read: {e.strerror}")
    return records


def fmt(value, key):
    """SR, SPL and SNE in percent with two decimals, as datnav table prints them."""
    if key == "episodes":
        return str(int(value))
    if key == "mean_length":
        return f"{value:.2f}"
    return f"{100 * value:.2f}"


def cell(values, key):
    """The table cell of a run: one file's value, or mean +- std over its files."""
    if len(values) == 1:
        return fmt(values[0], key)
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))
    return f"{fmt(m, key)} &plusmn; {fmt(s, key)}"


def build(args):
    cmd = Commands()
    datnav = args.datnav
    out = args.out
    if not os.path.isdir(args.scenes):
        raise ReportError(f"{args.scenes}: scene folder not found")
    for sub in ("", "img", "video", "plots"):
        try:
            os.makedirs(os.path.join(out, sub), exist_ok=True)
        except OSError as e:
            raise ReportError(f"{os.path.join(out, sub)}: cannot be created: {e.strerror}")
    runs = [parse_run(t) for t in args.runs]
    version = cmd.run([datnav, "version"]).strip()

    rows = []
    for name, files in runs:
        metrics = [json.loads(cmd.run([datnav, "metrics", f, "--json"])) for f in files]
        rows.append((name, files, metrics))

    env = dict(os.environ, DATNAV=datnav)
    plot = [sys.executable, os.path.join(HERE, "plot.py")]
    cmd.run(plot + ["results"] + args.runs + ["--out-dir", os.path.join(out, "plots"),
                                               "--datnav", datnav], env=env)
    plots = ["plots/sr_spl_by_category.png", "plots/sr_spl_by_room_type.png",
             "plots/sr_by_lstar.png"]
    if args.train:
        cmd.run(plot + ["curves"] + args.train + ["--out", os.path.join(out, "plots", "curves.png")])
        plots.insert(0, "plots/curves.png")

    gallery = []  # (run, kind, episode id, caption, png, mp4 or None)
    used_scenes = set()  # the gallery draws its episodes from as many rooms as it can
    for name, files, _ in rows:
        records = sorted(read_records(files[0]), key=lambda r: r["episode_id"])
        for kind, want in (("success", True), ("failure", False)):
            matching = [r for r in records if bool(r["success"]) == want]
            chosen = next((r for r in matching if r["scene_id"] not in used_scenes),
                          matching[0] if matching else None)
            if chosen is not None:
                used_scenes.add(chosen["scene_id"])
            if chosen is None:
                gallery.append((name, kind, None, f"no {kind} in {files[0]}", None, None))
                continue
            eid = chosen["episode_id"]
            png = f"img/{name}_{kind}.png"
            cmd.run([datnav, "show", files[0], "--scenes", args.scenes, "--episode", eid,
                     "--detector", args.detector, "--render-size", str(args.render_size),
                     "--out", os.path.join(out, png)])
            mp4 = None
            if args.videos:
                mp4 = f"video/{name}_{kind}.mp4"
                cmd.run([datnav, "video", files[0], "--scenes", args.scenes, "--episode", eid,
                         "--size", str(args.video_size), "--render-size", str(args.render_size),
                         "--detector", args.detector, "--out", os.path.join(out, mp4)])
            caption = (f"{chosen['object_category']} in {chosen['scene_id']}: L {chosen['L']}, "
                       f"L* {chosen['L_star']}")
            gallery.append((name, kind, eid, caption, png, mp4))

    page = render_page(rows, plots, gallery, cmd.run_list, version)
    tmp = os.path.join(out, f".index.html.tmp.{os.getpid()}")
    try:
        with open(tmp, "w") as f:
            f.write(page)
        os.replace(tmp, os.path.join(out, "index.html"))
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise ReportError(f"{os.path.join(out, 'index.html')}: cannot be written: {e.strerror}")
    return os.path.join(out, "index.html")


def render_page(rows, plots, gallery, commands, version):
    e = html.escape
    head = "".join(f"<th>{e(k)}{'' if k in ('episodes', 'mean_length') else ' (%)'}<br>"
                   f"<small>{e(part)}</small></th>" for part, k in METRIC_COLUMNS)
    body = []
    for name, files, metrics in rows:
        cells = []
        for part, key in METRIC_COLUMNS:
            values = [m[part][key] for m in metrics]
            cells.append(f'<td data-run="{e(name)}" data-part="{e(part)}" data-key="{e(key)}">'
                         f"{cell(values, key)}</td>")
        files_text = ", ".join(e(os.path.basename(f)) for f in files)
        body.append(f"<tr><th>{e(name)}<br><small>{files_text}</small></th>{''.join(cells)}</tr>")
    plot_html = "".join(f'<figure><img src="{e(p)}" alt="{e(p)}"></figure>' for p in plots)
    tiles = []
    for name, kind, eid, caption, png, mp4 in gallery:
        if png is None:
            tiles.append(f'<figure class="tile"><figcaption>{e(name)} {e(kind)}: '
                         f"{e(caption)}</figcaption></figure>")
            continue
        link = f' &middot; <a href="{e(mp4)}">video</a>' if mp4 else ""
        tiles.append(f'<figure class="tile"><a href="{e(png)}"><img src="{e(png)}" '
                     f'alt="{e(name)} {e(kind)}"></a><figcaption><b>{e(name)}</b> {e(kind)}: '
                     f"episode {e(eid)}, {e(caption)}{link}</figcaption></figure>")
    command_text = e("\n".join(commands))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>datnav report</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; background: #fff; }}
table {{ border-collapse: collapse; }} th, td {{ border: 1px solid #bbb; padding: 4px 8px; }}
td {{ text-align: right; font-variant-numeric: tabular-nums; }}
figure {{ display: inline-block; margin: 0.5em; vertical-align: top; }}
figure img {{ max-width: 600px; border: 1px solid #ddd; }}
.tile img {{ max-width: 420px; }} .tile figcaption {{ max-width: 420px; }}
pre {{ background: #f4f4f4; padding: 1em; overflow-x: auto; font-size: 85%; }}
</style></head><body>
<h1>datnav report</h1>
<p>{e(version)}. SR, SPL and SNE as defined in docs/design.md (SNE at the detector's first sight);
L&ge;5: episodes with L* &ge; 5. A run with several result files (seeds) shows mean &plusmn; std.</p>
<h2>Metrics</h2>
<table id="metrics"><tr><th>run</th>{head}</tr>
{chr(10).join(body)}
</table>
<h2>Plots</h2>
{plot_html}
<h2>Trajectories</h2>
<p>Path arrows blue before the agent first saw the target (detector), orange after; target
outlined in red; goal positions shaded green.</p>
{''.join(tiles)}
<h2>Commands</h2>
<pre>{command_text}</pre>
</body></html>
"""


def main():
    default_datnav = os.environ.get("DATNAV", os.path.join(HERE, "..", "build", "tools", "datnav"))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", metavar="NAME=RESULTS.jsonl[,...]")
    parser.add_argument("--scenes", required=True, help="the scene library of the runs")
    parser.add_argument("--out", required=True, help="report folder (index.html, img/, video/)")
    parser.add_argument("--train", nargs="*", default=[], metavar="RUN",
                        help="training folders (RUN/log.csv) for the curves")
    parser.add_argument("--no-videos", dest="videos", action="store_false")
    parser.add_argument("--render-size", type=int, default=300,
                        help="the eval runs' --size (the detector boxes of the videos)")
    parser.add_argument("--video-size", type=int, default=300)
    parser.add_argument("--detector", default="oracle",
                        help="the eval runs' --detector: figures and videos draw its boxes")
    parser.add_argument("--datnav", default=default_datnav, help="datnav binary (default $DATNAV)")
    args = parser.parse_args()
    try:
        page = build(args)
    except ReportError as err:
        print(f"report: {err}", file=sys.stderr)
        return 1
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
