#!/usr/bin/env bash
# Bitmask visibility sampling (thesis ch. 12): the soft shadow of a real
# closed mesh (spot) cast by a 1.3 × 1.1 area light onto a floor, with the
# exact method (hidden-samples map as .npy, shadow as .png), the same with
# the Hough lookup, and `check visibility` against Embree (exit 3 on any
# pair where our exact answer is wrong).
source "$(dirname "$0")/lib/common.bash"

MESH="$DATA/cad/spot.obj"   # 5,856 triangles, closed; z ∈ [-0.67, 1.05]
PATCHES=(--source -0.65 -0.55 2 1.3 0 0 0 1.1 0 --receiver -1.5 -1.5 -1.5 3 0 0 0 3 0 --receiver-res 32 32)

$V visibility "$MESH" "${PATCHES[@]}" --samples 64 --bound hull --backface-culling on \
  --out-hidden "$OUT/hidden.npy" --out-shadow "$OUT/shadow.png" --json |
  "$PY" -c 'import json,sys; d=json.load(sys.stdin); print("exact:", d["hidden_fraction"], d["stats"]["fragments"], "fragments")'
"$PY" - "$OUT/hidden.npy" <<'PY'
import sys, numpy as np
h = np.load(sys.argv[1])
assert h.dtype == np.uint64 and h.shape == (32, 32, 1), (h.dtype, h.shape)
bits = np.unpackbits(h.view(np.uint8), bitorder="little").reshape(32, 32, 64)
print("hidden samples under the cow's middle (texel 16,16):", int(bits[16, 16].sum()), "of 64")
PY
$V visibility "$MESH" "${PATCHES[@]}" --samples 64 --method hough --hough-res 256 256 --out-shadow "$OUT/shadow_hough.exr" --quiet
$V check visibility "$MESH" "${PATCHES[@]}" --samples 64 --bound hull
ls -l "$OUT"
