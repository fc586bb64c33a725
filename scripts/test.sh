#!/usr/bin/env bash
# Runs the whole test suite through ctest; exits non-zero on any failure.
#   scripts/test.sh               # everything
#   scripts/test.sh -L unit       # extra arguments go to ctest
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
if [[ ! -f "$BUILD_DIR/CTestTestfile.cmake" ]]; then
  echo "test: no build in $BUILD_DIR/ (run scripts/setup.sh first)" >&2
  exit 2
fi
cmake --build "$BUILD_DIR" -j "${JOBS:-$(nproc)}"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${JOBS:-$(nproc)}" "$@"
