#!/usr/bin/env python3
"""Stuck agents and objective times of the routed scene benchmark over many seeds.

One draw of a crowd run is chaotic: the count of agents stuck for more than 5 s moves by a
few agents from seed to seed. This runs `crowdctl bench sim --scene S --agents N --no-detour
--seed K` for every scene S and seed K (two runs at a time), keeps each run's JSON under
OUT/S-K/, and prints per scene the stuck count of every seed, their sum, how many runs had
none, the worst run and the median time to the objective: the table of docs/sim-navigation.md
("Measured").

  bench/seed_sweep.py --crowdctl build/tools/crowdctl --seeds 1-20 --out bench/results/NAME
  bench/seed_sweep.py ... --scenes canyon,forest --agents 500 --jobs 2
  bench/seed_sweep.py --tabulate bench/results/stretch/seeds   # the table of kept runs

A run that fails (non-zero exit, no JSON) stops the sweep with its command and error output.
"""
import argparse
import glob
import json
import os
import re
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

SCENES = ["canyon", "forest", "two_gates", "u_wall"]


def seed_list(text):
    """'1-20' or '1,3,5' or '1-5,9' -> sorted list of ints (each >= 0)."""
    out = set()
    for part in text.split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not m:
            raise argparse.ArgumentTypeError(f"--seeds: '{part}' is not N or N-M")
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) else a
        if b < a or b - a > 10000:
            raise argparse.ArgumentTypeError(f"--seeds: '{part}' is not a range N-M with N <= M")
        out.update(range(a, b + 1))
    return sorted(out)


def run_one(crowdctl, scene, seed, agents, out_dir, extra):
    d = os.path.join(out_dir, f"{scene}-{seed}")
    os.makedirs(d, exist_ok=True)
    for old in glob.glob(os.path.join(d, "*.json")):
        os.remove(old)
    cmd = [crowdctl, "bench", "sim", "--scene", scene, "--agents", str(agents), "--no-detour",
           "--seed", str(seed), "--out-dir", d] + extra
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0 or not glob.glob(os.path.join(d, "*.json")):
        sys.exit(f"seed_sweep: {' '.join(cmd)} failed with status {p.returncode}:\n"
                 f"{(p.stderr or p.stdout)[-600:]}")
    return scene, seed


def tabulate(out_dir):
    rows = {}
    for f in glob.glob(os.path.join(out_dir, "**", "*.json"), recursive=True):
        with open(f) as fh:
            try:
                d = json.load(fh)
            except json.JSONDecodeError as e:
                sys.exit(f"seed_sweep: {f}: not JSON ({e})")
        if not isinstance(d, dict) or "crowdsim" not in d or "seed" not in d:
            continue  # not a scene run
        rows.setdefault(d["scene"], {})[int(d["seed"])] = d["crowdsim"]
    if not rows:
        sys.exit(f"seed_sweep: no scene run JSON under {out_dir}")
    print(f"{'scene':10s} {'stuck per seed (seed order)':>40s}  sum  none  worst  objective")
    for scene in [s for s in SCENES if s in rows] + sorted(set(rows) - set(SCENES)):
        runs = rows[scene]
        seeds = sorted(runs)
        stuck = [runs[k]["stuck_agents_over_5s"] for k in seeds]
        times = [runs[k]["time_to_objective_s"] for k in seeds
                 if runs[k]["time_to_objective_s"] is not None]
        obj = f"{statistics.median(times):.1f} s" if times else "not met"
        unmet = len(seeds) - len(times)
        print(f"{scene:10s} {' '.join(map(str, stuck)):>40s}  {sum(stuck):3d}  "
              f"{sum(1 for s in stuck if s == 0):2d}/{len(stuck):<2d} {max(stuck):4d}   "
              f"median {obj}" + (f", not met in {unmet}" if unmet else "") +
              f"  (seeds {seeds[0]}-{seeds[-1]}, {len(seeds)} runs)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--crowdctl", default="build/tools/crowdctl", help="the crowdctl binary")
    ap.add_argument("--seeds", type=seed_list, default=seed_list("1-10"),
                    help="seeds, e.g. 1-20 or 1,4,7 (default 1-10)")
    ap.add_argument("--scenes", default=",".join(SCENES),
                    help=f"comma-separated scenes (default {','.join(SCENES)})")
    ap.add_argument("--agents", type=int, default=500, help="crowd size [20, 20000] (default 500)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time [1, 64] (default 2)")
    ap.add_argument("--out", help="directory for the runs' JSON (OUT/SCENE-SEED/*.json)")
    ap.add_argument("--tabulate", metavar="DIR", help="only print the table of a kept sweep")
    ap.add_argument("extra", nargs="*", help="after --: more `bench sim` options")
    a = ap.parse_args()
    if a.tabulate:
        tabulate(a.tabulate)
        return
    if not a.out:
        ap.error("--out DIR is required (or --tabulate DIR)")
    if not 20 <= a.agents <= 20000:
        ap.error("--agents must be in [20, 20000]")
    if not 1 <= a.jobs <= 64:
        ap.error("--jobs must be in [1, 64]")
    if not os.access(a.crowdctl, os.X_OK):
        ap.error(f"--crowdctl {a.crowdctl}: not an executable file")
    scenes = [s.strip() for s in a.scenes.split(",") if s.strip()]
    jobs = [(s, k) for s in scenes for k in a.seeds]
    done = 0
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(run_one, a.crowdctl, s, k, a.agents, a.out, a.extra)
                   for s, k in jobs]
        for fu in futures:
            scene, seed = fu.result()
            done += 1
            print(f"seed_sweep: {done}/{len(jobs)} runs ({scene} seed {seed})", file=sys.stderr)
    tabulate(a.out)


if __name__ == "__main__":
    main()
