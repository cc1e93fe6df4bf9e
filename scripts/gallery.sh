#!/usr/bin/env bash
# Renders the images of docs/gallery/ with q3view, off screen (OSMesa; no display needed):
#   - the Phong-model series on a synthetic sphere (one white light, fatt = 1, Ia = 1, Od = 0.8 0.5 0.3):
#     ambient only with Ka = 0.25, 0.50, 0.75; Kd = 0.40 added; Ks = 1.0 added with n = 3, 10, 100;
#   - flat, Gouraud and Phong on a coarse sphere at n = 100;
#   - views of OpenArena's oacmpdm5 from its spawn point (skipped with --no-maps or without the data).
# The tests (tests/viewer/test_viewer_gallery.cpp) run this script and check the images against the equation.
#
# Usage: scripts/gallery.sh [--q3view PATH] [--out DIR] [--size WxH] [--map-size WxH] [--no-maps]
#                           [--basepath DIR]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
q3view=""
out="$root/docs/gallery"
size="480x360"
map_size="640x360"
maps=1
basepath="/usr/share/games/openarena"

while [ $# -gt 0 ]; do
    case "$1" in
    --q3view) q3view="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --map-size) map_size="$2"; shift 2 ;;
    --no-maps) maps=0; shift ;;
    --basepath) basepath="$2"; shift 2 ;;
    -h | --help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "gallery.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done

if [ -z "$q3view" ]; then
    # The most recently built q3view of any build folder.
    q3view="$(ls -t "$root"/build*/viewer/q3view 2>/dev/null | head -n 1 || true)"
fi
if [ -z "$q3view" ] || [ ! -x "$q3view" ]; then
    echo "gallery.sh: no q3view executable (build it, or pass --q3view PATH)" >&2
    exit 1
fi
mkdir -p "$out"

# One light up, left and in front of the sphere; c = (1, 0, 0) so fatt = 1 and Ip = 1.
sphere=(--synthetic sphere --sphere-segments 64 --object-color "0.8 0.5 0.3" --ambient "1 1 1"
        --light "-250 200 200 1 1 1 1 1 0 0" --size "$size")

render() {
    local name="$1"
    shift
    "$q3view" "$@" --screenshot "$out/$name.png" >/dev/null
    echo "$out/$name.png"
}

render ambient_ka025 "${sphere[@]}" --mode phong --material "0.25 0 0 10"
render ambient_ka050 "${sphere[@]}" --mode phong --material "0.50 0 0 10"
render ambient_ka075 "${sphere[@]}" --mode phong --material "0.75 0 0 10"
render diffuse_kd040 "${sphere[@]}" --mode phong --material "0.25 0.40 0 10"
render specular_n003 "${sphere[@]}" --mode phong --material "0.25 0.40 1.0 3"
render specular_n010 "${sphere[@]}" --mode phong --material "0.25 0.40 1.0 10"
render specular_n100 "${sphere[@]}" --mode phong --material "0.25 0.40 1.0 100"

# The same material on a 16 × 8 sphere: facets, blended highlights, and per-pixel highlights.
coarse=("${sphere[@]}" --sphere-segments 16 --material "0.25 0.40 1.0 100")
render coarse_flat_n100 "${coarse[@]}" --mode flat
render coarse_gouraud_n100 "${coarse[@]}" --mode gouraud
render coarse_phong_n100 "${coarse[@]}" --mode phong
render coarse_phong_wireframe "${coarse[@]}" --mode phong --wireframe

if [ "$maps" = 1 ]; then
    if [ ! -d "$basepath/baseoa" ]; then
        echo "gallery.sh: no OpenArena data at $basepath; skipping the map views" >&2
        exit 0
    fi
    map=(maps/oacmpdm5.bsp -fs_basepath "$basepath" -fs_basegame baseoa --size "$map_size")
    render oacmpdm5_engine "${map[@]}" --mode engine
    render oacmpdm5_lightmap "${map[@]}" --mode lightmap
    render oacmpdm5_texture "${map[@]}" --mode texture
    render oacmpdm5_phong "${map[@]}" --mode phong
    render oacmpdm5_flat "${map[@]}" --mode flat
    render oacmpdm5_fog "${map[@]}" --mode engine --fog-params "1 0 128 1536 0.45 0.5 0.6"
fi
