#!/usr/bin/env bash
# Regenerates the error-against-run-time study of bitmask visibility sampling
# (issue 7, docs/ACCURACY.md): runs bench/visibility_accuracy (it builds
# nothing: build the target first), writes its CSV and the table, then the
# SVG plot (scripts/plot_error_vs_time.py).
#   scripts/visibility_error_vs_time.sh                 # into docs/
#   scripts/visibility_error_vs_time.sh OUT_DIR         # into OUT_DIR/
#   scripts/visibility_error_vs_time.sh OUT_DIR --res 64 --reps 1   # extra flags go to the tool
# Writes OUT_DIR/visibility_error_vs_time.{csv,svg}; the table and the load
# average (uptime) before and after go to stdout. BUILD_DIR (default build)
# is where the tool is looked for.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
OUT_DIR=docs
if [[ $# -gt 0 && $1 != --* ]]; then
  OUT_DIR=$1
  shift
fi
TOOL="$BUILD_DIR/bench/visibility_accuracy"
if [[ ! -x $TOOL ]]; then
  echo "error: $TOOL not found (build it: ninja -C $BUILD_DIR visibility_accuracy)" >&2
  exit 2
fi
mkdir -p "$OUT_DIR"
CSV="$OUT_DIR/visibility_error_vs_time.csv"
SVG="$OUT_DIR/visibility_error_vs_time.svg"
# The machine's load goes with the timings: record it before and after.
echo "# $TOOL $* ($(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores)"
echo "# before: $(uptime)"
"$TOOL" --csv "$CSV" "$@"
echo "# after: $(uptime)"
"${VISCELL_PYTHON:-/usr/bin/python3}" scripts/plot_error_vs_time.py "$CSV" "$SVG"
echo "wrote $CSV and $SVG" >&2
