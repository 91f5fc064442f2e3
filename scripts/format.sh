#!/usr/bin/env bash
# Formats every tracked C++ source with the committed .clang-format (clang-format-14, installed
# by install-deps.sh with clang-14). Usage: scripts/format.sh [--check]
#   --check   change nothing; list the files that are not formatted and exit 1 if any
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
fmt=$(command -v clang-format-14 || command -v clang-format || true)
if [ -z "$fmt" ]; then
  echo "format.sh: clang-format-14 not found (apt-get install clang-format-14)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp')
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1; then
      echo "not formatted: $f"
      bad=1
    fi
  done
  [ "$bad" = 0 ] && echo "format.sh: ${#files[@]} files formatted"
  exit "$bad"
fi
"$fmt" -i "${files[@]}"
echo "format.sh: formatted ${#files[@]} files"
