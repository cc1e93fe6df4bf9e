#!/usr/bin/env bash
# Fuzzes every parser of the format library with libFuzzer (ASan + UBSan), each for a fixed time, and
# prints executions and coverage per target. See docs/reliability.md.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60 s; targets: all of them)
#
# Environment: FUZZ_BUILD (default build-fuzz), FUZZ_JOBS (parallel libFuzzer workers per target,
# default 1), OPENARENA_BASE (default /usr/share/games/openarena).
# Builds build-fuzz with clang (clang-14 if present), makes the seed corpora from the OpenArena data on
# the first run (fuzz/make_corpus.sh), then runs each target on its corpus folder, which grows with what
# the fuzzer finds (build-fuzz/corpus/<target>/). A crash, leak, timeout or out-of-memory input lands in
# build-fuzz/artifacts/<target>/; the script then exits 1. To keep one as a regression test, copy it to
# tests/reliability/fuzz_regressions/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
shift || true
all_targets=(bsp entities map srf shader pk3 image)
targets=("$@")
((${#targets[@]})) || targets=("${all_targets[@]}")
top=$PWD
build=$(realpath -m "${FUZZ_BUILD:-build-fuzz}")
jobs=${FUZZ_JOBS:-1}
oa_base=${OPENARENA_BASE:-/usr/share/games/openarena}

cc=clang cxx=clang++
command -v clang++-14 >/dev/null && cc=clang-14 cxx=clang++-14
command -v "$cxx" >/dev/null || { echo "fuzz: needs clang (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 1; }
if [ ! -f "$build/build.ninja" ]; then
  CC=$cc CXX=$cxx cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQ3LIGHT_FUZZ=ON \
    -DQ3LIGHT_VIEWER=OFF >/dev/null
fi
cmake --build "$build" --target fuzz_all | { grep -vE '^\[[0-9]+/[0-9]+\]' || true; }
[ -d "$build/corpus/bsp" ] || fuzz/make_corpus.sh "$build/corpus" "$oa_base"

# Longest input per target: enough for the seeds that matter, small enough to stay fast.
max_len() {
  case $1 in
    bsp) echo 32768 ;;
    pk3 | image) echo 16384 ;;
    *) echo 65536 ;;
  esac
}

status=0
summary=()
for t in "${targets[@]}"; do
  bin="$build/fuzz/fuzz_$t"
  [ -x "$bin" ] || { echo "fuzz: no target $t" >&2; exit 2; }
  mkdir -p "$build/corpus/$t" "$build/artifacts/$t"
  log="$build/artifacts/$t/last.log"
  dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="$top/fuzz/dict/$t.dict")
  echo "fuzz: $t for ${seconds}s ..."
  # rss_limit/malloc_limit: an input that makes a parser allocate more than 1 GiB is a finding.
  # timeout: one input taking more than 10 s is a finding (a hang).
  rc=0
  # Run from the artifacts folder: with -jobs, libFuzzer writes a fuzz-N.log per job into the current
  # directory, which must not be the repository.
  (cd "$build/artifacts/$t" &&
    ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1 \
    LSAN_OPTIONS=suppressions="$top/fuzz/lsan.supp" \
    "$bin" "$build/corpus/$t" "${dict[@]}" -max_total_time="$seconds" -max_len="$(max_len "$t")" \
    -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 -print_final_stats=1 \
    -jobs="$jobs" -workers="$jobs" -artifact_prefix="$build/artifacts/$t/" >"$log" 2>&1) || rc=$?
  if ((jobs > 1)); then cat "$build/artifacts/$t"/fuzz-*.log >>"$log" 2>/dev/null && rm -f "$build/artifacts/$t"/fuzz-*.log; fi
  execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{s += $2} END {print s + 0}')
  last=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$last")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$last")
  corpus=$(find "$build/corpus/$t" -type f | wc -l)
  findings=$(find "$build/artifacts/$t" -type f ! -name last.log ! -name 'fuzz-*.log' | wc -l)
  result=ok
  if ((rc != 0)) || ((findings > 0)); then
    result="FINDING (exit $rc, $findings artifact(s) in $build/artifacts/$t; log $log)"
    grep -E 'ERROR: |SUMMARY: |runtime error|invariant broken|deadly signal|uncaught' "$log" | head -n 5 || true
    status=1
  fi
  summary+=("$(printf '%-9s %4ss  executions %10s  cov %6s  ft %7s  corpus %6s  %s' "$t" "$seconds" \
    "$execs" "${cov:-?}" "${ft:-?}" "$corpus" "$result")")
done

echo
echo "fuzz summary ($(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, $cxx):"
printf '  %s\n' "${summary[@]}"
exit $status
