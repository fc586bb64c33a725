#!/usr/bin/env bash
# Checking what GPU code computed: the GLSL references (viscell gpu voxelize, gpu visibility)
# run headless on the GL driver EGL finds, and validate-gpu compares them bit for bit with the
# CPU; then a "user's" raw dump (numpy writes the (H, W, channels) uint32 layout of
# docs/GPU_VALIDATION.md) with one bit flipped is caught (exit 3). Without a GL driver the GLSL
# steps are skipped with the reason, and the CPU's --rules glsl output stands in for the GPU's.
source "$(dirname "$0")/lib/common.bash"

spot="$DATA/cad/spot.obj"
P=(--source -0.65 -0.55 2 1.3 0 0 0 1.1 0 --receiver -1.5 -1.5 -1.5 3 0 0 0 3 0 --samples 256 --receiver-res 32 32)
if $V gpu voxelize "$spot" --res 128 --mode solid --out "$OUT/solid.exr" 2>"$OUT/gl.err"; then
  $V validate-gpu "$spot" --res 128 --mode solid --rules llvmpipe --gpu "$OUT/solid.exr" --heatmap "$OUT/heat.png" ||
    echo "(not llvmpipe: see the classes above; --rules gpu for D3D-style hardware)"
  $V gpu visibility "$spot" "${P[@]}" --out-hidden "$OUT/hidden.npy"
else
  echo "no GL driver ($(tail -1 "$OUT/gl.err")): the CPU's --rules glsl stands in for the GPU"
  $V visibility "$spot" "${P[@]}" --method hough --bound aabb --rules glsl --out-hidden "$OUT/hidden.npy"
fi
# What a user's GPU code would dump: (H, W, 2 * words) little-endian uint32, row 0 first.
"$PY" - "$OUT/hidden.npy" "$OUT/hidden.raw" "$OUT/flipped.raw" <<'PY'
import sys
import numpy as np
words = np.load(sys.argv[1])                       # (H, W, words) uint64
raw = words.view("<u4")                            # channel 2w = low half of word w
raw.tofile(sys.argv[2])
raw = raw.copy()
raw[7, 5, 2] ^= np.uint32(1 << 6)                  # texel (5, 7), sample 70
raw.tofile(sys.argv[3])
print("dump", raw.shape, "uint32; hidden fraction", float(np.unpackbits(words.view(np.uint8)).mean()))
PY
H=(--kind hidden "$spot" "${P[@]}" --raw 32 32 8)
$V validate-gpu "${H[@]}" --gpu "$OUT/hidden.raw"
set +e
$V validate-gpu "${H[@]}" --gpu "$OUT/flipped.raw" --json >"$OUT/flipped.json"
rc=$?
set -e
echo "flipped dump: exit $rc, $(json_field '"%d unexplained at %s" % (d["classes"]["unexplained"], d["first_differing"][0])' <"$OUT/flipped.json")"
[[ $rc == 3 ]] || { echo "example: the flipped bit was not caught" >&2; exit 1; }
