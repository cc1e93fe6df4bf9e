#!/usr/bin/env bash
# The whole test suite (ctest) on the build made by scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --build build -j"$(nproc)" | { grep -vE '^\[[0-9]+/[0-9]+\]' || true; }
ctest --test-dir build --output-on-failure -j"$(nproc)" --timeout 900
