#!/usr/bin/env bash
# Penumbra (influence) regions of a real mesh's triangles under a spherical
# light on a floor plane: the exact regions (hull of the projected ellipses)
# as JSON, a drawing of a handful of them with their umbras (like the
# thesis' fig. A.4), and the cheaper bounds, checking that each bound's total
# area is at least the exact one.
source "$(dirname "$0")/lib/common.bash"

MESH="$DATA/cad/spot.obj"   # 5,856 triangles, y up, about 2 units tall
LIGHT=(--light-sphere 0 3 0 0.4)
FLOOR=(--receiver-plane 0 -1 0 0 1 0)

$V penumbra "$MESH" "${LIGHT[@]}" "${FLOOR[@]}" --umbra --triangles 10,800,1600,2400,3200,4000 \
  --out "$OUT/regions.svg"
exact=$($V penumbra "$MESH" "${LIGHT[@]}" "${FLOOR[@]}" --json --out "$OUT/regions.json" |
  json_field 'd["total_area"]')
for b in kgon:6 kgon:16 aabb; do
  a=$($V penumbra "$MESH" "${LIGHT[@]}" "${FLOOR[@]}" --bound "$b" --json --out "$OUT/b.json" |
    json_field 'd["total_area"]')
  echo "bound $b: total area $a (exact $exact)"
  "$PY" -c "import sys; sys.exit(0 if $a >= $exact else 1)" ||
    { echo "example: bound $b is smaller than the exact region" >&2; exit 1; }
done
# A rectangle light: the convex hull of the projections, one-sided cut.
$V penumbra "$MESH" --light-rect -0.3 3 -0.3 0.6 0 0 0 0 0.6 "${FLOOR[@]}" --one-sided --out "$OUT/rect.obj"
head -c 300 "$OUT/regions.svg"; echo
ls -l "$OUT"
