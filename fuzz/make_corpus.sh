#!/usr/bin/env bash
# Builds the seed corpora of the fuzz targets from the real data: the OpenArena pk3s, the analytic test
# maps (maps/testmaps) and the small hand-made seeds in fuzz/seeds/. Nothing generated here is committed.
#
#   fuzz/make_corpus.sh OUT [OPENARENA_BASE]     (OPENARENA_BASE default /usr/share/games/openarena)
#
# OUT/<target>/ gets one file per seed. Idempotent: an existing OUT/<target>/ is emptied first.
set -euo pipefail
cd "$(dirname "$0")/.."

out=${1:?usage: fuzz/make_corpus.sh OUT [OPENARENA_BASE]}
oa=${2:-/usr/share/games/openarena}/baseoa
testmaps=maps/testmaps/baseq3
[ -d "$oa" ] || { echo "make_corpus: no OpenArena data at $oa (run scripts/setup.sh)" >&2; exit 1; }
command -v unzip >/dev/null && command -v zip >/dev/null || { echo "make_corpus: needs unzip and zip" >&2; exit 1; }

targets=(bsp entities map srf shader pk3 image)
for t in "${targets[@]}"; do
  rm -rf "${out:?}/$t"
  mkdir -p "$out/$t"
  [ -d "fuzz/seeds/$t" ] && cp fuzz/seeds/"$t"/* "$out/$t/" 2>/dev/null || true
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# int32 little-endian at byte OFFSET of FILE.
le32() { od -An -t d4 -j "$2" -N 4 "$1" | tr -d ' '; }

# Entity lump (lump 0) of a BSP.
entity_lump() {
  local offset length
  offset=$(le32 "$1" 8)
  length=$(le32 "$1" 12)
  dd if="$1" of="$2" bs=1M iflag=skip_bytes,count_bytes skip="$offset" count="$length" status=none
}

# BSP: the small analytic maps whole (the OpenArena BSPs are megabytes: too slow to mutate), plus a
# header with every lump empty.
cp "$testmaps"/maps/*.bsp "$out/bsp/"
{
  printf 'IBSP\x2e\x00\x00\x00'
  for _ in $(seq 17); do printf '\x90\x00\x00\x00\x00\x00\x00\x00'; done
} >"$out/bsp/empty_lumps.bsp"

# Entity lumps: of every BSP in the OpenArena pk3s and the test maps.
for pk3 in "$oa"/*.pk3; do
  while read -r member; do
    name=$(basename "$member" .bsp)
    unzip -p "$pk3" "$member" >"$work/x.bsp"
    entity_lump "$work/x.bsp" "$out/entities/$(basename "$pk3" .pk3)_$name.ent"
  done < <(unzip -Z1 "$pk3" | grep -iE '^maps/[^/]*\.bsp$' || true)
done
for bsp in "$testmaps"/maps/*.bsp; do
  entity_lump "$bsp" "$out/entities/testmaps_$(basename "$bsp" .bsp).ent"
done

# .map sources: the test maps and the two smallest OACMP sources (libFuzzer reads the first -max_len bytes).
cp "$testmaps"/maps/*.map "$out/map/"
for m in oacmpctf1 oacmpdm8; do
  unzip -p "$oa/z_oacmp-volume1-v3.pk3" "sources/maps/$m.map" >"$out/map/$m.map"
done

# .srf: the test maps'.
cp "$testmaps"/maps/*.srf "$out/srf/"

# Shader scripts: every scripts/*.shader of OpenArena and the test shaders.
for pk3 in "$oa"/*.pk3; do
  while read -r member; do
    unzip -p "$pk3" "$member" >"$out/shader/$(basename "$pk3" .pk3)_$(basename "$member")"
  done < <(unzip -Z1 "$pk3" | grep -iE '^scripts/[^/]*\.shader$' || true)
done
cp "$testmaps"/scripts/*.shader "$out/shader/"

# Images: small OpenArena textures of each format, each prefixed with the byte that picks the name the
# image target gives it (0 .tga, 1 .jpg, 2 .png).
pick_images() { # EXTENSION SELECTOR_BYTE COUNT
  unzip -Zl "$oa/pak0.pk3" | awk -v ext="$1" '$4 < 4096 && tolower($NF) ~ ("\\." ext "$") {print $NF}' |
    head -n "$3" | while read -r member; do
      { printf "$2"; unzip -p "$oa/pak0.pk3" "$member"; } >"$out/image/$(echo "$member" | tr / _)"
    done
}
pick_images tga '\x00' 12
pick_images jpg '\x01' 12
pick_images png '\x02' 12
for tga in "$testmaps"/textures/q3light_test/*.tga; do
  [ -f "$tga" ] && { printf '\x00'; cat "$tga"; } >"$out/image/testmaps_$(basename "$tga")"
done

# pk3s: small archives made from real files, stored and deflated, with folder entries.
mkdir -p "$work/pk3/scripts" "$work/pk3/textures/q3light_test" "$work/pk3/maps"
cp "$testmaps"/scripts/q3light_test.shader "$work/pk3/scripts/"
ls "$testmaps"/textures/q3light_test/* >/dev/null 2>&1 &&
  cp "$(ls "$testmaps"/textures/q3light_test/* | head -n 1)" "$work/pk3/textures/q3light_test/"
cp "$testmaps"/maps/furnace.srf "$work/pk3/maps/"
(cd "$work/pk3" && zip -q -r -0 "$work/stored.pk3" . && zip -q -r -9 "$work/deflated.pk3" . &&
  zip -q -D -9 "$work/nofolders.pk3" scripts/q3light_test.shader)
cp "$work"/*.pk3 "$out/pk3/"
printf 'PK\x05\x06\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00' >"$out/pk3/empty.pk3"

for t in "${targets[@]}"; do
  printf '%-9s %5d seeds %8d KiB\n' "$t" "$(find "$out/$t" -type f | wc -l)" "$(du -sk "$out/$t" | cut -f1)"
done
