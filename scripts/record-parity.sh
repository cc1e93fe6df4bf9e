#!/usr/bin/env bash
# Records q3map2's lighting of the parity maps as fingerprints, the references of the parity tests
# (tests/diff/test_parity.cpp), so that the suite measures parity without q3map2:
#
#   scripts/record-parity.sh                 # every map and option set
#   scripts/record-parity.sh oacmpdm8 fast   # one map, one option set
#
# Maps: oacmpdm5, oacmpdm8 and oacmpctf1 with every set, oacmpdm6 with -fast. Inputs: maps/parity/MAP.{bsp,srf}, what q3map2 2.5.17n's BSP stage made of the OACMP .map sources
# (`-bsp -meta`, then `-vis -saveprt`: the unlit BSP Radiant's light stage gets), and the .map itself from
# OpenArena's z_oacmp-volume1-v3.pk3 (its light entities). q3map2 lights a copy with each option set;
# `q3light fingerprint` keeps per-surface means and samples, vertex colours, grid cells, page count and
# luxel noise in tests/diff/data/parity/MAP/SET.json (tens of kilobytes). Needs ../shared/peer/q3map2
# (PEER=...) and a built q3light (Q3LIGHT=..., default build/q3light/q3light). Run it again when the
# inputs or the option sets change; the tests read the option set from each file's "source".
# KEEP=DIR keeps q3map2's lit BSPs in DIR/MAP-SET/ and fingerprints those already there again instead of
# lighting anew (for a change of the fingerprint itself, not of its inputs).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PEER=${PEER:-$ROOT/../shared/peer}
Q3MAP2=$PEER/q3map2
Q3LIGHT=${Q3LIGHT:-$ROOT/build/q3light/q3light}
OA=/usr/share/games/openarena
THREADS=${THREADS:-2}
[[ -x $Q3MAP2 ]] || { echo "record-parity.sh: no q3map2 at $Q3MAP2 (set PEER)" >&2; exit 2; }
[[ -x $Q3LIGHT ]] || { echo "record-parity.sh: no q3light at $Q3LIGHT (set Q3LIGHT)" >&2; exit 2; }
[[ -f $OA/baseoa/z_oacmp-volume1-v3.pk3 ]] || { echo "record-parity.sh: OpenArena data missing (scripts/setup.sh)" >&2; exit 2; }

# The option sets of the parity issue, by name (the file name of each fingerprint).
declare -A SETS=(
  [fast]="-fast"
  [defaults]=""
  [bounce]="-fast -samples 2 -bounce 2"
  [super]="-super 2 -filter"
  [deluxe]="-deluxe"
  [dirty]="-dirty"
)
MAPS=(oacmpdm5 oacmpdm8 oacmpctf1 oacmpdm6)
[[ $# -ge 1 ]] && MAPS=("$1")
NAMES=(fast defaults bounce super deluxe dirty)
[[ $# -ge 2 ]] && NAMES=("$2")
# The issue's three maps take every set; the others (not tuned to) `-fast` only.
setsOf() { # MAP, the number of the script's arguments
  if [[ $2 -lt 2 && $1 != oacmpdm5 && $1 != oacmpdm8 && $1 != oacmpctf1 ]]; then echo fast; else echo "${NAMES[@]}"; fi
}

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# q3map2 reads only the shader files named in scripts/shaderlist.txt: a game folder of links to the pk3s.
GAME=$WORK/game
mkdir -p "$GAME/baseoa/scripts"
for f in "$OA"/baseoa/*.pk3; do ln -s "$f" "$GAME/baseoa/"; done
for f in "$OA"/baseoa/*.pk3; do unzip -Z1 "$f" 2>/dev/null | grep -i '^scripts/.*\.shader$' || true; done |
  sed 's#^scripts/##; s#\.shader$##' | sort -u >"$GAME/baseoa/scripts/shaderlist.txt"

for map in "${MAPS[@]}"; do
  mkdir -p "$ROOT/tests/diff/data/parity/$map"
  for name in $(setsOf "$map" $#); do
    opts=${SETS[$name]}
    d=${KEEP:-$WORK}/$map-$name
    start=$(date +%s.%N)
    if [[ -n ${KEEP:-} && -f $d/$map.bsp && -f $d/lit ]]; then
      echo "record-parity.sh: $map $name: q3map2's result kept in $d" >&2
    else
      rm -rf "$d"
      mkdir -p "$d"
      cp "$ROOT/maps/parity/$map.bsp" "$ROOT/maps/parity/$map.srf" "$d/"
      unzip -p "$OA/baseoa/z_oacmp-volume1-v3.pk3" "sources/maps/$map.map" >"$d/$map.map"
      # shellcheck disable=SC2086 # the options are words
      (cd "$d" && "$Q3MAP2" -game quake3 -fs_basepath "$GAME" -fs_basegame baseoa -threads "$THREADS" \
        -light $opts "$map.bsp" >light.log 2>&1) ||
        { echo "record-parity.sh: q3map2 failed on $map $opts, see:" >&2; tail -5 "$d/light.log" >&2; exit 1; }
      touch "$d/lit"
    fi
    seconds=$(echo "$(date +%s.%N) - $start" | bc)
    out=$ROOT/tests/diff/data/parity/$map/$name.json
    "$Q3LIGHT" fingerprint "$d/$map.bsp" "$out" --source "q3map2 2.5.17n -light $opts"
    printf '%-10s %-10s %-28s q3map2 %6.1f s  %s\n' "$map" "$name" "${opts:-(defaults)}" "$seconds" \
      "$(du -k "$out" | cut -f1) KiB"
  done
done
