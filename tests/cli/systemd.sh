#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# systemd/ checked by systemd's own tools: `systemd-analyze verify` on the units (ExecStart pointed
# at real programs: the booth binary and the source's booth-eject), `systemd-analyze security` at
# most the exposure systemd/README.md states, sysusers and tmpfiles applied to a temporary root,
# the udev rules parsed by `udevadm test` in a private mount namespace (Debian 12's udevadm has no
# `verify`), booth-eject's syntax, and the `cmake --install` layout under DESTDIR.
# Usage: systemd.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
set -euo pipefail
booth=$1
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../systemd" && pwd)
build=$(cd "$(dirname "$booth")/.." && pwd)
max_exposure=0.9  # systemd/README.md; --threshold counts tenths
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"
command -v systemd-analyze >/dev/null ||
  skip_missing_tool "systemd-analyze not installed (Debian package systemd)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
skipped=()

# The units as installed name /usr/bin/boothd and /usr/libexec/booth/booth-eject.
grep -qx 'ExecStart=/usr/bin/boothd --config /etc/booth/booth.toml' "$src/boothd.service" ||
  fail "boothd.service: ExecStart is not '/usr/bin/boothd --config /etc/booth/booth.toml'"
grep -qx 'ExecStart=/usr/libexec/booth/booth-eject /media/booth' "$src/booth-eject.service" ||
  fail "booth-eject.service: unexpected ExecStart"

# 1. verify: copies whose ExecStart names programs that exist here.
mkdir "$tmp/units"
sed "s|^ExecStart=/usr/bin/boothd |ExecStart=$booth |" "$src/boothd.service" >"$tmp/units/boothd.service"
sed "s|^ExecStart=/usr/libexec/booth/booth-eject |ExecStart=$src/booth-eject |" \
  "$src/booth-eject.service" >"$tmp/units/booth-eject.service"
cp "$src/booth-eject.path" "$tmp/units/"
out=$(cd "$tmp/units" && systemd-analyze verify --man=no boothd.service booth-eject.service \
  booth-eject.path 2>&1) || fail "systemd-analyze verify: $out"
[[ -z $out ]] || fail "systemd-analyze verify warned: $out"
echo "verify: boothd.service booth-eject.service booth-eject.path: clean"

# 2. security, offline on the unit file.
threshold=$(awk -v e="$max_exposure" 'BEGIN { printf "%d", e * 10 + 0.5 }')
out=$(cd "$tmp/units" && systemd-analyze security --offline=true --threshold="$threshold" \
  --no-pager boothd.service 2>&1) ||
  fail "boothd.service: exposure above $max_exposure: $(grep 'Overall exposure' <<<"$out")"
grep 'Overall exposure' <<<"$out" | sed 's/^→ //'

# 3. sysusers and tmpfiles on an empty root.
root=$tmp/root
mkdir -p "$root/etc"
systemd-sysusers --root="$root" "$src/booth.sysusers" >/dev/null 2>&1 || fail "systemd-sysusers failed"
line=$(grep '^booth:' "$root/etc/passwd") || fail "sysusers made no booth user"
IFS=: read -r _ _ uid gid gecos home shell <<<"$line"
[[ $home == /var/lib/booth && $shell == /usr/sbin/nologin ]] || fail "booth user: $line"
grep -q "^booth:x:$gid:" "$root/etc/group" || fail "no booth group with gid $gid"
out=$(systemd-tmpfiles --root="$root" --create "$src/booth.tmpfiles" 2>&1) ||
  fail "systemd-tmpfiles: $out"
for want in "var/lib/booth 750 $uid $gid" "var/lib/booth/spool 750 $uid $gid" "media/booth 755 0 0"; do
  read -r path mode u g <<<"$want"
  got=$(stat -c '%a %u %g' "$root/$path" 2>/dev/null) || fail "tmpfiles did not create /$path"
  [[ $got == "$mode $u $g" ]] || fail "/$path: mode/owner '$got', expected '$mode $u $g'"
done
echo "sysusers + tmpfiles: booth ($uid:$gid, $gecos), /var/lib/booth/spool, /media/booth"

# 4. udev rules: udevadm test reads every rules file and names each bad line. Ours goes into a
# private /run/udev/rules.d, with a booth group in a private /etc/group so GROUP= resolves.
if [[ $(id -u) == 0 ]] && command -v udevadm >/dev/null && unshare -m true 2>/dev/null; then
  cp /etc/group "$tmp/group"
  grep -q '^booth:' "$tmp/group" || echo "booth:x:$gid:" >>"$tmp/group"
  dev=/sys/class/mem/null
  [[ -e $dev ]] || dev=$(ls -d /sys/class/*/* | head -1)
  out=$(unshare -m sh -c "mount -t tmpfs tmpfs /run && mkdir -p /run/udev/rules.d &&
    cp '$src/59-booth.rules' /run/udev/rules.d/ && mount --bind '$tmp/group' /etc/group &&
    udevadm test '$dev' 2>&1") || true
  grep -q 'Reading rules file: /run/udev/rules.d/59-booth.rules' <<<"$out" ||
    fail "udevadm test did not read 59-booth.rules: $(tail -5 <<<"$out")"
  bad=$(grep '59-booth.rules:' <<<"$out" || true)
  [[ -z $bad ]] || fail "udev rules: $bad"
  echo "udev: 59-booth.rules parsed without a complaint"
else
  skipped+=("udev rules (needs root, udevadm and unshare -m)")
fi

# 5. booth-eject: shell syntax, and nothing to do when nothing is mounted under the root.
sh -n "$src/booth-eject" || fail "booth-eject: syntax"
out=$("$src/booth-eject" "$tmp/no-media" 2>&1) || fail "booth-eject with nothing mounted: $out"
[[ -z $out ]] || fail "booth-eject printed: $out"

# 6. The install layout (a Debian system's paths) under DESTDIR.
if [[ -f $build/cmake_install.cmake ]] && command -v cmake >/dev/null; then
  stage=$tmp/stage
  DESTDIR=$stage cmake --install "$build" --prefix /usr >/dev/null || fail "cmake --install failed"
  for f in usr/bin/booth usr/bin/boothd etc/booth/booth.toml usr/share/doc/booth/copyright \
    usr/lib/systemd/system/boothd.service usr/lib/systemd/system/booth-eject.path \
    usr/lib/systemd/system/booth-eject.service usr/lib/sysusers.d/booth.conf \
    usr/lib/tmpfiles.d/booth.conf usr/lib/udev/rules.d/59-booth.rules \
    usr/libexec/booth/booth-eject usr/share/booth/ladders/default.toml usr/share/booth/ladders/crowd.toml \
    usr/share/booth/masks/igea-face.toml usr/share/booth/bodies/makehuman/makehuman.toml; do
    [[ -e $stage/$f ]] || fail "install: no /$f"
  done
  ls "$stage"/usr/lib/*/OpenNI2/Drivers/libBoothVirtualKinect.so.0 >/dev/null 2>&1 ||
    fail "install: no OpenNI2 driver under /usr/lib/<multiarch>/OpenNI2/Drivers"
  [[ -x $stage/usr/libexec/booth/booth-eject ]] || fail "install: booth-eject not executable"
  # boothd and booth.toml were "not checked" when missing: the install without its daemon passed.
  [[ -x $stage/usr/bin/boothd ]] || fail "install: /usr/bin/boothd not executable"
  echo "install: $(find "$stage" -type f | wc -l) files under DESTDIR, in Debian's paths"
else
  skipped+=("install layout (no cmake_install.cmake in $build)")
fi

for s in "${skipped[@]}"; do echo "not checked here: $s"; done
echo "systemd: ok"
