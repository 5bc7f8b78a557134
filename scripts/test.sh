#!/usr/bin/env bash
# The one command that installs, builds and runs every test (README; .ci/run calls it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
start=$(date +%s)
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure --timeout 900
echo "tests: done in $(( $(date +%s) - start )) s"
