#!/usr/bin/env bash
# The GPU check of issue 17 as one short script: on the GL driver that EGL
# finds here (an NVIDIA GPU when the device tool lends one; Mesa's llvmpipe
# otherwise), run the GLSL references of libvis/gl on shared meshes and
# validate them bit for bit against the CPU (viscell validate-gpu), then the
# gl_tests. Writes the JSON reports, heat maps and a summary.md (driver
# version, differing bits per class) to OUT (default gpu_check_out).
#
#   scripts/gpu_check.sh [BUILD_DIR]        # BUILD_DIR default: build
# Exit 0 when every comparison is explained, 3 when one is not, 1 on a failure to run.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
OUT=${OUT:-gpu_check_out}
DATA=${VISCELL_SHARED_DATA:-../shared/data}
V="$BUILD/viscell"
[ -x "$V" ] || { echo "gpu_check: no $V (run scripts/setup.sh first)" >&2; exit 1; }
mkdir -p "$OUT"
status=0
run() {  # name, command...: the JSON report to OUT/name.json, its exit code recorded
  local name=$1; shift
  "$@" --json >"$OUT/$name.json" 2>"$OUT/$name.err"
  local rc=$?
  echo "$name $rc" >>"$OUT/exit_codes.txt"
  if [ "$rc" = 3 ]; then status=3; elif [ "$rc" != 0 ]; then echo "gpu_check: $name failed ($rc): $(tail -1 "$OUT/$name.err")" >&2; [ "$status" = 0 ] && status=1; fi
  return 0
}
: >"$OUT/exit_codes.txt"
DRAGON="$DATA/scans/dragon_vrip_res2.ply"
[ -f "$DRAGON" ] || DRAGON="$DATA/cad/spot.obj"
SPOT="$DATA/cad/spot.obj"
for mode in surface solid; do
  run "gpu_voxelize_$mode" "$V" gpu voxelize "$DRAGON" --res 512 --mode "$mode" --out "$OUT/slicemap_$mode.exr"
  for rules in gpu exact llvmpipe; do
    run "validate_${mode}_$rules" "$V" validate-gpu "$DRAGON" --res 512 --mode "$mode" --rules "$rules" \
      --gpu "$OUT/slicemap_$mode.exr" --heatmap "$OUT/heat_${mode}_$rules.png"
  done
done
P=(--source -0.65 -0.55 2 1.3 0 0 0 1.1 0 --receiver -1.5 -1.5 -1.5 3 0 0 0 3 0 --samples 1024 --receiver-res 64 64)
run gpu_visibility "$V" gpu visibility "$SPOT" "${P[@]}" --out-hidden "$OUT/hidden.exr"
run validate_hidden "$V" validate-gpu --kind hidden "$SPOT" "${P[@]}" --gpu "$OUT/hidden.exr" --heatmap "$OUT/heat_hidden.png"
if [ -x "$BUILD/tests/gl_tests" ]; then
  VISCELL_SHARED_DATA="$DATA" "$BUILD/tests/gl_tests" --gtest_output="json:$OUT/gl_tests.json" >"$OUT/gl_tests.log" 2>&1
  echo "gl_tests $?" >>"$OUT/exit_codes.txt"
fi
/usr/bin/python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
def load(n):
    try:
        with open(os.path.join(out, n + ".json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None
lines = ["# GPU check", ""]
drv = (load("gpu_voxelize_solid") or load("gpu_visibility") or {}).get("driver", {})
lines.append("Driver: %s / %s / GL %s / GLSL %s / EGL %s %s" % (drv.get("vendor"), drv.get("renderer"),
             drv.get("version"), drv.get("glsl_version"), drv.get("egl_vendor"), drv.get("egl_version")))
lines += ["", "| comparison | bits | differing | classes |", "| --- | --- | --- | --- |"]
for n in sorted(os.listdir(out)):
    if n.startswith("validate_") and n.endswith(".json"):
        j = load(n[:-5])
        if j and "bits" in j:
            lines.append("| %s | %d | %d | %s |" % (n[9:-5], j["bits"], j["differing"],
                         ", ".join("%s %d" % kv for kv in j["classes"].items())))
with open(os.path.join(out, "exit_codes.txt")) as f:
    lines += ["", "Exit codes: " + "; ".join(l.strip() for l in f if l.strip())]
with open(os.path.join(out, "summary.md"), "w") as f:
    f.write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
exit $status
