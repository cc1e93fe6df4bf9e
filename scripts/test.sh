#!/usr/bin/env bash
# The whole test suite on the build made by scripts/setup.sh, then its hostile-input part once more under
# AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   1. ctest on build/ (every test).
#   2. scripts/sanitize.sh on build-asan/, limited to the format library's tests and the reliability tests
#      that feed q3light broken, hostile and huge input, kill it, fill its disk and check its numerics:
#      the code that must never read out of bounds. The nightly-style scripts/sanitize.sh with no
#      arguments runs the whole suite that way (docs/reliability.md).
#
# Q3LIGHT_TEST_SANITIZE=0 skips step 2 (a quick local run).
set -euo pipefail
cd "$(dirname "$0")/.."
# Each part's wall time goes to the log, so that a slow CI run says where its time went.
timed() { # timed NAME COMMAND...
  local name=$1 start=$SECONDS
  shift
  "$@"
  echo "test.sh: $name took $((SECONDS - start)) s"
}
build() { cmake --build build -j"$(nproc)" | { grep -vE '^\[[0-9]+/[0-9]+\]' || true; }; }
timed "the build" build
timed "the tests" ctest --test-dir build --output-on-failure -j"$(nproc)" --timeout 900

if [ "${Q3LIGHT_TEST_SANITIZE:-1}" != 0 ]; then
  echo "== the format library and reliability tests under ASan + UBSan (build-asan)"
  # The determinism test on oacmpdm5 lights a real map with bounces twice: too slow under ASan, and it
  # checks bytes, not memory safety. The one on the Cornell box stays: it runs every optional pass
  # (bounce, dirt, floodlight, deluxe, external lightmaps) under the sanitizers.
  timed "the sanitizer build and its tests" env SANITIZE_TARGETS="q3light bsp_tests reliability_tests" \
    scripts/sanitize.sh -L '^(bsp|reliability)$' -E '^Determinism\.Radiosity'
fi
