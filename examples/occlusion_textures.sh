#!/usr/bin/env bash
# Plausible soft shadows from occlusion textures (thesis ch. 11): the spot
# cow standing on a floor under a square area light, as PNGs side by side —
# the reference (the exact bitmask method with 1024 light samples) and
# `--method occlusion-textures` with each filter (summed-area tables,
# NBuffers, mipmaps), each fusion rule (eq. 11.5's product, the sum, the
# maximum), the orthographic slicing (the default is perspective for a rect
# light), the projection on the successor, 4 slices of 128², and a
# distant square light (sun). Prints each image's mean occlusion next to the
# reference's. The PNGs go to the folder given as $1 (kept), else to a
# scratch folder removed on exit.
source "$(dirname "$0")/lib/common.bash"
DEST=${1:-$OUT}
mkdir -p "$DEST"

# The scene: spot (5,856 triangles, y up) and a floor quad under it, as one OBJ.
$V convert "$DATA/cad/spot.obj" "$OUT/spot.obj" --quiet
n=$($V info "$OUT/spot.obj" --json | json_field 'd["vertices"]')
y0=$($V info "$OUT/spot.obj" --json | json_field 'd["bbox"]["min"][1]')
{
  cat "$OUT/spot.obj"
  printf 'v -3 %s -3\nv 3 %s -3\nv 3 %s 3\nv -3 %s 3\n' "$y0" "$y0" "$y0" "$y0"
  printf 'f %d %d %d\nf %d %d %d\n' $((n + 1)) $((n + 3)) $((n + 2)) $((n + 1)) $((n + 4)) $((n + 3))
} >"$OUT/scene.obj"

VIEW=(--eye 3.2 2.4 3.6 --target 0 -0.2 0 --up 0 1 0 --fov-deg 40 --res 256 256)
LIGHT=(--light-rect 0.2 2.8 -0.8 1.2 0 0 0 0 1.2)

occlusion() {  # occlusion NAME ARGS...: one image, its mean occlusion printed
  local name=$1
  shift
  local h
  h=$($V shadows "$OUT/scene.obj" "${VIEW[@]}" "$@" --out "$DEST/$name.png" --json | json_field 'd["hidden_fraction"]')
  printf '%-28s mean occlusion %.4f\n' "$name" "$h"
}

occlusion reference "${LIGHT[@]}" --samples 1024
OT=(--method occlusion-textures --slices 16 --tex-res 512)
for f in sat nbuffers mipmap; do occlusion "ot_$f" "${LIGHT[@]}" "${OT[@]}" --filter "$f"; done
for fu in sum max; do occlusion "ot_fusion_$fu" "${LIGHT[@]}" "${OT[@]}" --fusion "$fu"; done
occlusion ot_orthographic "${LIGHT[@]}" "${OT[@]}" --projection orthographic
occlusion ot_successor "${LIGHT[@]}" "${OT[@]}" --project-successor
occlusion ot_slices4 "${LIGHT[@]}" --method occlusion-textures --slices 4 --tex-res 128
# The sun straight down, 20 degrees wide.
occlusion ot_sun --light-sun 0 -1 0 20 "${OT[@]}"
ls -l "$DEST"/*.png
