#!/usr/bin/env bash
# The main job on a default map: relights OpenArena's oacmpdm5 (its shipped BSP, lights from its .map
# source; the old lightmap layout is ignored) and writes out/oacmpdm5/maps/oacmpdm5.bsp.
set -euo pipefail
cd "$(dirname "$0")/.."
map=${1:-oacmpdm5}
pk3=/usr/share/games/openarena/baseoa/z_oacmp-volume1-v3.pk3
out=out/$map/maps
mkdir -p "$out"
unzip -p "$pk3" "maps/$map.bsp" >"$out/$map.bsp"
unzip -p "$pk3" "sources/maps/$map.map" >"$out/$map.map"
build/q3light/q3light -light -fast -fs_basepath /usr/share/games/openarena -fs_basegame baseoa "$out/$map.map"
build/q3light/q3light info "$out/$map.bsp" | head -25
echo "lit map: $out/$map.bsp"
