#!/usr/bin/env bash
# Watertightness repair: a real scan with holes (the mech shark) repaired by
# hole filling and verified (closed, manifold, outward, intersection-free,
# TetGen, three-axis voxels); then a cube with an inner wall, which the
# local steps alone cannot fix (--fallback off: exit 3, nothing written),
# the default (--fallback auto: the arrangement) fixes keeping the cube's
# 12 triangles, and the vote fallback approximates on voxels. VISCELL
# overrides the binary (default build/viscell).
source "$(dirname "$0")/lib/common.bash"

$V repair "$DATA/broken/mech-holes-shark.off" "$OUT/shark.ply" --no-tetgen
n=$($V info "$OUT/shark.ply" --json | json_field 'd["boundary_edges"]')
[[ "$n" == 0 ]] || { echo "example: the repaired shark still has $n boundary edges" >&2; exit 1; }

set +e
$V repair tests/data/degenerate/inner_wall/repair_cube_inner_wall.obj "$OUT/wall.obj" --fill-holes 0 --fallback off \
  --json > "$OUT/wall.json"
rc=$?
set -e
[[ $rc == 3 && ! -e "$OUT/wall.obj" ]] || { echo "example: expected exit 3 and no output, got $rc" >&2; exit 1; }
echo "inner wall: failed checks $(json_field 'd["checks"]["failed"]' < "$OUT/wall.json")"
t=$($V repair tests/data/degenerate/inner_wall/repair_cube_inner_wall.obj "$OUT/wall.obj" --fill-holes 0 --json |
  json_field '(d["fallback_used"], d["change"]["triangles"])')
[[ "$t" == "('arrangement', 12)" ]] || { echo "example: the default should keep the cube's 12 triangles, got $t" >&2; exit 1; }
echo "inner wall by default: $t"
$V repair tests/data/degenerate/inner_wall/repair_cube_inner_wall.obj "$OUT/wall.obj" --fill-holes 0 \
  --fallback vote --resolution 16 --json | json_field '(d["fallback_used"], d["checks"]["passed"], d["change"]["volume_after"])'
ls -l "$OUT"
