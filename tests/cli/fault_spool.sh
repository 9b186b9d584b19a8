#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Fault matrix, the spool and the memory budget, end to end through boothd:
#  1. a spool whose jobs have a truncated, a garbage, a missing and a foreign state file beside a
#     good job: boothd quarantines each damaged one (moved to spool/quarantine/, its files kept),
#     reports it in the log with the file and the reason, and exports the good job; a second start
#     leaves the quarantine alone;
#  2. a memory budget too small for a scan: the press is refused up front, before any job or
#     frame, with Error "over memory budget" and what the scan needs.
# Usage: fault_spool.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
[[ -f $head_mesh ]] || { echo "skip: no $head_mesh"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here="$(dirname "${BASH_SOURCE[0]}")"
source "$here/../support/cli.sh"
source "$here/../support/boothd.sh"

"$booth" synth "$head_mesh" "$tmp/rec.oni" --frames 90 --resolution 320x240 \
  --degrees-per-frame 4 --seed 1 >/dev/null
small=(--set camera.width=320 --set camera.height=240 --set recon.voxel_mm=2
  --set pipeline.head_faces=10000 --set storage.min_spool_free_mb=1 --set storage.obj=false)
spool="$tmp/spool"

# 1. One good job, built and waiting for a stick (no stick: Error "stick missing").
out=$(expect_exit 1 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.3s" --media "$tmp/none" \
  --spool "$spool" --exit-when-idle "${small[@]}")
grep -q "stick missing" <<<"$out" || fail "1: no 'stick missing': $out"
good=$(spool_jobs "$spool")
[[ $(wc -w <<<"$good") == 1 ]] || fail "1: expected one job, found '$good'"
# Four damaged copies of it, each under a job id of its own. (boothd is started again with the same
# command line without a press: the recording stands for a camera that is plugged in.)
damage() {  # id, what
  cp -a "$spool/$good" "$spool/$1"
  case $2 in
    truncated) head -c 40 "$spool/$good/state.json" >"$spool/$1/state.json" ;;
    garbage) printf '\x00\xffnot a state\x01' >"$spool/$1/state.json" ;;
    missing) rm "$spool/$1/state.json" ;;
    foreign) ;;  # the copy's state still names the good job
    *) fail "damage: $2" ;;
  esac
}
damage scan-20200101-000000-1 truncated
damage scan-20200101-000000-2 garbage
damage scan-20200101-000000-3 missing
damage scan-20200101-000000-4 foreign
mkdir -p "$tmp/stick"
out=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "" --set gpio.backend=sim --media "$tmp/stick" \
  --spool "$spool" --exit-when-idle "${small[@]}")
for n in 1 2 3 4; do
  id=scan-20200101-000000-$n
  grep -q "job $id quarantined: $spool/$id/state.json: .*; moved to $spool/quarantine/$id" <<<"$out" ||
    fail "1: $id not reported as quarantined: $out"
  [[ -f $spool/quarantine/$id/capture.oni ]] || fail "1: $id's files were not kept in the quarantine"
done
grep -q "job scan-20200101-000000-1 quarantined: .*not JSON" <<<"$out" || fail "1: truncated: reason: $out"
grep -q "job scan-20200101-000000-3 quarantined: .*state.json: .*No such file" <<<"$out" ||
  grep -q "job scan-20200101-000000-3 quarantined: .*state.json: .*no such file" <<<"$out" ||
  fail "1: missing: reason: $out"
grep -q "job scan-20200101-000000-4 quarantined: .*state.json names job \"$good\"" <<<"$out" ||
  fail "1: foreign: reason: $out"
ids=$(check_library "$tmp/stick" 1)
[[ $ids == "$good" ]] || fail "1: the good job was not exported: '$ids'"
[[ -z $(spool_jobs "$spool") ]] || fail "1: jobs left in the spool: $(spool_jobs "$spool")"
# A second start: nothing new to report, the quarantine kept as it is.
out=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "" --set gpio.backend=sim --media "$tmp/stick" \
  --spool "$spool" --exit-when-idle "${small[@]}")
! grep -q quarantined <<<"$out" || fail "1: the quarantine was reported again: $out"
[[ $(find "$spool/quarantine" -mindepth 1 -maxdepth 1 | wc -l) == 4 ]] || fail "1: quarantine changed"

# 2. A budget of 16 MiB for the default 1.25 mm volume at 320x240 (55 MiB of voxels).
out=$(expect_exit 1 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.3s" --media "$tmp/stick" \
  --spool "$tmp/spool2" --exit-when-idle --set camera.width=320 --set camera.height=240 \
  --set memory.budget_mb=16 --set storage.min_spool_free_mb=1)
grep -Eq "over memory budget: memory.budget_mb = 16: a scan needs [0-9]+ MiB: the reconstruction [0-9]+ MiB \(320x240 frames, 240\^3 voxels of 1.25 mm\)" <<<"$out" ||
  fail "2: no up-front refusal: $out"
need=$(sed -n 's/.*a scan needs \([0-9]*\) MiB:.*/\1/p' <<<"$out" | head -1)
((need > 16)) || fail "2: the need ($need MiB) is not over the budget"
grep -q "Idle --press--> Error" <<<"$out" || fail "2: not refused at the press: $out"
! grep -q "capturing from" <<<"$out" || fail "2: a capture began: $out"
[[ -z $(spool_jobs "$tmp/spool2") ]] || fail "2: a job was made"
# The same scan fits a budget of its need.
out=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.3s" --media "$tmp/stick" \
  --spool "$tmp/spool2" --exit-when-idle "${small[@]}" --set memory.budget_mb=64)
grep -q "Exporting --exported--> Done" <<<"$out" || fail "2: a fitting budget did not scan: $out"
# 3. A spool that fills mid-processing (a 2 MiB tmpfs: the 0.5 MB capture fits, the reconstructed
# mesh does not): Error "spool full" (it was "internal error"), and the start does not count
# towards giving the job up (three did): it waits, not failed, for room. Needs a private mount
# namespace of our own (root, unshare -m).
if [[ $(id -u) == 0 ]] && unshare -m true 2>/dev/null; then
  mkdir -p "$tmp/small-spool"
  # In the namespace: mount, run boothd, then print the job's state.json (the tmpfs goes with it).
  in_small_spool='mount -t tmpfs -o size=2m tmpfs "$1" || exit 9
    spool=$1; shift; rc=0; "$@" || rc=$?
    echo "STATE $(tr -d "\n " <"$spool"/scan-*/state.json)"; exit $rc'
  out=$(expect_exit 1 unshare -m bash -c "$in_small_spool" _ "$tmp/small-spool" "$boothd" \
    --replay "$tmp/rec.oni" --gpio-sim "start@0.3s" --media "$tmp/stick" \
    --spool "$tmp/small-spool" --exit-when-idle "${small[@]}")
  grep -q "boothd: spool full: " <<<"$out" || fail "3: no 'spool full': $out"
  grep -q "No space left on device" <<<"$out" || fail "3: the reason is not the file system's: $out"
  ! grep -q "internal error" <<<"$out" || fail "3: still 'internal error': $out"
  state=$(sed -n 's/^STATE //p' <<<"$out")
  grep -q '"failed":false' <<<"$state" || fail "3: the job was given up: $state"
  grep -q '"attempts":0' <<<"$state" || fail "3: the start counted towards giving the job up: $state"
  [[ -z $(ls -A "$tmp/small-spool") ]] || fail "3: the tmpfs spool leaked out of its namespace"
  spool3="spool full, the job kept, its start not counted"
else
  echo "note: 3 (a spool that fills) skipped: needs root and unshare -m"
  spool3="not run (no root or unshare -m)"
fi
echo "fault_spool: ok (4 damaged state files quarantined and reported, the good job exported; budget refused up front: needs $need MiB of 16; spool full mid-processing: $spool3)"
