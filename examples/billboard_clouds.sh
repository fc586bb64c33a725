#!/usr/bin/env bash
# Billboard clouds (thesis ch. 5 §5.1): spot with the original method
# (every vertex within ε of its plane), then spot and the small pine with
# the view-dependent method for a half-space viewcell one bounding-box
# diagonal away (every face's projection proven within Θ), as textured
# quads (atlas PNG, alpha mask). Each output is measured by the independent
# evaluation, and --render-worst draws the original and the cloud from the
# viewpoint where the measured error is largest, side by side; `viscell
# validity --mapping` then decides every vertex move of spot's cloud exactly.
# BBC_EXAMPLE_KEEP=DIR keeps the renders (docs/bbc_*.worst.png come from it).
source "$(dirname "$0")/lib/common.bash"

SPOT=$DATA/cad/spot.obj
PINE=$DATA/scenes/smallpine/scene.gltf
# The half-space x <= xmin - diagonal of a mesh's bounding box.
halfspace() {
  $V info "$1" --json | "$PY" -c '
import json, math, sys
b = json.load(sys.stdin)["bbox"]
print(b["min"][0] - math.dist(b["min"], b["max"]), 0, 0, -1, 0, 0)'
}

$V bbc "$SPOT" --epsilon 0.02 --out "$OUT/spot_eps.obj" --json > "$OUT/eps.json"
json_field '"original, eps 0.02: %d triangles -> %d planes, eps achieved %.4f, atlas %s texels" % (d["assets"][0]["triangles_in"], d["assets"][0]["planes"], d["assets"][0]["epsilon_achieved"], d["assets"][0]["texture"]["texels"])' < "$OUT/eps.json"
grep -E "map_(Kd|d)" "$OUT/spot_eps.mtl" | head -2

read -r -a HS_SPOT <<< "$(halfspace "$SPOT")"
read -r -a HS_PINE <<< "$(halfspace "$PINE")"
$V bbc "$SPOT" --halfspace "${HS_SPOT[@]}" --theta-deg 0.5 --samples 4000 --out "$OUT/spot_vd.obj" \
  --render-worst --render-up 0 1 0 --out-mapping --json > "$OUT/spot_vd.json"
$V bbc "$PINE" --halfspace "${HS_PINE[@]}" --theta-deg 0.5 --samples 4000 --out "$OUT/pine_vd.glb" \
  --render-worst --json > "$OUT/pine_vd.json"
for r in spot_vd pine_vd; do
  "$PY" - "$OUT/$r.json" <<'PYEOF'
import json, sys
d = json.load(open(sys.argv[1]))
a = d["assets"][0]
t = a["texture"]
print("%-10s theta 0.5: %6d triangles -> %4d quads, measured %.4f deg (closed form %.4f), %d atlas page(s), "
      "%.2f MiB RGBA, texels %.3g..%.3g units, render %s" % (
          a["input"].split("/")[-1], a["triangles_in"], a["planes"], a["max_error_deg"], a["closed_form_error_deg"],
          t["pages"], t["bytes_rgba8"] / 2**20, t["texel_min"], t["texel_max"], a["render"]["path"].split("/")[-1]))
assert d["guarantee_violations"] == 0 and a["max_error_deg"] <= 0.5, a["max_error_deg"]
PYEOF
done
# The exact check of the result: every vertex move decided by the exact predicate (for a half-space the
# vertices decide the faces), with the closed-form maximal error.
$V validity --halfspace "${HS_SPOT[@]}" --theta-deg 0.5 --mapping "$OUT/spot_vd.mapping.txt" --json |
  json_field '"validity --mapping: %d pairs, max error %.4f deg, %d invalid" % (d["mapping"]["pairs"], d["mapping"]["max_error"]["deg"], d["mapping"]["invalid_pairs"])'
ls "$OUT"
if [ -n "${BBC_EXAMPLE_KEEP:-}" ]; then
  mkdir -p "$BBC_EXAMPLE_KEEP"
  cp "$OUT/spot_vd.worst.png" "$BBC_EXAMPLE_KEEP/bbc_spot.worst.png"
  cp "$OUT/pine_vd.worst.png" "$BBC_EXAMPLE_KEEP/bbc_smallpine.worst.png"
fi
