# Sourced by every example: the repository root as working folder, the binary,
# the shared data, a scratch folder removed on exit, and the Python that
# scripts/setup.sh provides (Debian's /usr/bin/python3 with python3-numpy; the
# python3 first on PATH may be a pyenv one without Debian's modules).
#   V     the viscell binary (VISCELL overrides it; default build/viscell)
#   DATA  ../shared/data
#   OUT   a temporary folder, removed when the example exits
#   PY    the interpreter for inline checks (VISCELL_PYTHON overrides it)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
V=${VISCELL:-build/viscell}
DATA=../shared/data
PY=${VISCELL_PYTHON:-/usr/bin/python3}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

# json_field EXPR: evaluates EXPR with d = the JSON object read from stdin.
json_field() { "$PY" -c "import json,sys; d=json.load(sys.stdin); print(eval(sys.argv[1], {}, {'d': d}))" "$1"; }
