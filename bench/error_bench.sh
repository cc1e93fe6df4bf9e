#!/usr/bin/env bash
# Run time against true error, q3light beside q3map2: each tool lights the same unlit input with a ladder
# of option sets (all with -bounce N), and each result's lightmaps are compared with a converged reference
# that none of the configurations shares. Not a test: it writes a CSV and an SVG plot.
#
#   bench/error_bench.sh [--maps cornell_bright,oacmpdm5,oacmpdm8] [--bounces 2] [--quick] [--out DIR]
#
# Reference: q3light at 1-luxel patches (-bouncepatch 1), 16× the default rays (-bouncerays 1024) and
# -super 2, lit twice with two seeds of its own (-bounceseed 101 and 202). The error of a configuration C
# is the RMS over the lightmaps' samples of C − A (`q3light diff A C`, 0–255 units) with A's own noise
# taken out: A and B differ by noise only, so var(A) = RMS(A − B)² / 2 and the true error is
# √(RMS(C − A)² − var(A)). It is also given as a percentage of the mean bounced light (A minus the
# reference's direct light). q3light's configurations use a third seed (-bounceseed 303); q3map2 has none.
# q3map2's figures include its own model's differences from the reference (its low outer luxel ring, its
# -fast cuts): what a designer would see as error against the converged lighting.
#
# --quick leaves out the slow rungs (q3map2 without -fast, -super 2). Output: DIR/error_bench.csv and
# DIR/error_bench.svg (DIR: docs, by default; bench/plot_error.py draws the plot). Work files under
# $BENCH_DIR (default /tmp/q3light-bench).
set -euo pipefail
cd "$(dirname "$0")/.."
maps=cornell_bright,oacmpdm5,oacmpdm8
bounces=2
quick=0
threads=2
out=docs
while [[ $# -gt 0 ]]; do
  case $1 in
  --maps) maps=$2; shift 2 ;;
  --bounces) bounces=$2; shift 2 ;;
  --quick) quick=1; shift ;;
  --threads) threads=$2; shift 2 ;;
  --out) out=$2; shift 2 ;;
  *) echo "error_bench: unknown argument $1" >&2; exit 2 ;;
  esac
done
root=${BENCH_DIR:-/tmp/q3light-bench}
# shellcheck source=bench/bench_lib.sh
source bench/bench_lib.sh

b="-bounce $bounces"
reference="-super 2 -bouncepatch 1 -bouncerays 1024 $b"
q3lightLadder=("-faster $b" "-fast $b" "-fast -samples 2 $b" "$b" "-samples 2 $b" "-bouncerays 256 $b")
q3map2Ladder=("-faster $b" "-fast $b" "-fast -samples 2 $b")
if ((!quick)); then
  q3lightLadder+=("-super 2 $b")
  q3map2Ladder+=("$b" "-super 2 $b")
fi

# run TOOL MAP TAG OPTIONS...: lights MAP into $root/MAP/error/TAG (once per call), prints "wall cpu".
run() {
  local tool=$1 map=$2 tag=$3; shift 3
  local dir=$root/$map/error/$tag
  unlit "$map" "$dir"
  rm -f "$dir/times"
  timed "$tool" "$map" "$dir" "$@"
  cut -d' ' -f1,2 "$dir/times"
}
# rmse OLD NEW [FIELD]: the lightmaps' RMS difference (or FIELD of q3light diff's lightmap figures).
rmse() {
  "$q3light" diff --json "$root/diff.json" "$1" "$2" >/dev/null 2>&1 || true
  python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['lightmap'][sys.argv[2]])" \
    "$root/diff.json" "${3:-rmse}"
}

mkdir -p "$out"
csv=$out/error_bench.csv
echo "map,tool,options,wall_s,cpu_s,rmse,true_rmse,percent_of_bounced" >"$csv"
echo "error_bench: $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, -bounce $bounces, reference: $reference," \
  "q3map2: ${q3map2:-none}"
for map in ${maps//,/ }; do
  run q3light "$map" refA $reference -bounceseed 101 >/dev/null
  run q3light "$map" refB $reference -bounceseed 202 >/dev/null
  run q3light "$map" refDirect -super 2 >/dev/null
  A=$root/$map/error/refA/$map.bsp
  noise=$(rmse "$A" "$root/$map/error/refB/$map.bsp")
  bounced=$(rmse "$root/$map/error/refDirect/$map.bsp" "$A" mean)
  echo "$map: reference noise RMS(A − B) $noise, mean bounced light $bounced (0–255 units)"
  emit() { # TOOL OPTIONS TAG
    local tool=$1 options=$2 tag=$3 times e
    # shellcheck disable=SC2086
    times=$(run "$tool" "$map" "$tag" $options)
    e=$(rmse "$A" "$root/$map/error/$tag/$map.bsp")
    awk -v m="$map" -v t="$tool" -v o="$options" -v w="${times% *}" -v c="${times#* }" -v e="$e" \
      -v n="$noise" -v bl="$bounced" 'BEGIN {
        v = e * e - n * n / 2; te = v > 0 ? sqrt(v) : 0
        printf "%s,%s,%s,%.2f,%.2f,%.4f,%.4f,%.2f\n", m, t, o, w, c, e, te, (bl > 0 ? 100 * te / bl : 0) }' |
      tee -a "$csv"
  }
  for options in "${q3lightLadder[@]}"; do emit q3light "$options -bounceseed 303" "q3light$(echo "$options" | tr -d ' -')"; done
  if [[ -n $q3map2 ]]; then
    for options in "${q3map2Ladder[@]}"; do emit q3map2 "$options" "q3map2$(echo "$options" | tr -d ' -')"; done
  fi
done
python3 bench/plot_error.py "$csv" "$out/error_bench.svg"
echo "error_bench: $csv, $out/error_bench.svg"
