#!/usr/bin/env bash
# Proves the README's two commands on a fresh Debian 12 machine: makes a minimal bookworm root with
# debootstrap, copies this working tree into it, and runs inside it (chroot, with /proc, /dev, /dev/pts
# and /sys bound) exactly what a new user runs:
#
#   1. scripts/setup.sh             (installs every package, builds)
#   2. scripts/light-default-map.sh (the main job on the default map)
#   3. scripts/test.sh              (the whole test suite; what .ci/run runs)
#
# printing each step's wall time, and writes the result with its date to docs/fresh-check.md. Run it
# before every change of the package list or the build (README). It is not part of .ci/run: it takes
# about half an hour and needs root.
#
#   sudo scripts/fresh-check.sh [ROOT_DIR]     default ROOT_DIR: /var/tmp/q3light-fresh (wiped first)
#
# The packages come from the apt sources this machine is configured with (read from apt itself, so the
# repository names no mirror), and the host's Acquire settings are copied in with them.
set -euo pipefail
cd "$(dirname "$0")/.."
top=$PWD
root=${1:-/var/tmp/q3light-fresh}
suite=bookworm
log=$root.log

[ "$(id -u)" -eq 0 ] || { echo "fresh-check: needs root (debootstrap, chroot, mounts)" >&2; exit 2; }
command -v debootstrap >/dev/null || { echo "fresh-check: needs debootstrap (apt-get install debootstrap)" >&2; exit 2; }

# The configured sources, as "URI SUITE COMPONENT" lines (main and the suite's -updates/-security).
mapfile -t sources < <(apt-get indextargets --format '$(REPO_URI) $(RELEASE) $(COMPONENT)' 'Identifier: Packages' |
  awk -v s="$suite" '$2 == s || $2 == s "-updates" || $2 == s "-security"' | sort -u)
mirror=$(printf '%s\n' "${sources[@]}" | awk -v s="$suite" '$2 == s { print $1; exit }')
[ -n "$mirror" ] || { echo "fresh-check: no $suite source in this machine's apt configuration" >&2; exit 2; }

mounted=()
cleanup() {
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do umount -l "${mounted[i]}" 2>/dev/null || true; done
}
trap cleanup EXIT

now() { date +%s; }
declare -A seconds status
step() { # step NAME COMMAND...: runs and times one step, its output to the log
  local name=$1 start rc
  shift
  echo "== $name" | tee -a "$log"
  start=$(now)
  set +e
  "$@" >>"$log" 2>&1
  rc=$?
  set -e
  seconds[$name]=$(($(now) - start))
  status[$name]=$([ $rc -eq 0 ] && echo passed || echo "failed (exit $rc)")
  echo "   $name: ${status[$name]} in ${seconds[$name]} s" | tee -a "$log"
  return $rc
}

in_root() { chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 \
  TERM=dumb bash -c "cd /root/q3light && $1"; }

# Read before the page is rewritten (the rewrite itself would count as a local change).
changes=$(git -C "$top" status --porcelain --untracked-files=no -- . ':!docs/fresh-check.md')
report() {
  local result=$1 order=(debootstrap copy setup main-job tests)
  {
    echo "# Fresh-machine check"
    echo
    echo "The README's two commands, run by \`scripts/fresh-check.sh\` in a fresh Debian 12 root (debootstrap"
    echo "\`--variant=minbase $suite\`, nothing else installed), as root in a chroot. Rerun it before every change of"
    echo "the package list or the build."
    echo
    echo "Last run: $(date -u '+%Y-%m-%d %H:%M UTC'), commit \`$(git -C "$top" rev-parse --short HEAD)\`$(
      [ -n "$changes" ] && echo ' with local changes'), $(nproc) cores: **$result**."
    echo
    echo "| step | what | result | wall time |"
    echo "|---|---|---|---|"
    local what
    for s in "${order[@]}"; do
      case $s in
        debootstrap) what="debootstrap --variant=minbase $suite" ;;
        copy) what="the working tree copied in" ;;
        setup) what="\`scripts/setup.sh\`" ;;
        main-job) what="\`scripts/light-default-map.sh\`" ;;
        tests) what="\`scripts/test.sh\`" ;;
      esac
      [ -n "${status[$s]:-}" ] && echo "| $s | $what | ${status[$s]} | ${seconds[$s]} s |"
    done
    if [ -n "${tests_line:-}" ]; then
      echo
      echo "Test summary (the normal suite, then the sanitized part): $tests_line"
    fi
    if [ -n "${parts:-}" ]; then
      echo
      echo "Where the time of the test step went:"
      echo
      printf '%s\n' "$parts" | sed 's/^/- /'
    fi
    if [ -n "${spans:-}" ]; then
      echo
      echo "The compiles alone (ninja's log: first start to last end; the setup step's rest is apt and CMake):"
      echo
      printf '%s\n' "$spans" | sed 's/^/- /'
    fi
  } >"$top/docs/fresh-check.md"
  echo "fresh-check: $result; docs/fresh-check.md written, full log in $log"
}

: >"$log"
echo "fresh-check: root $root, mirror $mirror, log $log"
cleanup_root() { # a previous run's mounts and files
  for m in dev/pts dev proc sys; do umount -l "$root/$m" 2>/dev/null || true; done
  rm -rf "$root"
}
cleanup_root

step debootstrap debootstrap --variant=minbase "$suite" "$root" "$mirror" || { report failed; exit 1; }
printf 'deb %s %s %s\n' $(printf '%s\n' "${sources[@]}") >"$root/etc/apt/sources.list"
for f in /etc/apt/apt.conf.d/*; do
  grep -q '^Acquire::' "$f" 2>/dev/null && cp "$f" "$root/etc/apt/apt.conf.d/"
done
cp /etc/resolv.conf "$root/etc/resolv.conf"
for m in proc sys dev dev/pts; do
  mount --bind "/$m" "$root/$m"
  mounted+=("$root/$m")
done

copy_tree() { # tracked and untracked files, not the ignored ones (build folders)
  mkdir -p "$root/root/q3light"
  git -C "$top" ls-files -z --cached --others --exclude-standard |
    while IFS= read -r -d '' f; do [ -e "$top/$f" ] && printf '%s\0' "$f"; done |
    tar -C "$top" --null -T - -cf - | tar -C "$root/root/q3light" -xf -
}
step copy copy_tree || { report failed; exit 1; }
step setup in_root scripts/setup.sh || { report failed; exit 1; }
step main-job in_root scripts/light-default-map.sh || { report failed; exit 1; }
rc=0
step tests in_root scripts/test.sh || rc=$?
tests_line=$(grep -E 'tests passed|tests failed' "$log" | tr '\n' ';' | sed 's/;$//; s/;/; /g')
parts=$(grep -E '^(test|sanitize)\.sh: ' "$log")
spans=$(for b in build build-asan; do
  f=$root/root/q3light/$b/.ninja_log
  [ -f "$f" ] && awk -F'\t' -v b="$b" 'NR > 1 { if ($2 > end) end = $2; cpu += $2 - $1 }
    END { printf "%s/: %.0f s, %.0f s of compile and link jobs\n", b, end / 1000, cpu / 1000 }' "$f"
done)
report "$([ $rc -eq 0 ] && echo passed || echo failed)"
exit $rc
