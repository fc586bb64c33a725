#!/usr/bin/env bash
# Runs a viscell asset pipeline (pipelines/Snakefile) with one command.
#   scripts/pipeline.sh CONFIG.yaml [snakemake arguments]
#   scripts/pipeline.sh pipelines/voxelize-assets.yaml                 # all cores
#   scripts/pipeline.sh pipelines/voxelize-assets.yaml --cores 8 -n    # dry run
#   scripts/pipeline.sh pipelines/voxelize-assets.yaml --profile pipelines/profiles/slurm
#   scripts/pipeline.sh CONFIG --retry-failed    # forget recorded failures, run them again
# Checks the environment (snakemake, the viscell binary, numpy and
# matplotlib), then calls snakemake with --keep-going and the config. Paths
# in the config are relative to the working folder. The summary and the
# HTML report are written to OUT/report/ by the pipeline's last rule.
# Exit status: snakemake's when it fails; 3 when an asset's step failed
# (recorded in its envelope and listed in the summary); else 0.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
if [[ $# -lt 1 || "$1" == -h || "$1" == --help ]]; then
  sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'
  exit 1
fi
config=$1
shift
[[ -f "$config" ]] || { echo "pipeline: no config file $config" >&2; exit 1; }
command -v snakemake > /dev/null || {
  echo "pipeline: snakemake is missing (Debian package snakemake; scripts/setup.sh installs it)" >&2
  exit 1
}
viscell=${VISCELL:-$repo/build/viscell}
[[ -x "$viscell" ]] || { echo "pipeline: no viscell binary at $viscell (run scripts/setup.sh or set VISCELL)" >&2; exit 1; }
export VISCELL=$viscell
# Snakemake runs under Debian's python3 (its shebang); report.py needs numpy and matplotlib there.
snake_python=$(head -1 "$(command -v snakemake)" | sed 's/^#! *//; s/ .*//')
"$snake_python" -c 'import numpy, matplotlib, yaml' 2> /dev/null || {
  echo "pipeline: $snake_python lacks numpy/matplotlib/yaml (Debian packages python3-numpy python3-matplotlib python3-yaml)" >&2
  exit 1
}

args=()
retry=0
for a in "$@"; do
  if [[ "$a" == --retry-failed ]]; then retry=1; else args+=("$a"); fi
done
out=$("$snake_python" -c 'import sys, yaml; print((yaml.safe_load(open(sys.argv[1])) or {}).get("out", "results"))' "$config")
for a in ${args[@]+"${args[@]}"}; do
  [[ "$a" == out=* ]] && out=${a#out=} # --config out=DIR overrides the config's
done
if [[ $retry == 1 && -d "$out" ]]; then
  # A recorded failure is an output; removing its envelope (and the skipped
  # ones after it) and the report that depends on them makes Snakemake redo them.
  rm -f "$out/report/report.html"
  "$snake_python" - "$out" << 'PY'
import json, os, sys
for folder, _, names in os.walk(sys.argv[1]):
    for n in names:
        p = os.path.join(folder, n)
        if n.endswith(".json") and not folder.endswith("/report"):
            try:
                status = json.load(open(p)).get("status")
            except (OSError, ValueError, AttributeError):
                continue
            if status in ("failed", "skipped"):
                os.remove(p)
                print(f"pipeline: will redo {p}")
PY
fi
has_cores=0
for a in ${args[@]+"${args[@]}"}; do
  case "$a" in --cores | --cores=* | -c* | -j* | --jobs | --jobs=*) has_cores=1 ;;
  --profile | --profile=*) has_cores=1; mkdir -p slurm-logs ;; # the Slurm profile's --output folder
  esac
done
[[ $has_cores == 1 ]] || args+=(--cores "$(nproc)")

snakemake -s "$repo/pipelines/Snakefile" --configfile "$config" --keep-going ${args[@]+"${args[@]}"}
summary="$out/report/summary.csv"
if [[ -f "$summary" ]] && "$snake_python" -c 'import csv, sys; sys.exit(any(r["status"] == "failed" for r in csv.DictReader(open(sys.argv[1]))))' "$summary"; then
  exit 0
elif [[ -f "$summary" ]]; then
  echo "pipeline: some steps failed (listed in $out/report/summary.md)" >&2
  exit 3
fi
