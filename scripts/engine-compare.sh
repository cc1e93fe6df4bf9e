#!/usr/bin/env bash
# Measures q3view's engine mode against the real engine: renders the same cameras in ioquake3 (Debian's
# openarena and ioquake3 packages, under Xvfb with Mesa's software GL) and in q3view, and prints the mean
# absolute difference per channel (0..255) for each camera. Not part of the test suite: it needs the game.
#
#   scripts/engine-compare.sh [--build DIR] [--out DIR] [--size WxH] [--renderer opengl1|opengl2]
#                             [--only NAME] [--camera "NAME MAP X Y Z YAW PITCH"]... [--picmip N]
#                             [--install] [--reference]
#
# --camera replaces the built-in cameras (repeatable; any map in the OpenArena pk3s; pitch as the game's).
# --picmip N runs both with r_picmip N (the game's default is 1; 0 here unless given).
#
# --reference also takes the game's 320x240 picture of the first camera into
# tests/viewer/data/engine_reference.png (what the viewer_engine test compares q3view with).
#
# How the game is made to show an exact camera: the map is copied with its intermission point moved to the
# camera (q3view-camera-map; pickups and flags removed, since q3view draws no game entities), loaded with
# +devmap, and `levelshot` sends the player straight to the intermission, where the view is exactly that
# point and those angles (fov 90), with the 2D drawing off. The game runs with cg_draw2D 0, cg_drawGun 0,
# r_picmip 0 (full-size textures, as q3view loads them) in an 800x600 window; everything else is the
# game's default. The renderer is the classic one (opengl1) unless --renderer opengl2 is given: Debian's
# default opengl2 renderer tone-maps every frame with an exposure it adapts to the picture (r_hdr,
# r_toneMap, r_autoExposure), which no fixed mapping of the map's data reproduces; docs/viewer.md has both
# sets of figures.
set -euo pipefail

here="$(cd "$(dirname "$0")/.." && pwd)"
build="$here/build"
out="$here/build/engine-compare"
size="800x600"
renderer="opengl1"
only=""
install=0
reference=0
picmip=0
custom=()
while [[ $# -gt 0 ]]; do
    case "$1" in
    --build) build="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --renderer) renderer="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --camera) custom+=("$2"); shift 2 ;;
    --picmip) picmip="$2"; shift 2 ;;
    --install) install=1; shift ;;
    --reference) reference=1; shift ;;
    -h | --help) sed -n '2,26p' "$0"; exit 0 ;;
    *) echo "engine-compare.sh: unknown option $1" >&2; exit 2 ;;
    esac
done

basepath=/usr/share/games/openarena
engine=/usr/lib/ioquake3/ioquake3
pk3="$basepath/baseoa/z_oacmp-volume1-v3.pk3"
missing=()
[[ -x "$engine" ]] || missing+=(ioquake3)
[[ -x /usr/games/openarena ]] || missing+=(openarena)
command -v Xvfb >/dev/null || missing+=(xvfb)
command -v unzip >/dev/null || missing+=(unzip)
[[ -f "$pk3" ]] || missing+=(openarena-oacmp1)
if [[ ${#missing[@]} -gt 0 ]]; then
    if [[ $install -eq 1 ]]; then
        apt-get install -y --no-install-recommends "${missing[@]}"
    else
        echo "engine-compare.sh: needs the game: apt-get install -y --no-install-recommends ${missing[*]}" >&2
        echo "(or run with --install)" >&2
        exit 2
    fi
fi
q3view="$build/viewer/q3view"
camera_map="$build/viewer/q3view-camera-map"
for tool in "$q3view" "$camera_map"; do
    [[ -x "$tool" ]] || { echo "engine-compare.sh: $tool not built (cmake --build $build --target q3view q3view-camera-map)" >&2; exit 2; }
done

# name map x y z yaw pitch (the game's angles: pitch positive looks down)
cameras=(
    "dm5-court oacmpdm5 700 -700 120 180 10"
    "dm5-spawn oacmpdm5 -328 -1320 275 87 -15"
    "dm8-hall oacmpdm8 336 -376 344 0 5"
    "dm8-open oacmpdm8 -64 256 200 225 -10"
    "ctf1-base oacmpctf1 -6112 704 -85 90 0"
    "ctf1-mid oacmpctf1 16 328 195 270 5"
)

[[ ${#custom[@]} -gt 0 ]] && cameras=("${custom[@]}")

mkdir -p "$out"
work="$(mktemp -d)"
xvfb_pid=""
cleanup() {
    [[ -n "$xvfb_pid" ]] && kill "$xvfb_pid" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT

# Xvfb on a display number it picks itself.
exec {display_fd}<> <(:)
Xvfb -displayfd "$display_fd" -screen 0 1024x768x24 -nolisten tcp >"$work/xvfb.log" 2>&1 &
xvfb_pid=$!
display=""
for _ in $(seq 150); do
    read -r -t 0.2 display <&"$display_fd" && break || true
done
[[ -n "$display" ]] || { echo "engine-compare.sh: Xvfb did not start" >&2; exit 1; }
export DISPLAY=":$display"

home="$work/home"
mkdir -p "$home/baseoa/maps"

# game_shot NAME MAP X Y Z YAW PITCH WIDTH HEIGHT OUT.tga
game_shot() {
    local name="$1" map="$2" x="$3" y="$4" z="$5" yaw="$6" pitch="$7" width="$8" height="$9" result="${10}"
    local source=""
    for archive in "$basepath"/baseoa/*.pk3; do
        unzip -l "$archive" "maps/$map.bsp" >/dev/null 2>&1 && source="$archive"
    done
    [[ -n "$source" ]] || { echo "engine-compare.sh: no maps/$map.bsp in $basepath/baseoa" >&2; return 1; }
    unzip -p "$source" "maps/$map.bsp" >"$work/$map.bsp"
    "$camera_map" "$work/$map.bsp" "$home/baseoa/maps/q3cmp_$name.bsp" "$x" "$y" "$z" "$yaw" "$pitch"
    cat >"$home/baseoa/q3cmp.cfg" <<EOF
devmap q3cmp_$name
wait 150
levelshot
wait 60
screenshot
wait 5
quit
EOF
    rm -rf "$home/baseoa/screenshots"
    local cvars=(+set fs_homepath "$home" +set r_fullscreen 0 +set r_mode -1 +set r_customwidth "$width"
        +set r_customheight "$height" +set r_picmip "$picmip" +set cg_draw2D 0 +set cg_drawGun 0 +set com_introplayed 1
        +set s_initsound 0 +set sv_pure 0 +set bot_enable 0 +set in_nograb 1)
    cvars+=(+set cl_renderer "$renderer")
    timeout 240 /usr/games/openarena "${cvars[@]}" +exec q3cmp.cfg >"$out/$name-game.log" 2>&1 || true
    local shot="$home/baseoa/screenshots/shot0000.tga"
    [[ -f "$shot" ]] || { echo "engine-compare.sh: the game wrote no screenshot for $name (see $out/$name-game.log)" >&2; return 1; }
    mv "$shot" "$result"
}

printf '%-10s %-10s %7s %7s %7s %7s\n' camera map R G B mean
worst=0
for camera in "${cameras[@]}"; do
    read -r name map x y z yaw pitch <<<"$camera"
    [[ -n "$only" && "$only" != "$name" ]] && continue
    width="${size%x*}" height="${size#*x}"
    game_shot "$name" "$map" "$x" "$y" "$z" "$yaw" "$pitch" "$width" "$height" "$out/$name-game.tga"
    line="$("$q3view" "maps/$map.bsp" -fs_basepath "$basepath" -fs_basegame baseoa --camera "$x" "$y" "$z" "$yaw" "$pitch" \
        --size "$size" --picmip "$picmip" --screenshot "$out/$name-q3view.png" --compare "$out/$name-game.tga" 2>"$out/$name-q3view.log" |
        grep '^mean absolute difference')"
    read -r r g b m <<<"$(sed -E 's/.*R ([0-9.]+) G ([0-9.]+) B ([0-9.]+) mean ([0-9.]+).*/\1 \2 \3 \4/' <<<"$line")"
    printf '%-10s %-10s %7s %7s %7s %7s\n' "$name" "$map" "$r" "$g" "$b" "$m"
    worst="$(awk -v a="$worst" -v b="$r" -v c="$g" -v d="$b" 'BEGIN { m = a; if (b > m) m = b; if (c > m) m = c; if (d > m) m = d; print m }')"
    if [[ $reference -eq 1 && "$camera" == "${cameras[0]}" ]]; then
        mkdir -p "$here/tests/viewer/data"
        game_shot "$name" "$map" "$x" "$y" "$z" "$yaw" "$pitch" 320 240 "$work/reference.tga"
        command -v oiiotool >/dev/null || { echo "engine-compare.sh: --reference needs oiiotool (openimageio-tools)" >&2; exit 2; }
        oiiotool "$work/reference.tga" -o "$here/tests/viewer/data/engine_reference.png"
        echo "reference: tests/viewer/data/engine_reference.png ($name, 320x240)"
    fi
done
echo "largest per-channel mean absolute difference: $worst (target <= 6); images in $out"
