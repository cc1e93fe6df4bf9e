#!/usr/bin/env bash
# Light-stage benchmark: times `q3light -light -fast` (and the default settings) on three OACMP maps,
# relit from their shipped BSPs and .map sources. Prints q3light's per-phase summary (time per phase,
# rays, rays per second, peak memory) for each. Not a test: figures only.
#   bench/light_bench.sh [extra q3light options]
set -euo pipefail
cd "$(dirname "$0")/.."
pk3=/usr/share/games/openarena/baseoa/z_oacmp-volume1-v3.pk3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/maps"
for map in oacmpdm5 oacmpdm8 oacmpctf1; do
  for settings in "-fast" ""; do
    unzip -p "$pk3" "maps/$map.bsp" >"$work/maps/$map.bsp"
    unzip -p "$pk3" "sources/maps/$map.map" >"$work/maps/$map.map"
    echo "== $map ${settings:-(default)} $*"
    /usr/bin/time -f "  wall %e s, user %U s, max RSS %M KiB" \
      build/q3light/q3light -light $settings "$@" --no-backup -fs_basepath /usr/share/games/openarena \
      -fs_basegame baseoa "$work/maps/$map.map" 2>&1 | grep -E "^  |q3light:"
  done
done
