#!/usr/bin/env bash
# Grids and meshes in pipelines: the gzip-compressed dragon read as it is shipped, voxelized
# straight into numpy through a pipe (bit-packed .npy, 8 voxels per byte, unpacked by numpy's
# unpackbits as SPEC.md states), and a Draco-compressed GLB made and read back, with the
# counts checked against the reports.
source "$(dirname "$0")/lib/common.bash"

dragon="$DATA/scans/dragon_vrip.ply.gz"
$V voxelize "$dragon" --res 256 --mode solid --out - --out-format npy --npy-packed --json 2>"$OUT/report.json" |
  "$PY" -c '
import io, sys
import numpy as np
a = np.load(io.BytesIO(sys.stdin.buffer.read()))
grid = np.unpackbits(a, axis=2, bitorder="little")[..., :256]
print("numpy: packed", a.shape, "-> grid", grid.shape, int(grid.sum()), "set voxels")
open(sys.argv[1], "w").write(str(int(grid.sum())))' "$OUT/numpy_count"
want=$(json_field 'd["set_voxels"]' < "$OUT/report.json")
got=$(cat "$OUT/numpy_count")
echo "viscell: $want set voxels"
[[ "$got" == "$want" ]] || { echo "example: numpy counted $got set voxels, viscell $want" >&2; exit 1; }

$V convert "$DATA/cad/spot.obj" "$OUT/spot.glb" --draco-level 7
n=$($V info "$OUT/spot.glb" --json | json_field 'd["triangles"]')
echo "spot.glb (KHR_draco_mesh_compression): $n triangles, $(stat -c %s "$OUT/spot.glb") bytes"
[[ "$n" == 5856 ]] || { echo "example: expected 5856 triangles in spot.glb" >&2; exit 1; }
