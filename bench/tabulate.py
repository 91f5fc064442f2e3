#!/usr/bin/env python3
"""Tabulates the benchmark runs recorded under bench/results/ (python3, standard library).

Usage: python3 bench/tabulate.py [FILE.json | DIR ...] [--kind circle|scene|game|ab|other]

Without FILE or DIR: every *.json below bench/results/, subfolders included (a subfolder holds
one set of runs, e.g. the two arms of an A/B or one parameter value of a sweep; the file
column gives the path below bench/results/). A DIR argument: every *.json below it.

One row per run: when it ran, the machine, the commit and the run's main figures. These files
are read:
  * records of scripts/bench_record.sh: {"machine", "commit", "dirty", "date", "command",
    "result"}, where "result" is what `crowdctl bench <kind> --json` printed;
  * the files `crowdctl bench sim --scene ...` writes itself (scene_<name>_<agents>..._<time>.json),
    which carry no machine or commit: those columns read "-" and the time comes from the name;
  * the interleaved A/B records of bench/ab_sim.py: {"bench": "ab_sim", "a", "b", "pairs",
    "median_ratio", "hashes_identical", "machine", "date"};
  * the game's frame-time benchmark (`crowdctl-game --bench --bench-json FILE`): {"bench":
    "game", "machine", "commit", "dirty", "date", "command", "rows"}, one row per crowd size and
    frame pipeline; also the bare list of rows that older builds of the game wrote, and either
    form under a record's "result".
A file that is not JSON, or not an object or a list of game rows, is reported on stderr (naming
the file and what was expected) and skipped; the exit status is then 1.
"""
import glob
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
KINDS = ("circle", "scene", "game", "ab", "other")


def shown_path(path):
    """The path below bench/results/ (the file's set and name), else the file's name."""
    rel = os.path.relpath(os.path.abspath(path), RESULTS)
    return os.path.basename(path) if rel.startswith("..") else rel


def fmt(x, digits=4):
    """A number with `digits` significant digits, '-' for missing values."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return f"{x:.{digits}g}"
    return str(x)


def machine_of(rec):
    m = rec.get("machine")
    if isinstance(m, str):
        return m
    if not isinstance(m, dict):
        return "-"
    cpu = re.sub(r"\s+", " ", str(m.get("cpu", "?")))
    load = m.get("load_average")
    if isinstance(load, list):
        load = load[0] if load else None
    load = f", load {load:.1f}" if isinstance(load, (int, float)) else ""
    return f"{m.get('host', '?')} ({cpu}, {m.get('cores', '?')} cores{load})"


def date_of(rec, path):
    """The run's UTC time as 20261217T080744Z (ISO 8601 dates are written the same way)."""
    if isinstance(rec.get("date"), str):
        return rec["date"].replace("-", "").replace(":", "")
    found = re.search(r"(\d{8}T\d{6}Z)", os.path.basename(path))
    return found.group(1) if found else "-"


def circle_rows(result):
    """`crowdctl bench sim` (RVO2 circle): one cell per agent count, plus DetourCrowd's ratio."""
    cells = []
    for r in result.get("runs", []):
        if not isinstance(r, dict):
            continue
        hash_ok = r.get("hash_matches_pinned")
        pin = "" if hash_ok is None else (" hash ok" if hash_ok else " HASH DIFFERS")
        cells.append(f"{r.get('agents')} agents x {r.get('steps')} steps: "
                     f"{fmt(r.get('mean_ms'))} ms (median {fmt(r.get('median_ms'))}, "
                     f"thread CPU {fmt(r.get('cpu_mean_ms'))}), "
                     f"min dist {fmt(r.get('min_distance'))}{pin}")
    side = result.get("side_by_side")
    if isinstance(side, dict):
        ratio = side.get("ratio")
        if ratio is None and isinstance(side.get("ours"), dict) and \
                isinstance(side.get("detourcrowd"), dict):
            d = side["detourcrowd"].get("mean_ms")
            o = side["ours"].get("mean_ms")
            ratio = o / d if o and d else None
        cells.append(f"DetourCrowd ratio {fmt(ratio)}")
    return "; ".join(cells) or "no runs"


def scene_row(result):
    """`crowdctl bench sim --scene`: crowdsim against DetourCrowd on one scene."""
    cells = [f"{result.get('scene')} x{fmt(result.get('scale'), 3)}",
             "navmesh" if result.get("navigation") else "no navmesh"]
    if "seed" in result:
        cells.append(f"seed {result['seed']}")
    if "route_speed" in result:
        cells.append(f"route_speed {fmt(result['route_speed'], 3)}")
    for key in ("crowdsim", "detourcrowd"):
        e = result.get(key)
        if not isinstance(e, dict):
            continue
        cells.append(f"{key} {e.get('agents')} agents: {fmt(e.get('mean_ms'))} ms/step "
                     f"(median {fmt(e.get('median_ms'))}), objective at "
                     f"{fmt(e.get('time_to_objective_s'))} s, in zones "
                     f"{fmt(e.get('final_in_zones'), 3)}, overlap "
                     f"{fmt(e.get('overlap_failure'))}"
                     + (f", stuck > 5 s {e['stuck_agents_over_5s']}"
                        if "stuck_agents_over_5s" in e else ""))
    return "; ".join(cells)


def ab_row(result):
    """bench/ab_sim.py: build B against build A, interleaved, on the circle."""
    a = result.get("a") if isinstance(result.get("a"), dict) else {}
    b = result.get("b") if isinstance(result.get("b"), dict) else {}
    ratios = [p.get("ratio") for p in result.get("pairs", []) if isinstance(p, dict)]
    ratios = [r for r in ratios if isinstance(r, (int, float))]
    spread = f" ({fmt(min(ratios))}-{fmt(max(ratios))})" if ratios else ""
    same = result.get("hashes_identical")
    return (f"{b.get('label', 'B')} / {a.get('label', 'A')}, {result.get('agents')} agents, "
            f"{len(ratios)} pairs: median pair ratio {fmt(result.get('median_ratio'))}{spread} "
            f"of thread CPU per step; position hashes "
            f"{'identical' if same else 'DIFFER' if same is False else '-'}")


def game_rows(result):
    """`crowdctl-game --bench`: frames per second and frame time per crowd size and pipeline."""
    cells = []
    for r in result.get("rows", []):
        if not isinstance(r, dict):
            continue
        cells.append(f"{r.get('agents')} agents {r.get('pipeline')}: {fmt(r.get('fps'))} FPS, "
                     f"frame {fmt(r.get('frame_ms'))} ms (step {fmt(r.get('sim_step_ms'))}, "
                     f"render {fmt(r.get('render_ms'))})")
    return "; ".join(cells) or "no rows"


def other_row(result):
    """Any other bench: its numbers and flags, top level and one level down (fit.ratio)."""
    cells = []
    for k, v in result.items():
        if isinstance(v, (int, float, bool)):
            cells.append(f"{k} {fmt(v)}")
        elif isinstance(v, dict):
            cells += [f"{k}.{k2} {fmt(v2)}" for k2, v2 in v.items()
                      if isinstance(v2, (int, float, bool))]
    return "; ".join(cells[:16]) or "(no figures)"


def kind_of(result):
    if result.get("scenario") == "rvo2_circle":
        return "circle"
    if result.get("bench") == "ab_sim":
        return "ab"
    if "scene" in result and "crowdsim" in result:
        return "scene"
    if result.get("bench") == "game" or isinstance(result.get("rows"), list):
        return "game"
    return "other"


def is_game_rows(x):
    """The bare list of rows an older `crowdctl-game --bench-json` wrote."""
    return isinstance(x, list) and all(isinstance(r, dict) and "pipeline" in r for r in x)


def main(argv):
    files, want = [], None
    i = 0
    while i < len(argv):
        if argv[i] == "--kind":
            if i + 1 >= len(argv) or argv[i + 1] not in KINDS:
                print("tabulate.py: --kind takes " + ", ".join(KINDS), file=sys.stderr)
                return 2
            want = argv[i + 1]
            i += 2
            continue
        if os.path.isdir(argv[i]):
            files += sorted(glob.glob(os.path.join(argv[i], "**", "*.json"), recursive=True))
        else:
            files.append(argv[i])
        i += 1
    if not files:
        files = sorted(glob.glob(os.path.join(RESULTS, "**", "*.json"), recursive=True))
    status = 0
    rows = []
    for path in files:
        try:
            with open(path) as f:
                rec = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            print(f"tabulate.py: {path}: expected a JSON benchmark record ({e})", file=sys.stderr)
            status = 1
            continue
        if is_game_rows(rec):
            rec = {"bench": "game", "rows": rec}
        if not isinstance(rec, dict):
            print(f"tabulate.py: {path}: expected a JSON object at the top (or a list of game "
                  "benchmark rows)", file=sys.stderr)
            status = 1
            continue
        result = rec.get("result")
        if is_game_rows(result):
            result = {"bench": "game", "rows": result}
        if not isinstance(result, dict):
            result = rec
        kind = kind_of(result)
        if want and kind != want:
            continue
        figures = {"circle": circle_rows, "scene": scene_row, "game": game_rows, "ab": ab_row,
                   "other": other_row}[kind](result)
        commit = rec.get("commit", "-")
        if rec.get("dirty"):
            commit += " (local changes)"
        rows.append((date_of(rec, path), kind, machine_of(rec), commit,
                     shown_path(path), figures))
    rows.sort()
    print("| date (UTC) | kind | machine | commit | file | figures |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(x.replace("|", "/") for x in r) + " |")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
