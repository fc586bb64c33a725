#!/usr/bin/env bash
# An asset pipeline on Snakemake: repair -> voxelize (64, 128, 256) -> check
# voxelize against Embree, for five meshes of ../shared/data, one of which
# (broken/conrod.stl, repaired with --fallback off by the config's overrides)
# repair cannot close: it fails alone, with its message, and the others go on. Then the same command again: Snakemake finds nothing
# to do. The summary and the HTML report are in OUT/report/.
source "$(dirname "$0")/lib/common.bash"
res="$OUT/results"

echo "== first run (exit 3 expected: one asset fails)"
set +e
scripts/pipeline.sh pipelines/voxelize-assets.yaml --cores 2 --config out="$res" > "$OUT/run1.log" 2>&1
rc=$?
set -e
[[ $rc == 3 ]] || { tail -40 "$OUT/run1.log"; echo "expected exit 3, got $rc" >&2; exit 1; }
sed -n '/^## Failures/,/^## Steps/p' "$res/report/summary.md" | sed '$d'
"$PY" - "$res/report/summary.csv" << 'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
failed = {r["asset"] for r in rows if r["status"] == "failed"}
ok = {r["asset"] for r in rows if r["status"] == "ok" and r["step"] == "check_voxelize"}
assert failed == {"broken/conrod.stl"}, failed
assert len(ok) == 4, ok
for r in rows:
    if r["step"] == "check_voxelize" and r["status"] == "ok":
        print(f'{r["asset"]:24s} {r["variant"]:7s} {r["error_measure"]}: {float(r["error"]):.2e}')
PY

echo "== second run: nothing is recomputed"
set +e
scripts/pipeline.sh pipelines/voxelize-assets.yaml --cores 2 --config out="$res" > "$OUT/run2.log" 2>&1
set -e
grep "Nothing to be done" "$OUT/run2.log"

if command -v chromium > /dev/null; then
  echo "== report.html rendered in headless Chromium"
  scripts/screenshot_report.sh "$res/report/report.html" "$OUT/report.png"
fi
