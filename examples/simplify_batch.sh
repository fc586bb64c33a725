#!/usr/bin/env bash
# Simplifies a folder of two real meshes for a half-space viewcell far below
# them with the view-dependent method (angular error proven ≤ 0.5°), then
# the same with meshoptimizer at vd's triangle count, and shows that the
# independent measurement keeps vd within its bound.
source "$(dirname "$0")/lib/common.bash"

mkdir -p "$OUT/in/cad"
cp "$DATA/cad/spot.obj" "$DATA/cad/gears.stl" "$OUT/in/cad/"
VIEW=(--halfspace 0 0 -20 0 0 -1)
$V simplify "$OUT/in" --out-dir "$OUT/vd" --out-format ply "${VIEW[@]}" --theta-deg 0.5 --samples 3000 \
  --json > "$OUT/vd.json"
ls -R "$OUT/vd"
"$PY" - "$OUT/vd.json" <<'PYEOF'
import json, sys
r = json.load(open(sys.argv[1]))
for a in r["assets"]:
    print("%-32s %6d -> %5d triangles, proven %.4f deg, measured %.4f deg" % (
        a["input"].split("/")[-1], a["triangles_in"], a["triangles_out"], a["proven_error_deg"],
        a["measured_error_deg"]))
    assert a["measured_error_deg"] <= 0.5 and a["proven_error_deg"] <= 0.5, a
PYEOF
n=$(json_field '[a["triangles_out"] for a in d["assets"] if a["input"].endswith("spot.obj")][0]' < "$OUT/vd.json")
$V simplify "$DATA/cad/spot.obj" --method meshopt --target-triangles "$n" --out "$OUT/spot_meshopt.ply" \
  "${VIEW[@]}" --samples 3000 --json | json_field '"meshopt at %d triangles: measured %.4f deg" % (d["assets"][0]["triangles_out"], d["assets"][0]["measured_error_deg"])'
