#!/usr/bin/env bash
# Light-stage benchmark: times `q3light -light OPTIONS` on OACMP maps and, when q3map2 is there
# (../shared/peer/q3map2, or $Q3MAP2), q3map2 with the same options on the same unlit input, run
# alternately (q3light, q3map2, q3light, ...) so that both see the same load, and prints the medians of
# wall time, CPU time and peak memory and the ratios. Not a test: figures only.
#
#   bench/light_bench.sh [--maps oacmpdm5,oacmpdm8,oacmpctf1] [--runs 3] [--threads 2] [LIGHT OPTIONS...]
#   bench/light_bench.sh --runs 3 -fast -samples 2 -bounce 2
#
# The unlit input is what q3map2's BSP stage makes of the map's source (`-bsp -meta`, `-vis -saveprt`),
# made once and kept under $BENCH_DIR (default /tmp/q3light-bench); without q3map2, the shipped BSP is
# relit. q3light's summary lines (phases, rays, memory, the bounce line) of the last run are printed too.
set -euo pipefail
cd "$(dirname "$0")/.."
maps=oacmpdm5,oacmpdm8,oacmpctf1
runs=3
threads=2
while [[ $# -gt 0 ]]; do
  case $1 in
  --maps) maps=$2; shift 2 ;;
  --runs) runs=$2; shift 2 ;;
  --threads) threads=$2; shift 2 ;;
  *) break ;;
  esac
done
root=${BENCH_DIR:-/tmp/q3light-bench}
# shellcheck source=bench/bench_lib.sh
source bench/bench_lib.sh

echo "light_bench: $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)," \
  "options: ${*:-(defaults)}, $runs runs, threads $threads, q3map2: ${q3map2:-none}"
printf '%-10s %-8s %9s %9s %9s\n' map tool "wall s" "CPU s" "peak MiB"
for map in ${maps//,/ }; do
  tools=(q3light)
  [[ -n $q3map2 ]] && tools+=(q3map2)
  for tool in "${tools[@]}"; do rm -f "$root/$map/$tool/times"; done
  for ((run = 1; run <= runs; ++run)); do
    for tool in "${tools[@]}"; do
      unlit "$map" "$root/$map/$tool.run"
      timed "$tool" "$map" "$root/$map/$tool.run" "$@"
      mkdir -p "$root/$map/$tool"
      cat "$root/$map/$tool.run/times" >>"$root/$map/$tool/times"
      cp "$root/$map/$tool.run/light.log" "$root/$map/$tool/light.log"
    done
  done
  declare -A wall=() cpu=() rss=()
  for tool in "${tools[@]}"; do
    f=$root/$map/$tool/times
    wall[$tool]=$(cut -d' ' -f1 "$f" | median)
    cpu[$tool]=$(cut -d' ' -f2 "$f" | median)
    rss[$tool]=$(cut -d' ' -f3 "$f" | median | awk '{printf "%.0f", $1 / 1024}')
    printf '%-10s %-8s %9.2f %9.2f %9s\n' "$map" "$tool" "${wall[$tool]}" "${cpu[$tool]}" "${rss[$tool]}"
  done
  if [[ -n $q3map2 ]]; then
    awk -v m="$map" -v a="${wall[q3map2]}" -v b="${wall[q3light]}" -v c="${cpu[q3map2]}" -v d="${cpu[q3light]}" \
      -v e="${rss[q3light]}" -v f="${rss[q3map2]}" \
      'BEGIN {printf "%-10s speed-up %.2fx wall, %.2fx CPU; memory q3light/q3map2 %s/%s MiB\n", m, a / b, c / d, e, f}'
  fi
  grep -E "^  (rays|time|bounce):?" "$root/$map/q3light/light.log" | sed 's/^/    /' || true
done
