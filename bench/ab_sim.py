#!/usr/bin/env python3
"""Interleaved A/B of two crowdctl builds on RVO2's circle scenario (`crowdctl bench sim`).

The machine's speed drifts within seconds, so one run of each build says little. This runs
the same scenario with build A and build B back to back, alternating which goes first, and
reports each pair's ratio B / A of the thread CPU time per step (`cpu_mean_ms`), and the
median of those ratios: the figure docs/sim-synthesis.md ("How to compare two builds") asks
of a change to the step (<= 1.02). It also checks that both builds end every run with the
same position hash (a speed comparison is only fair between builds that compute the same
trajectories) and exits 1 when they differ.

  bench/ab_sim.py --a OLD/build/tools/crowdctl --b build/tools/crowdctl --pairs 8
  bench/ab_sim.py ... --out bench/results/NAME.json   # one JSON record of the whole A/B

Each run is `crowdctl bench sim --agents N --repeats 1 --detour-agents 0 --json`: the whole
run for N <= 2000 agents (1,000 agents: 11,697 steps), the first 500 steps otherwise.
"""
import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys

from machine import machine


def run(binary, agents):
    cmd = [binary, "bench", "sim", "--agents", str(agents), "--repeats", "1",
           "--detour-agents", "0", "--json", "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    # exit status 1 = a pinned hash differs: the run is still reported, the hash check below
    # compares the two builds.
    if p.returncode not in (0, 1):
        sys.exit(f"ab_sim: {' '.join(cmd)} failed with status {p.returncode}: {p.stderr[-400:]}")
    try:
        j = json.loads(p.stdout)
    except json.JSONDecodeError as e:
        sys.exit(f"ab_sim: {binary} printed no JSON object ({e})")
    r = [x for x in j["runs"] if x.get("engine", "crowdsim") == "crowdsim"][0]
    if "cpu_mean_ms" not in r:
        sys.exit(f"ab_sim: {binary}'s bench sim has no cpu_mean_ms (too old for this script)")
    return {"cpu_mean_ms": r["cpu_mean_ms"], "mean_ms": r["mean_ms"], "steps": r["steps"],
            "position_hash": r["position_hash"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--a", required=True, help="crowdctl binary of build A (the reference)")
    ap.add_argument("--b", required=True, help="crowdctl binary of build B (the change)")
    ap.add_argument("--a-label", default="A", help="name of build A in the output")
    ap.add_argument("--b-label", default="B", help="name of build B in the output")
    ap.add_argument("--agents", type=int, default=1000, help="circle size (default 1000)")
    ap.add_argument("--pairs", type=int, default=8, help="A/B pairs, 2..50 (default 8)")
    ap.add_argument("--out", help="write the record as JSON to this file")
    o = ap.parse_args()
    if not 2 <= o.pairs <= 50:
        sys.exit("ab_sim: --pairs must be 2..50")
    if not 1 <= o.agents <= 2000000:
        sys.exit("ab_sim: --agents must be 1..2000000")
    for b in (o.a, o.b):
        if not os.access(b, os.X_OK):
            sys.exit(f"ab_sim: {b} is not an executable")
    pairs = []
    for i in range(o.pairs):
        order = ("a", "b") if i % 2 == 0 else ("b", "a")
        res = {}
        for k in order:
            res[k] = run(o.a if k == "a" else o.b, o.agents)
        ratio = res["b"]["cpu_mean_ms"] / res["a"]["cpu_mean_ms"]
        pairs.append({"first": order[0], "a": res["a"], "b": res["b"], "ratio": ratio})
        print(f"pair {i + 1}/{o.pairs} ({order[0]} first): {o.a_label} "
              f"{res['a']['cpu_mean_ms']:.4f} ms, {o.b_label} {res['b']['cpu_mean_ms']:.4f} ms "
              f"per step (thread CPU), ratio {ratio:.3f}", flush=True)
    ratios = [p["ratio"] for p in pairs]
    med = statistics.median(ratios)
    hashes = {p[k]["position_hash"] for p in pairs for k in ("a", "b")}
    same = len(hashes) == 1
    print(f"median pair ratio {o.b_label} / {o.a_label}: {med:.3f} "
          f"(min {min(ratios):.3f}, max {max(ratios):.3f}, {o.pairs} pairs, {o.agents} agents); "
          f"position hashes {'identical: ' + hashes.pop() if same else 'DIFFER: ' + str(hashes)}")
    if o.out:
        rec = {"bench": "ab_sim", "agents": o.agents,
               "machine": machine(),
               "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
               "a": {"label": o.a_label, "binary": o.a}, "b": {"label": o.b_label, "binary": o.b},
               "pairs": pairs, "median_ratio": med, "hashes_identical": same}
        with open(o.out, "w") as f:
            json.dump(rec, f, indent=1)
        print(f"wrote {o.out}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
