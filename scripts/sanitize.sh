#!/usr/bin/env bash
# The nightly sanitizer run: configures build-asan with -DQ3LIGHT_SANITIZE=ON (AddressSanitizer +
# UndefinedBehaviorSanitizer, no recovery from UB), builds everything and runs the whole ctest suite.
# Any sanitizer report fails the test it happens in: UBSan aborts, ASan and LeakSanitizer exit non-zero,
# and the tests that run the q3light binary also look for reports in its output (docs/reliability.md).
#
#   scripts/sanitize.sh [CTEST_ARGS...]      e.g. scripts/sanitize.sh -R reliability_
#
# Environment: SANITIZE_BUILD (default build-asan), SANITIZE_TARGETS (build only these targets, space
# separated; default all), SANITIZE_JOBS (default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."

build=${SANITIZE_BUILD:-build-asan}
jobs=${SANITIZE_JOBS:-$(nproc)}
# -O1 -g1: the sanitizers need no more to report with file and line, and the build takes a third less
# than at -O2 -g. Test code and the command line's files are compiled at -O0 (tests/CMakeLists.txt,
# q3light/CMakeLists.txt).
if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQ3LIGHT_SANITIZE=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
fi
targets=()
for t in ${SANITIZE_TARGETS:-}; do targets+=(--target "$t"); done
start=$SECONDS
cmake --build "$build" -j"$jobs" "${targets[@]}" | { grep -vE '^\[[0-9]+/[0-9]+\]' || true; }
echo "sanitize.sh: the build took $((SECONDS - start)) s"

# detect_leaks: LeakSanitizer on exit; the suppressions name leaks inside system libraries only.
# halt_on_error / abort_on_error: the first report ends the process with a failure.
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0
# Sanitized code runs several times slower: allow the per-test timeout three times over.
ctest --test-dir "$build" --output-on-failure -j"$jobs" --timeout 2700 "$@"
