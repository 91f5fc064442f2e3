#!/usr/bin/env python3
"""Sweeps the boxing analysis's two clustering thresholds on one take and plots the graph sizes.

Runs `crowdctl boxing analyze TAKE --json --no-figures` once per threshold value and writes
  OUT.csv  one row per run: which threshold was swept, its value (per posture joint in rad, or
           per body height), the resolved threshold, and the Fat Node / intentional node /
           Fat Edge / repeated-edge (>= 2 actions) / action-group counts and CI
  OUT.svg  the counts against each threshold, the default marked (plain SVG, no plotting library)
The posture threshold is swept with the action threshold at its default, then the action
threshold with the posture threshold at its default. docs/boxing.md ("Choosing the thresholds")
reads the defaults off the plateaus of these curves on Boxing_Toes.bvh.

Usage: scripts/boxing_sweep.py TAKE.bvh [--out docs/figures/boxing_threshold_sweep]
       [--crowdctl build/tools/crowdctl]
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

POSTURE_PER_JOINT = [0.1, 0.125, 0.15, 0.175, 0.2, 0.225, 0.25, 0.275, 0.3, 0.325, 0.35, 0.375,
                     0.4, 0.45, 0.5, 0.6]  # rad per posture joint
ACTION_PER_HEIGHT = [0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.18, 0.2, 0.25, 0.3]  # x height
DEFAULT_POSTURE, DEFAULT_ACTION = 0.3, 0.12


SCRATCH = tempfile.mkdtemp(prefix="boxing_sweep_")  # the command's report goes here


def analyze(crowdctl, take, extra):
    cmd = [crowdctl, "boxing", "analyze", take, "--json", "--no-figures", "--out",
           SCRATCH] + extra
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"boxing_sweep.py: {' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    return json.loads(p.stdout)["takes"][0]


def counts(t):
    return {
        "fat_nodes": len(t["fat_nodes"]),
        "intentional_nodes": sum(1 for n in t["fat_nodes"] if n["intentional"]),
        "fat_edges": len(t["fat_edges"]),
        "repeated_edges": sum(1 for e in t["fat_edges"] if len(e["members"]) >= 2),
        "action_groups": len(t["action_groups"]),
        "ci": round(t["connectivity_index"], 6),
    }


def panel(x0, y0, w, h, title, xlabel, xs, series, default_x):
    """One line chart as SVG elements: series = [(name, colour, ys)]."""
    ymax = max(max(ys) for _, _, ys in series)
    ymax = max(1, ymax)
    xmin, xmax = min(xs), max(xs)
    sx = lambda x: x0 + 50 + (x - xmin) / (xmax - xmin) * (w - 70)
    sy = lambda y: y0 + h - 40 - y / ymax * (h - 80)
    out = [f'<text x="{x0 + w / 2}" y="{y0 + 20}" text-anchor="middle" font-size="14">{title}</text>',
           f'<line x1="{sx(xmin)}" y1="{sy(0)}" x2="{sx(xmax)}" y2="{sy(0)}" stroke="black"/>',
           f'<line x1="{sx(xmin)}" y1="{sy(0)}" x2="{sx(xmin)}" y2="{sy(ymax)}" stroke="black"/>',
           f'<text x="{x0 + w / 2}" y="{y0 + h - 8}" text-anchor="middle" font-size="12">{xlabel}</text>']
    for k in range(0, int(ymax) + 1, max(1, int(ymax) // 8)):
        out.append(f'<text x="{sx(xmin) - 6}" y="{sy(k) + 4}" text-anchor="end" font-size="10">{k}</text>')
    for x in xs[::2]:  # every other value: the labels would touch
        out.append(f'<text x="{sx(x)}" y="{sy(0) + 14}" text-anchor="middle" font-size="9">{x:g}</text>')
    out.append(f'<line x1="{sx(default_x)}" y1="{sy(0)}" x2="{sx(default_x)}" y2="{sy(ymax)}" '
               'stroke="grey" stroke-dasharray="4,3"/>')
    out.append(f'<text x="{sx(default_x) + 3}" y="{sy(ymax) + 10}" font-size="10" fill="grey">default</text>')
    for i, (name, colour, ys) in enumerate(series):
        pts = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in zip(xs, ys))
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="2"/>')
        for x, y in zip(xs, ys):
            out.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="2.5" fill="{colour}"/>')
        out.append(f'<text x="{x0 + w - 10}" y="{y0 + 40 + 14 * i}" text-anchor="end" font-size="11" '
                   f'fill="{colour}">{name}</text>')
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("take")
    ap.add_argument("--out", default="docs/figures/boxing_threshold_sweep")
    ap.add_argument("--crowdctl", default="build/tools/crowdctl")
    a = ap.parse_args()
    if not os.path.isfile(a.take):
        sys.exit(f"boxing_sweep.py: {a.take}: no such file")
    base = analyze(a.crowdctl, a.take, [])
    joints = round(base["options"]["posture_threshold_rad"] / DEFAULT_POSTURE)
    height = base["options"]["skeleton_span_m"]
    rows = []
    for i, v in enumerate(POSTURE_PER_JOINT):
        print(f"boxing_sweep.py: posture {i + 1}/{len(POSTURE_PER_JOINT)}", file=sys.stderr)
        t = analyze(a.crowdctl, a.take, ["--posture-threshold", str(v * joints)])
        rows.append({"swept": "posture", "value": v, "threshold": round(v * joints, 6), **counts(t)})
    for i, v in enumerate(ACTION_PER_HEIGHT):
        print(f"boxing_sweep.py: action {i + 1}/{len(ACTION_PER_HEIGHT)}", file=sys.stderr)
        t = analyze(a.crowdctl, a.take, ["--action-threshold", str(v * height)])
        rows.append({"swept": "action", "value": v, "threshold": round(v * height, 6), **counts(t)})
    tmp = a.out + ".csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, a.out + ".csv")

    def col(swept, key):
        return [r[key] for r in rows if r["swept"] == swept]

    svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="900" height="340" font-family="sans-serif">',
           '<rect width="900" height="340" fill="white"/>']
    svg += panel(0, 0, 450, 340, f"{os.path.basename(a.take)}: posture threshold",
                 f"rad per posture joint ({joints} joints)", col("posture", "value"),
                 [("Fat Nodes", "#1f77b4", col("posture", "fat_nodes")),
                  ("intentional nodes", "#2ca02c", col("posture", "intentional_nodes")),
                  ("Fat Edges", "#d62728", col("posture", "fat_edges")),
                  ("edges with >= 2 actions", "#9467bd", col("posture", "repeated_edges"))],
                 DEFAULT_POSTURE)
    svg += panel(450, 0, 450, 340, "action threshold", f"x body height ({height:.2f} m)",
                 col("action", "value"),
                 [("Fat Edges", "#d62728", col("action", "fat_edges")),
                  ("edges with >= 2 actions", "#9467bd", col("action", "repeated_edges")),
                  ("action groups", "#ff7f0e", col("action", "action_groups"))],
                 DEFAULT_ACTION)
    svg.append("</svg>")
    tmp = a.out + ".svg.tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(svg) + "\n")
    os.replace(tmp, a.out + ".svg")
    shutil.rmtree(SCRATCH, ignore_errors=True)
    print(f"boxing_sweep.py: wrote {a.out}.csv and {a.out}.svg")


if __name__ == "__main__":
    main()
