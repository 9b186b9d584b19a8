#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The stick's faults (issue 7, sections 1 and 4), injected for real where they can be: FAT images
# made with mkfs.vfat, mounted through FUSE with fusefat under the media root, found by boothd in
# the kernel's mount table; a folder given as the stick where FAT cannot hold the fault (links).
#
# One scan is processed once into a spool (no stick: "stick missing", the job kept as built); every
# case below starts boothd on a copy of that spool and checks the outcome, not just the exit code:
#   - pulled mid-export: fusefat killed (SIGKILL) or the mount detached (umount -l) at spread
#     points of the export, then the image mounted again: no set or index that looks whole but is
#     not, the job still in the spool unless its set is whole on the stick, then the export resumed
#     and completed exactly once (where fusefat's own damage from the kill makes the resume fail,
#     the booth must say so and keep the job, fsck.vfat must find the damage, and the export goes
#     through once the image is repaired: see the comment at the resume);
#   - a full stick (1.5 MiB FAT12 almost filled), a read-only stick (mounted ro), a corrupt file
#     system (random bytes over the FAT), a garbage index.json, links where the booth writes (the
#     library folder, a set's folder, index.json, .lock) and hostile names beside them: the reason
#     in the log and on the LEDs (the error's blink count, ui/README.md), the job kept in the
#     spool, nothing written outside the booth's folder, the bytes that were there unchanged, and
#     the job exported afterwards to a good stick, once.
# Usage: stick.sh BOOTH_BINARY DATA_DIR [POINTS]. Exit 0 = passed, 1 = failed, 77 = skipped.
# POINTS (or BOOTH_FAULT_POINTS) is the number of pulls, default 10 with BOOTH_REPEATS=full (dev
# full), else 3 (repeats_sampled in tests/support/cli.sh: the same export code, which is what a
# sanitizer checks, at 2 to 10 times the time; in CI's normal build a third of the minutes).
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
[[ -f $head_mesh ]] || { echo "skip: no $head_mesh"; exit 77; }
here=$(dirname "${BASH_SOURCE[0]}")
source "$here/../support/cli.sh"
source "$here/../support/stick.sh"
default_points=10
! repeats_sampled fault.stick || default_points=3
points=${3:-${BOOTH_FAULT_POINTS:-$default_points}}
stick_require_fat
tmp=$(mktemp -d)
cleanup() {
  stick_unmount_all
  rm -rf "$tmp"
}
trap cleanup EXIT
log=$tmp/log

fail() {
  echo "FAIL: $*" >&2
  [[ -f $log ]] && tail -15 "$log" >&2
  exit 1
}

"$booth" synth "$head_mesh" "$tmp/rec.oni" --frames 180 --resolution 320x240 \
  --degrees-per-frame 2 --seed 1 >/dev/null
small=(--set camera.width=320 --set camera.height=240)
media=$tmp/media  # the media root of the mounted cases

# The scan, processed once: no stick, so it waits in the spool as built.
out=$(expect_exit 1 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" \
  --media "$tmp/nowhere" --spool "$tmp/master" --exit-when-idle "${small[@]}")
grep -q "stick missing" <<<"$out" || fail "the first run did not wait for a stick: $out"
job=$(basename "$(ls -d "$tmp"/master/scan-*)")
grep -q '"done": "built"' "$tmp/master/$job/state.json" || fail "the job was not kept as built"

# resume SPOOL-NAME ARGS...: boothd on a fresh copy of the master spool (unless it exists), with
# the presses in $presses (none by default), exits when idle; the log in $log, the LED changes in
# $tmp/leds, the exit code in $rc. resume_refused: one press at 8 s, after the first full group
# of error blinks (9 take 4.5 s, then a 1.5 s pause), which acknowledges the error (the booth
# retries: usable again).
presses=""
resume() {
  local spool=$tmp/$1
  shift
  [[ -d $spool ]] || cp -a "$tmp/master" "$spool"
  rm -f "$tmp/leds"
  set +e
  # --replay: a camera that is always there (without one boothd with no work ends in "no camera").
  "$boothd" --replay "$tmp/rec.oni" --spool "$spool" --gpio-sim "$presses" --set gpio.backend=sim \
    --exit-when-idle \
    --led-log "$tmp/leds" "${small[@]}" "$@" >"$log" 2>&1
  rc=$?
  set -e
}
resume_refused() {
  presses="press@8s"
  resume "$@"
  presses=""
}

# expect_kept SPOOL-NAME "ERROR NAME" BLINKS: the export was refused for that reason, in the log
# and on the LEDs (the first complete group of red blinks), and the job is still in the spool,
# built, not given up.
expect_kept() {
  local spool=$tmp/$1 name=$2 blinks=$3
  [[ $rc == 1 ]] || fail "boothd exited $rc, expected 1 (Error)"
  grep -q "boothd: $name: " "$log" || fail "no '$name' in the log"
  grep -q -- "--failed--> Error" "$log" || fail "no Exporting --failed--> Error"
  grep -q -- "Error --press--> " "$log" || fail "the press did not take the booth out of Error"
  grep -q '"done": "built"' "$spool/$job/state.json" || fail "the job is not kept as built"
  grep -q '"failed": false' "$spool/$job/state.json" || fail "the job was given up"
  local got
  got=$(awk '$2 == 2 && $3 == 1 { if (n && $1 - last > 1.0) { print n; done = 1; exit } n++; last = $1 }
    END { if (!done) print "incomplete:" n }' "$tmp/leds")
  [[ $got == "$blinks" ]] || fail "red LED blinked '$got' times in its first group, expected $blinks ($name)"
}

# export_later SPOOL-NAME: the kept job goes to a good stick (a folder), exactly once.
export_later() {
  local good=$tmp/good-$1
  rm -rf "$good"
  mkdir -p "$good"
  resume "$1" --media "$good"
  [[ $rc == 0 ]] || fail "the export to a good stick exited $rc"
  grep -q "job $job: exported to" "$log" || fail "not exported to the good stick"
  [[ ! -d $tmp/$1/$job ]] || fail "the spool still holds the job after a verified export"
  check_library "$good" 1
}

# A tree's listing with every file's SHA-256: what must not change.
snapshot() {
  (cd "$1" && find . -printf '%p %y %l\n' | LC_ALL=C sort && find . -type f -print0 |
    LC_ALL=C sort -z | xargs -0 -r sha256sum)
}

results=()
note() { results+=("$1"); echo "stick: $1"; }

# --- 1. The stick pulled out mid-export, at spread points, then put back ---------------------
# A clean export onto a FAT32 image first: how long it takes on fusefat.
stick_make "$tmp/clean.img" 64M 32 BOOTHSTICK
stick_mount "$tmp/clean.img" "$media/BOOTHSTICK"
resume clean --set "storage.media_root=$media"
[[ $rc == 0 ]] || fail "the clean export exited $rc"
check_library "$media/BOOTHSTICK" 1
span=$(python3 - "$log" <<'EOF'
import re, sys
from datetime import datetime
t = {}
for line in open(sys.argv[1]):
    m = re.match(r"\[(\d+-\d+-\d+ \d+:\d+:\d+\.\d+)\]", line)
    if not m:
        continue
    when = datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S.%f")
    if "--> Exporting" in line and "start" not in t:
        t["start"] = when
    if "exported to" in line:
        t["end"] = when
print(max(0.2, (t["end"] - t["start"]).total_seconds()))
EOF
) || fail "no export timing in the clean run's log"
stick_unmount "$media/BOOTHSTICK"
echo "stick: a clean export onto FAT32 through fusefat takes ${span}s"

whole_at_pull=0
for ((i = 0; i < points; i++)); do
  how=kill
  ((i % 3 == 2)) && how=detach  # every third: umount -l instead of killing the driver
  delay=$(python3 -c "print(round($span * ($i + 0.5) / $points, 3))")
  spool=pull-$i
  img=$tmp/pull.img
  stick_make "$img" 64M 32 BOOTHSTICK
  stick_mount "$img" "$media/BOOTHSTICK"
  cp -a "$tmp/master" "$tmp/$spool"
  "$boothd" --replay "$tmp/rec.oni" --spool "$tmp/$spool" --gpio-sim "" --set gpio.backend=sim \
    --exit-when-idle \
    "${small[@]}" --set "storage.media_root=$media" >"$log" 2>&1 &
  pid=$!
  for _ in $(seq 400); do
    grep -q -- "--> Exporting" "$log" && break
    sleep 0.01
  done
  sleep "$delay"
  if [[ $how == kill ]]; then
    kill -9 "$stick_pid" 2>/dev/null || true
  else
    umount -l "$media/BOOTHSTICK"
  fi
  set +e
  wait "$pid"
  rc=$?
  set -e
  stick_unmount "$media/BOOTHSTICK"
  # The old driver gone (a detached mount's finishes writing first), then put back: the image
  # mounted again, as a person plugs the stick in again.
  for _ in $(seq 100); do
    kill -0 "$stick_pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$stick_pid" 2>/dev/null; then fail "pull $i: fusefat did not exit after the pull"; fi
  stick_mount "$img" "$media/BOOTHSTICK"
  check_no_half_set "$media/BOOTHSTICK"
  # Where the pull landed: the set's files on the stick, its manifest, the index.
  # (no folder yet when the pull came first: find fails, which must not end the script)
  set_files=$({ find "$media/BOOTHSTICK/booth-avatars/$job" -maxdepth 1 -type f ! -name '*.tmp' \
    2>/dev/null || true; } | wc -l)
  stage="$set_files files"
  [[ -f $media/BOOTHSTICK/booth-avatars/$job/manifest.json ]] && stage+=", manifest"
  [[ -f $media/BOOTHSTICK/booth-avatars/index.json ]] && stage+=", index"
  if [[ -d $tmp/$spool/$job ]]; then
    grep -q '"failed": false' "$tmp/$spool/$job/state.json" || fail "pull $i: the job was given up"
    if [[ $rc == 1 ]]; then
      grep -Eq "boothd: stick (removed|unusable|missing): " "$log" ||
        fail "pull $i ($how at ${delay}s): no stick error in the log"
    fi
    outcome="cut"
  else
    # Exported before the pull took effect (a detached mount finishes its open files): the set
    # must be whole on the stick put back.
    check_library "$media/BOOTHSTICK" 1
    whole_at_pull=$((whole_at_pull + 1))
    outcome="done before the pull"
  fi
  resume "$spool" --set "storage.media_root=$media"
  if [[ $rc == 1 && $how == kill ]]; then
    # fusefat killed mid-write leaves the volume dirty with a stale FSInfo (free count, next free
    # cluster), and fusefat, unlike the kernel's vfat, trusts it: on the next mount it hands out
    # clusters that files already use, or refuses writes (EPERM). The booth must then report the
    # stick and keep the job: it does not repair sticks (systemd/README.md, --fsck=no). Accepted
    # only when fsck.vfat finds the damage; then the stick is repaired (fsck.vfat -a, as its owner
    # would) and the export must go through, once.
    grep -Eq "boothd: stick (unusable|removed|full): " "$log" ||
      fail "pull $i ($how at ${delay}s): the resumed export failed without a stick error"
    [[ -d $tmp/$spool/$job ]] || fail "pull $i: the resumed export failed, yet the job left the spool"
    grep -q '"failed": false' "$tmp/$spool/$job/state.json" || fail "pull $i: the job was given up"
    why=$(grep -Eo -m1 "boothd: stick [a-z]+: .{0,160}" "$log")
    stick_unmount "$media/BOOTHSTICK"
    if fsck.vfat -n "$img" >"$tmp/fsck.log" 2>&1; then
      fail "pull $i ($how at ${delay}s): the export failed on a FAT fsck.vfat finds clean: $why"
    fi
    fsck.vfat -a "$img" >/dev/null 2>&1 || true
    fsck.vfat -n "$img" >/dev/null 2>&1 || fail "pull $i: fsck.vfat -a did not repair the image"
    stick_mount "$img" "$media/BOOTHSTICK"
    outcome+="; the resume refused the damaged FAT ($why), fsck.vfat -a repaired it"
    resume "$spool" --set "storage.media_root=$media"
  fi
  [[ $rc == 0 ]] || fail "pull $i ($how at ${delay}s): the resumed export exited $rc"
  check_library "$media/BOOTHSTICK" 1
  [[ ! -d $tmp/$spool/$job ]] || fail "pull $i: the job is still in the spool after the resume"
  # Read back through a fresh mount: what fusefat wrote is on the image.
  stick_unmount "$media/BOOTHSTICK"
  stick_mount "$img" "$media/BOOTHSTICK"
  check_library "$media/BOOTHSTICK" 1
  stick_unmount "$media/BOOTHSTICK"
  echo "stick: pull $i: $how at ${delay}s of ${span}s: $outcome (on the stick: $stage); resumed, exported once"
  rm -rf "$tmp/$spool"
done
# The point of the matrix is pulls that cut an export: if every pull landed after it (a slower
# stick, a faster export than the clean run's), nothing here was tested.
cut=$((points - whole_at_pull))
((cut > 0)) || fail "every one of the $points pulls landed after the export: none cut one"
note "pulled mid-export ($points points over ${span}s, fusefat SIGKILLed or umount -l): resumed, exported once each, $cut cut mid-export, $whole_at_pull whole before the pull"

# --- 2. A full stick: 1.5 MiB FAT12, a person's file filling most of it -----------------------
stick_make "$tmp/full.img" 1536K 12 FULLSTICK
stick_mount "$tmp/full.img" "$media/FULLSTICK"
head -c 1100000 /dev/urandom >"$tmp/holiday.jpg"
cp "$tmp/holiday.jpg" "$media/FULLSTICK/holiday.jpg"
before=$(snapshot "$media/FULLSTICK")
resume_refused full --set "storage.media_root=$media"
expect_kept full "stick full" 4
cmp -s "$tmp/holiday.jpg" "$media/FULLSTICK/holiday.jpg" || fail "full: the person's file changed"
stick_unmount "$media/FULLSTICK"
stick_mount "$tmp/full.img" "$media/FULLSTICK"
check_no_half_set "$media/FULLSTICK"
leftover=$(find "$media/FULLSTICK" -name '*.tmp' | head -1)
[[ -z $leftover ]] || fail "full: a temporary was left: $leftover"
[[ ! -e $media/FULLSTICK/booth-avatars/$job/manifest.json ]] || fail "full: a manifest was written"
stick_unmount "$media/FULLSTICK"
export_later full
note "full stick (1.5 MiB FAT12, 1.1 MB taken): stick full (4 blinks), kept, exported later"

# --- 3. A read-only stick ---------------------------------------------------------------------
stick_make "$tmp/ro.img" 16M 16 ROSTICK
stick_mount "$tmp/ro.img" "$media/ROSTICK"
echo "a person's notes" >"$media/ROSTICK/notes.txt"
stick_unmount "$media/ROSTICK"
sum=$(sha256sum <"$tmp/ro.img")
stick_mount "$tmp/ro.img" "$media/ROSTICK" ro
grep " $media/ROSTICK " /proc/self/mountinfo | grep -Eq ' ro[, ]' || fail "ro: fusefat did not mount read-only"
resume_refused ro --set "storage.media_root=$media"
expect_kept ro "stick unusable" 9
grep -q "read-only" "$log" || fail "ro: the log does not say read-only"
stick_unmount "$media/ROSTICK"
[[ $(sha256sum <"$tmp/ro.img") == "$sum" ]] || fail "ro: the image changed"
export_later ro
note "read-only stick (fusefat -o ro): stick unusable (9 blinks), image unchanged, kept, exported later"

# --- 4. A corrupt file system: random bytes over the FAT ---------------------------------------
stick_make "$tmp/bad.img" 16M 16 BADSTICK
# FAT16 from mkfs.vfat: 4 reserved sectors, then the FATs; overwrite both with noise.
dd if=/dev/urandom of="$tmp/bad.img" bs=512 seek=4 count=64 conv=notrunc status=none
corrupt_mounted=yes
mkdir -p "$media/BADSTICK"
if ! fusefat -o rw+ "$tmp/bad.img" "$media/BADSTICK" >/dev/null 2>&1; then corrupt_mounted=no; fi
stick_mounts+=("$media/BADSTICK")
sleep 0.5
grep -q " $media/BADSTICK " /proc/self/mountinfo || corrupt_mounted=no
resume_refused bad --set "storage.media_root=$media"
if [[ $corrupt_mounted == yes ]]; then
  [[ $rc == 1 || $rc == 0 ]] || fail "corrupt: boothd exited $rc"
  if [[ $rc == 1 ]]; then
    # fusefat counts free clusters in the FAT: noise there reads as no room ("stick full"), or
    # writes fail ("stick unusable"); either way on the LEDs and in the log, the job kept.
    reason=$(grep -Eo "boothd: stick (unusable|full|removed): " "$log" | head -1) ||
      fail "corrupt: no stick error"
    reason=${reason#boothd: }
    reason=${reason%: }
    case $reason in
      "stick full") expect_kept bad "$reason" 4 ;;
      "stick removed") expect_kept bad "$reason" 5 ;;
      *) expect_kept bad "$reason" 9 ;;
    esac
    outcome="$reason on the LEDs and in the log, kept"
  else
    # fusefat wrote into the chains it believes are free: the set must read back whole.
    check_library "$media/BADSTICK" 1
    outcome="exported and verified"
  fi
else
  expect_kept bad "stick missing" 3
  outcome="not mountable: stick missing (3 blinks), kept"
fi
stick_unmount "$media/BADSTICK"
if [[ -d $tmp/bad/$job ]]; then export_later bad; fi
note "corrupt FAT (64 random sectors over the FATs): $outcome; exported later to a good stick"

# --- 5-9. What is on the stick is not the booth's (a folder as the stick: FAT has no links) ----
outside=$tmp/outside
mkdir -p "$outside"
echo "not the booth's" >"$outside/victim"
hostile() {  # NAME SETUP-FUNCTION
  local name=$1 setup=$2 stick=$tmp/stick-$1
  rm -rf "$stick"
  mkdir -p "$stick"
  "$setup" "$stick"
  local before_out before_stick
  before_out=$(snapshot "$outside")
  before_stick=$(snapshot "$stick" | grep -v '/\.lock' || true)
  resume_refused "$name" --media "$stick"
  expect_kept "$name" "stick unusable" 9
  [[ $(snapshot "$outside") == "$before_out" ]] || fail "$name: something changed outside the stick"
  local after_stick
  after_stick=$(snapshot "$stick" | grep -v '/\.lock' || true)
  [[ $after_stick == "$before_stick" ]] ||
    fail "$name: the stick changed: $(diff <(echo "$before_stick") <(echo "$after_stick") | head -5)"
  export_later "$name"
  note "$name: stick unusable (9 blinks), nothing changed on the stick or outside, kept, exported later"
}
garbage_index() {
  mkdir -p "$1/booth-avatars"
  head -c 3000 /dev/urandom >"$1/booth-avatars/index.json"
}
library_link() { ln -s "$outside" "$1/booth-avatars"; }
set_link() {
  mkdir -p "$1/booth-avatars"
  ln -s "$outside" "$1/booth-avatars/$job"
}
index_link() {
  mkdir -p "$1/booth-avatars"
  ln -s "$outside/victim" "$1/booth-avatars/index.json"
}
lock_link() {
  mkdir -p "$1/booth-avatars"
  ln -s "$outside/lock" "$1/booth-avatars/.lock"
}
index_hostile_names() {
  mkdir -p "$1/booth-avatars"
  cat >"$1/booth-avatars/index.json" <<'EOF'
{"format": "booth-lod-library/1", "updated_utc": "2026-01-01T00:00:00Z", "sets": [
 {"set_id": "scan-1", "path": "../../../etc", "created_utc": "t", "template": null,
  "mask_preset": null, "faces": [10], "manifest_sha256": "x"}]}
EOF
}
hostile garbage-index garbage_index
hostile library-link library_link
hostile set-folder-link set_link
hostile index-link index_link
hostile lock-link lock_link
hostile index-names index_hostile_names

# --- 10. Hostile names beside the booth's own, and links where a set's files go: the export
# goes on, replacing the links (never writing through them), the foreign names left alone.
stick=$tmp/stick-names
mkdir -p "$stick/booth-avatars/$job"
long=$(printf 'x%.0s' $(seq 250))
touch "$stick/booth-avatars/..." "$stick/booth-avatars/$long" "$stick/booth-avatars/new
line" "$stick/booth-avatars/-rf"
mkdir -p "$stick/booth-avatars/scan-..-x"
ln -s "$outside/victim" "$stick/booth-avatars/$job/lod0.glb"
ln -s "$outside/victim" "$stick/booth-avatars/$job/manifest.json"
ln -s "$outside/victim" "$stick/booth-avatars/$job/lods.glb.tmp"
before_out=$(snapshot "$outside")
resume names --media "$stick"
[[ $rc == 0 ]] || fail "names: boothd exited $rc"
grep -q "job $job: exported to" "$log" || fail "names: not exported"
[[ $(snapshot "$outside") == "$before_out" ]] || fail "names: something changed outside the stick"
[[ ! -L $stick/booth-avatars/$job/lod0.glb && ! -L $stick/booth-avatars/$job/manifest.json ]] ||
  fail "names: a link was left where the set's file goes"
for n in "..." "$long" "new
line" "-rf" "scan-..-x"; do
  [[ -e "$stick/booth-avatars/$n" ]] || fail "names: the foreign '$n' was removed"
done
check_no_half_set "$stick"
python3 - "$stick/booth-avatars" "$job" <<'EOF' || fail "names: index.json"
import json, os, sys
index = json.load(open(os.path.join(sys.argv[1], "index.json")))
assert [s["set_id"] for s in index["sets"]] == [sys.argv[2]], index
EOF
note "hostile names (..., 250-byte, newline, -rf) beside the library and links at the set's file names: exported, links replaced, nothing outside changed"

echo "stick faults: ok"
printf '  %s\n' "${results[@]}"
