#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The Debian package installed the way a technician installs it: into a minimal Debian 12 root
# (debootstrap --variant=minbase, nothing else), with apt, which must bring every run-time
# dependency; then, in that root, `booth synth` records the bundled head and `booth replay` runs
# the whole booth on it, and the set it writes must be whole: every level's .glb, the chained
# lods.glb, a thumbnail per level, the contact sheet and the manifest (no thumbnails meant the
# package lacked Mesa's EGL and DRI drivers). A step of .ci/run (about a minute: a Debian root
# and the package's dependencies from the mirror `dev deps` installs from too).
#   tests/package/minimal_root.sh BUILD_DIR
# Needs root (debootstrap, chroot, a private mount namespace for /proc) and the Debian mirror the
# machine's apt uses. The root is kept in BUILD_DIR/minroot-base (made once) and copied for each
# run into BUILD_DIR/minroot, so that every run installs into a root that has seen no package.
set -euo pipefail
build=$(cd "${1:?usage: minimal_root.sh BUILD_DIR}" && pwd)
root_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
source "$root_dir/tests/support/cli.sh"
[[ $(id -u) == 0 ]] || { echo "SKIP: needs root (debootstrap, chroot)"; exit 77; }
command -v debootstrap >/dev/null || skip_missing_tool "debootstrap is not installed"

# The mirror this machine's apt uses (deb822 sources or a classic sources.list).
mirror=$(sed -n 's/^URIs: *\([^ ]*\).*/\1/p' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1)
[[ -n $mirror ]] || mirror=$(awk '$1 == "deb" && $3 ~ /^bookworm$/ {print $2; exit}' /etc/apt/sources.list 2>/dev/null)
[[ -n $mirror ]] || fail "no Debian mirror in /etc/apt/sources.list.d/*.sources or /etc/apt/sources.list"

say() { printf '\033[1m== minimal root: %s\033[0m\n' "$*" >&2; }

say "the package (cpack -G DEB in $build)"
rm -rf "$build/package"
(cd "$build" && cpack -G DEB -B "$build/package" >/dev/null)
deb=$(ls "$build"/package/booth_*.deb)

base=$build/minroot-base
if [[ ! -x $base/usr/bin/apt-get ]]; then
  say "debootstrap --variant=minbase bookworm (once, into $base)"
  rm -rf "$base"
  debootstrap --variant=minbase bookworm "$base" "$mirror" >"$build/minroot-debootstrap.log" 2>&1 ||
    fail "debootstrap failed: $(tail -5 "$build/minroot-debootstrap.log")"
fi
root=$build/minroot
rm -rf "$root"
cp -a "$base" "$root"
cp "$deb" "$root/tmp/booth.deb"
cp "$root_dir/tests/data/igea-head.ply" "$root/tmp/head.ply"

# In the root, with /proc mounted in a mount namespace of its own (gone when it ends).
in_root() {
  unshare -m bash -c 'mount -t proc proc "$1/proc" && root=$1 && shift && exec chroot "$root" "$@"' \
    _ "$root" "$@"
}

say "apt-get install ./booth.deb (with what it depends on, and nothing it only recommends)"
in_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq >"$build/minroot-apt.log" 2>&1 ||
  fail "apt-get update in the root failed: $(tail -5 "$build/minroot-apt.log")"
in_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
  /tmp/booth.deb >>"$build/minroot-apt.log" 2>&1 ||
  fail "apt-get install of the package failed: $(tail -20 "$build/minroot-apt.log")"

say "booth synth and booth replay in the root"
in_root booth synth /tmp/head.ply /tmp/scan.oni --resolution 320x240 --frames 120 \
  --degrees-per-frame 3 --seed 1 >"$build/minroot-run.log" 2>&1 ||
  fail "booth synth in the root failed: $(tail -5 "$build/minroot-run.log")"
in_root mkdir -p /tmp/stick
in_root booth replay /tmp/scan.oni --media /tmp/stick --spool /tmp/spool \
  --set camera.width=320 --set camera.height=240 >>"$build/minroot-run.log" 2>&1 ||
  fail "booth replay in the root failed: $(tail -20 "$build/minroot-run.log")"
grep -q "no renderer" "$build/minroot-run.log" &&
  fail "the installed booth has no renderer: $(grep 'no renderer' "$build/minroot-run.log")"

set_dir=$(ls -d "$root"/tmp/stick/booth-avatars/*/ | head -1)
[[ -n $set_dir ]] || fail "no set on the stick: $(tail -20 "$build/minroot-run.log")"
for f in lod0.glb lods.glb lod0.png sheet.png manifest.json; do
  [[ -s $set_dir/$f ]] || fail "the set $set_dir has no $f: $(ls "$set_dir")"
done
levels=$(ls "$set_dir"/lod[0-9].glb | wc -l)
thumbs=$(ls "$set_dir"/lod[0-9].png | wc -l)
[[ $levels == "$thumbs" ]] || fail "$levels levels but $thumbs thumbnails in $set_dir"
[[ -s $root/tmp/stick/booth-avatars/index.json ]] || fail "no index.json on the stick"
echo "minimal_root: the package installed into a minimal Debian 12 root with apt; booth replay there wrote a whole set ($levels levels, $thumbs thumbnails, sheet.png)"
