#!/usr/bin/env bash
# Validity regions (thesis ch. 5): extents and max viewpoints for a segment
# viewcell, an exact validity test, regions drawn as SVG (like fig. 5.3),
# face validity offsets, the worst pair of a mapping, and a 3D half-space
# region as OBJ. Checks the hand-computable extent 2·tan(Θ/2)·h.
source "$(dirname "$0")/lib/common.bash"

# A horizontal move at height 2 above a long segment, Θ = 10°.
t=$($V validity --point 0 2 --viewcell-segment -50 0 50 0 --theta-deg 10 --direction 1 0 --json |
  json_field 'd["extent"]')
"$PY" -c "import math,sys; t=$t; e=4*math.tan(math.radians(5)); sys.exit(0 if abs(t-e) < 1e-12 else 1)" ||
  { echo "example: extent $t, expected 4 tan(5 deg)" >&2; exit 1; }
echo "extent along +x: $t (= 4 tan 5 deg)"

$V validity --point 0 2 --viewcell-segment -1 0 1 0 --theta-deg 2 --test 0.02 2.01
$V validity --point 0 2 --point 1.5 1 --point -2 0.6 --viewcell-segment -1 0 1 0 --theta-deg 8 \
  --region 360 --svg "$OUT/regions.svg"
$V validity --viewcell-segment -0.2 0 0.2 0 --theta-deg 5 --face -10 1 10 1 --normal 0 1
printf '0 2 0.01 2\n0 2 0.02 2.01\n-1 3 -1.05 3\n' > "$OUT/pairs.txt"
$V validity --mapping "$OUT/pairs.txt" --viewcell-segment -1 0 1 0 --theta-deg 2
$V validity --point 0 0 2 --halfspace 0 0 0 0 0 -1 --theta-deg 5 --direction 1 0 0.2 --region 12 \
  --out "$OUT/region.obj"
$V info "$OUT/region.obj" | head -1
ls -l "$OUT"
