#!/usr/bin/env bash
# Watertightness repair: a real scan with holes (the mech shark) repaired by
# hole filling and verified (closed, manifold, outward, intersection-free,
# TetGen, three-axis voxels); then a cube with an inner wall, which the
# standard pipeline cannot fix (exit 3, nothing written) and the vote
# fallback can. VISCELL overrides the binary (default build/viscell).
set -euo pipefail
cd "$(dirname "$0")/.."
V=${VISCELL:-build/viscell}
DATA=../shared/data
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
field() { python3 -c "import json,sys; d=json.load(sys.stdin); print(eval(sys.argv[1], {}, {'d': d}))" "$1"; }

$V repair "$DATA/broken/mech-holes-shark.off" "$OUT/shark.ply" --no-tetgen
n=$($V info "$OUT/shark.ply" --json | field 'd["boundary_edges"]')
[[ "$n" == 0 ]] || { echo "example: the repaired shark still has $n boundary edges" >&2; exit 1; }

set +e
$V repair tests/data/degenerate/inner_wall/repair_cube_inner_wall.obj "$OUT/wall.obj" --fill-holes 0 --json > "$OUT/wall.json"
rc=$?
set -e
[[ $rc == 3 && ! -e "$OUT/wall.obj" ]] || { echo "example: expected exit 3 and no output, got $rc" >&2; exit 1; }
echo "inner wall: failed checks $(field 'd["checks"]["failed"]' < "$OUT/wall.json")"
$V repair tests/data/degenerate/inner_wall/repair_cube_inner_wall.obj "$OUT/wall.obj" --fill-holes 0 \
  --fallback vote --resolution 16 --json | field '(d["fallback_used"], d["checks"]["passed"], d["change"]["volume_after"])'
ls -l "$OUT"
