#!/usr/bin/env bash
# Runs one `crowdctl bench` command and records its JSON in bench/results/, one file per run,
# with the machine (host, CPU model, cores), the commit (and whether the tree had local
# changes) and the UTC time of the run inside. `python3 bench/tabulate.py` lists the runs.
# Usage: scripts/bench_record.sh <bench kind> [options of `crowdctl bench <kind>`]
#   e.g. scripts/bench_record.sh sim --agents 1000 10000 100000 --detour-agents 500
# Uses $CROWDCTL (default build/tools/crowdctl, the Release build of scripts/test.sh
# or the README's configure line). Scene runs (`sim --scene ...`) write their own file in
# bench/results already; run those directly.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ $# -lt 1 ]; then
  echo "usage: scripts/bench_record.sh <sim|control|gmm|boxing|interaction> [options]" >&2
  exit 2
fi
for a in "$@"; do
  if [ "$a" = "--scene" ]; then
    echo "bench_record.sh: scene runs record themselves (crowdctl bench sim --scene ... writes" \
      "bench/results/scene_*.json); run them directly" >&2
    exit 2
  fi
done
exe=${CROWDCTL:-$root/build/tools/crowdctl}
if [ ! -x "$exe" ]; then
  echo "bench_record.sh: $exe is not an executable (build it: cmake --build build --target" \
    "crowdctl, or set CROWDCTL)" >&2
  exit 2
fi
kind=$1
out_dir="$root/bench/results"
mkdir -p "$out_dir"
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
"$exe" bench "$@" --json >"$tmp"
commit=$(git -C "$root" rev-parse --short=12 HEAD)
dirty=false
[ -n "$(git -C "$root" status --porcelain --untracked-files=no)" ] && dirty=true
stamp=$(date -u +%Y%m%dT%H%M%SZ)
path="$out_dir/${kind}_${commit}_${stamp}.json"
/usr/bin/env python3 - "$root" "$tmp" "$path" "$commit" "$dirty" "$stamp" "$exe" "$@" <<'PY'
import json, os, sys
root, src, path, commit, dirty, stamp, exe, *args = sys.argv[1:]
sys.path.insert(0, os.path.join(root, "bench"))
from machine import machine
with open(src) as f:
    try:
        result = json.load(f)
    except json.JSONDecodeError as e:
        sys.exit(f"bench_record.sh: crowdctl bench {' '.join(args)} --json printed no JSON "
                 f"(line {e.lineno}: {e.msg})")
record = {
    "machine": machine(),
    "commit": commit,
    "dirty": dirty == "true",
    "date": stamp,
    "command": ["crowdctl", "bench", *args, "--json"],
    "result": result,
}
with open(path, "w") as f:
    json.dump(record, f, indent=1)
    f.write("\n")
print(path)
PY
