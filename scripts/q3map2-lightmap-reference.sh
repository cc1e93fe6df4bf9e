#!/usr/bin/env bash
# Records q3map2's lightmap allocation on the analytic test maps (maps/testmaps) as the small reference
# file tests/light/data/q3map2_lightmaps.txt: for each map and option set, the number of lightmap pages, and
# for each lightmapped surface its luxel size as its lightmap coordinates give it (0: stored as one texel).
# The tests (LightmapAlloc.TestMapsAgainstQ3map2) compare q3light's output with it; they do not need q3map2.
#
#   scripts/q3map2-lightmap-reference.sh        (needs ../shared/peer/q3map2, see ../shared/peer/README.md)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
Q3MAP2=${Q3MAP2:-$ROOT/../shared/peer/q3map2}
"$Q3MAP2" -help >/dev/null 2>&1 || { echo "q3map2-lightmap-reference.sh: cannot run $Q3MAP2" >&2; exit 2; }
OUT=$ROOT/tests/light/data/q3map2_lightmaps.txt
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
MAPS="cornell cornell_bright furnace furnace_white plates plates_bright pointlights stress_bright stress_huge stress_tiny sun"
OPTIONS=("-fast" "-fast -bounce 2")

{
  echo "# q3map2 $("$Q3MAP2" -help 2>&1 | grep -m1 -o '2\.5\.[0-9a-z]*') lightmaps of maps/testmaps, written by scripts/q3map2-lightmap-reference.sh"
  echo "# map NAME options OPTIONS... pages N luxels L (L: the luxels of all its raw lightmaps, q3map2's log),"
  echo "# then per lightmapped surface: surface INDEX luxel MAP_UNITS"
  echo "# (the world distance over the texel distance of its vertex pair farthest apart in the lightmap; 0: one texel)"
} >"$OUT"
for options in "${OPTIONS[@]}"; do
  for map in $MAPS; do
    rm -rf "$WORK/game"
    cp -r "$ROOT/maps/testmaps" "$WORK/game"
    (cd "$WORK/game/baseq3/maps" &&
      "$Q3MAP2" -game quake3 -fs_basepath "$WORK/game" -fs_basegame baseq3 -threads 2 -light $options "$map.bsp" \
        >"$WORK/$map.log" 2>&1) || { echo "q3map2 failed on $map, see $WORK/$map.log" >&2; exit 2; }
    luxels=$(awk '$2 == "luxels" && NF == 2 { print $1; exit }' "$WORK/$map.log")
    python3 - "$WORK/game/baseq3/maps/$map.bsp" "$map" "$options" "$luxels" >>"$OUT" <<'PY'
import math, struct, sys
path, name, options, luxels = sys.argv[1:5]
data = open(path, 'rb').read()
lumps = [struct.unpack_from('<ii', data, 8 + 8 * i) for i in range(17)]
def lump(i):
    o, n = lumps[i]
    return data[o:o + n]
verts = [struct.unpack_from('<3f2f2f3f4B', lump(10), k) for k in range(0, len(lump(10)), 44)]
surfaces = [struct.unpack_from('<12i12f2i', lump(13), k) for k in range(0, len(lump(13)), 104)]
print('map %s options %s pages %d luxels %s' % (name, options, len(lump(14)) // (128 * 128 * 3), luxels))
for index, s in enumerate(surfaces):
    if s[7] < 0 or s[2] == 4:  # vertex lit, or a flare
        continue
    v = verts[s[3]:s[3] + s[4]]
    best_texels, luxel = 0.0, 0.0
    for a in range(len(v)):
        for b in range(a + 1, len(v)):
            texels = math.hypot((v[a][5] - v[b][5]) * 128, (v[a][6] - v[b][6]) * 128)
            if texels > best_texels:
                best_texels, luxel = texels, math.dist(v[a][0:3], v[b][0:3]) / texels
    print('surface %d luxel %.4f' % (index, luxel if best_texels > 0.5 else 0.0))
PY
  done
done
echo "wrote $OUT"
