#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The replayed booth exporting onto a real FAT32 filesystem (mkfs.vfat, mounted through FUSE with
# fusefat under the media root, found by boothd in the kernel's mount table), and boothd killed
# with SIGKILL at several points of processing and export, then started again: the job finishes
# exactly once, with no partial file on the stick.
# Usage: replay_fat.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
# Three of the six kill points (the capture, after fusion, the export's start) unless
# BOOTH_REPEATS=full (dev full; repeats_sampled in tests/support/cli.sh): each point is a whole
# scan's work, the same threads and code, at 3 to 10 times the time under a sanitizer; one
# (after the fusion) with BOOTH_REPEATS=one, which CI's ThreadSanitizer run sets.
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
here=$(dirname "${BASH_SOURCE[0]}")
source "$here/../support/cli.sh"
source "$here/../support/stick.sh"
stick_require_fat
tmp=$(mktemp -d)
media="$tmp/media"
cleanup() {
  stick_unmount_all
  rm -rf "$tmp"
}
trap cleanup EXIT

source "$(dirname "${BASH_SOURCE[0]}")/../support/boothd.sh"  # check_library, kill_boothd_at

fail() {
  echo "FAIL: $*" >&2
  [[ -f $tmp/log ]] && tail -20 "$tmp/log" >&2
  exit 1
}
mount_stick() { stick_mount "$@"; }
unmount_stick() { stick_unmount "$media/BOOTHSTICK"; }

"$booth" synth "$head_mesh" "$tmp/rec.oni" --frames 180 --resolution 320x240 \
  --degrees-per-frame 2 --seed 1 >/dev/null
common=(--set camera.width=320 --set camera.height=240 --set "storage.media_root=$media"
  --spool "$tmp/spool")

stick_make "$tmp/stick.img" 96M 32 BOOTHSTICK
mount_stick "$tmp/stick.img" "$media/BOOTHSTICK"

# 1. A clean run onto the FAT stick.
"$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" --exit-when-idle "${common[@]}" \
  >"$tmp/log" 2>&1 || fail "boothd exited $?"
grep -q "Exporting --exported--> Done" "$tmp/log" || fail "not exported"
unmount_stick
mount_stick "$tmp/stick.img" "$media/BOOTHSTICK"  # read back through a fresh mount
check_library "$media/BOOTHSTICK" 1 >/dev/null

# 2. SIGKILL at several points, then restart until the job is on the stick: exactly once.
kill_at() {  # pattern in the log at which boothd is killed
  kill_boothd_at "$tmp/log" "log:$1" -- "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" \
    --exit-when-idle "${common[@]}" >/dev/null || fail "boothd never logged '$1'"
}
points=('capturing from' 'step "reconstructed" done' 'step "cleaned" done' 'step "fused" done'
  'step "masked" done' 'Processing --processed--> Exporting')
if [[ ${BOOTH_REPEATS:-} == one ]]; then
  echo "replay_fat: one kill point (BOOTH_REPEATS=one, sanitize tsan-ci's): after the fusion"
  points=('step "fused" done')
elif repeats_sampled replay_fat; then
  points=('capturing from' 'step "fused" done' 'Processing --processed--> Exporting')
fi
expected=1
for point in "${points[@]}"; do
  kill_at "$point"
  # Restart without a press (the same camera, the recording): boothd resumes what the spool holds.
  "$boothd" --replay "$tmp/rec.oni" --gpio-sim "" --set gpio.backend=sim --exit-when-idle \
    "${common[@]}" >"$tmp/log" 2>&1 ||
    fail "restart after a kill at '$point' exited $?"
  # (only the first restart after the cut says it this way; later ones list it as "given up")
  if grep -Eq "job scan-[0-9-]+: the capture was interrupted" "$tmp/log"; then
    # A capture cut short is kept and reported, not processed (nobody turned once). A replay's
    # capture is a 60 ms copy: the kill may also land just after it, and the job goes on.
    [[ $point == 'capturing from' ]] || fail "a kill at '$point' was taken for a cut capture"
  else
    expected=$((expected + 1))
    grep -q "exported to" "$tmp/log" || fail "restart after '$point' did not export"
  fi
  check_library "$media/BOOTHSTICK" "$expected" >/dev/null
done
unmount_stick
mount_stick "$tmp/stick.img" "$media/BOOTHSTICK"
check_library "$media/BOOTHSTICK" "$expected" >/dev/null
echo "replay_fat: ok ($expected sets, killed at ${#points[@]} points)"
