# Shared by the benchmarks (sourced, with `root` and `threads` set): the tools, q3map2's game folder, and
# each map's unlit input, made once by q3map2's own BSP stage and cached under $root.
oa=/usr/share/games/openarena
pk3=$oa/baseoa/z_oacmp-volume1-v3.pk3
testmaps=$(pwd)/maps/testmaps
q3light=$(pwd)/build/q3light/q3light
q3map2=${Q3MAP2:-$(pwd)/../shared/peer/q3map2}
[[ -x $q3map2 ]] && "$q3map2" -help >/dev/null 2>&1 || q3map2=""
mkdir -p "$root"

# q3map2 reads shaders only from the files listed in scripts/shaderlist.txt: a game folder of links.
game=$root/game
if [[ -n $q3map2 && ! -f $game/baseoa/scripts/shaderlist.txt ]]; then
  mkdir -p "$game/baseoa/scripts"
  for f in "$oa"/baseoa/*.pk3; do ln -sf "$f" "$game/baseoa/"; done
  for f in "$oa"/baseoa/*.pk3; do unzip -Z1 "$f" 2>/dev/null | grep -i '^scripts/.*\.shader$' || true; done |
    sed 's#^scripts/##; s#\.shader$##' | sort -u >"$game/baseoa/scripts/shaderlist.txt"
fi

# isTestMap MAP: one of maps/testmaps (game baseq3 there), else an OACMP map (OpenArena's baseoa).
isTestMap() { [[ -f $testmaps/baseq3/maps/$1.map ]]; }

# gameArgs TOOL MAP: the -fs_basepath and -fs_basegame a tool lights MAP with.
gameArgs() {
  if isTestMap "$2"; then
    echo "-fs_basepath $testmaps -fs_basegame baseq3"
  elif [[ $1 == q3map2 || -n $q3map2 ]]; then
    echo "-fs_basepath $game -fs_basegame baseoa"
  else
    echo "-fs_basepath $oa -fs_basegame baseoa"
  fi
}

# unlit MAP DIR: the map's unlit input in DIR (MAP.bsp, .map, .srf).
unlit() {
  local map=$1 dir=$2 cache=$root/$1/unlit
  if [[ ! -f $cache/$map.bsp ]]; then
    rm -rf "$cache"; mkdir -p "$cache"
    if isTestMap "$map"; then
      cp "$testmaps/baseq3/maps/$map".{bsp,srf,map} "$cache/"
    else
      unzip -p "$pk3" "sources/maps/$map.map" >"$cache/$map.map"
      if [[ -n $q3map2 ]]; then
        (cd "$cache" && "$q3map2" -game quake3 -fs_basepath "$game" -fs_basegame baseoa -threads "$threads" \
          -bsp -meta "$map.map" >bsp.log 2>&1 && "$q3map2" -game quake3 -fs_basepath "$game" \
          -fs_basegame baseoa -threads "$threads" -vis -saveprt "$map.bsp" >vis.log 2>&1)
      else
        unzip -p "$pk3" "maps/$map.bsp" >"$cache/$map.bsp"
      fi
    fi
  fi
  rm -rf "$dir"; mkdir -p "$dir"
  cp "$cache/$map".* "$dir/"
}

# timed TOOL MAP DIR OPTIONS...: one light run in DIR; appends "wall user rss_kib" to DIR/times.
timed() {
  local tool=$1 map=$2 dir=$3; shift 3
  local -a command
  # shellcheck disable=SC2207
  local -a where=($(gameArgs "$tool" "$map"))
  if [[ $tool == q3map2 ]]; then
    command=("$q3map2" -game quake3 "${where[@]}" -threads "$threads" -light "$@" "$map.bsp")
  else
    command=("$q3light" -light "$@" -threads "$threads" "${where[@]}" "$map.bsp")
  fi
  (cd "$dir" && /usr/bin/time -f "%e %U %M" -o time.txt "${command[@]}" >light.log 2>&1) ||
    { echo "bench: $tool failed on $map, see $dir/light.log" >&2; exit 2; }
  cat "$dir/time.txt" >>"$dir/times"
}

median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
