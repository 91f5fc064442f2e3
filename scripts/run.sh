#!/usr/bin/env bash
# The main job: installs what is needed, builds, and starts the game on the shipped default
# content. Where no display exists it says so and runs a headless demo that writes screenshots.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
build="$root/build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"$(nproc)"
out="$root/out/demo"
mkdir -p "$out"
if [ -x "$build/game/crowdctl-game" ]; then
  db="$build/content/default.db"
  [ -f "$db" ] || "$build/tools/crowdctl" db build --out "$db"
  if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
    exec "$build/game/crowdctl-game" --db "$db" "$@"
  fi
  echo "run.sh: no display (DISPLAY and WAYLAND_DISPLAY are unset): running the headless demo;"
  echo "        screenshots of a replayed session go to $out"
  exec "$build/game/crowdctl-game" --db "$db" --demo "$out" "$@"
fi
echo "run.sh: the game is not built yet: running the headless crowd demo (frames to $out)"
exec "$build/tools/crowdctl" clip play --out "$out" "$@"
