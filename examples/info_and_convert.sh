#!/usr/bin/env bash
# Diagnoses a real scan and converts it through Draco and glTF, checking with
# `viscell info` that the triangle count survives each conversion.
source "$(dirname "$0")/lib/common.bash"

$V info "$DATA/scans/stanford-bunny.obj"
$V convert "$DATA/scans/stanford-bunny.obj" "$OUT/bunny.drc" --draco-level 7 --quantize-position-bits 14
$V convert "$OUT/bunny.drc" "$OUT/bunny.glb"
for f in "$OUT/bunny.drc" "$OUT/bunny.glb"; do
  n=$($V info "$f" --json | json_field 'd["triangles"]')
  echo "$f: $n triangles"
  [[ "$n" == 69451 ]] || { echo "example: expected 69451 triangles in $f" >&2; exit 1; }
done
ls -l "$OUT"
