#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Fault matrix, the camera and the button, end to end through boothd:
#  1. a camera that never arrives: "no camera" (Error, red LED) from the start and after a press;
#     the booth recovers (Idle) when the camera is plugged in, and the next press scans;
#  2. the camera unplugged mid-capture (the sim hotplug watch, --camera-sim, over the live virtual
#     Kinect): "camera lost", the frames so far kept in the job, Idle again once it is back, and
#     the next scan exported;
#  3. a stream that stops delivering (the virtual Kinect's frame limit): waited for again, then
#     the camera's USB device reset through the watch (CameraWatch::reset), then "camera lost";
#  4. cancel (a press while busy) in Capturing and in Processing: the job kept in the spool as
#     cancelled, nothing on the stick, the booth Idle.
# Usage: fault_camera.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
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
  --degrees-per-frame 4 --seed 1 --camera-config "$tmp/vk.cfg" >/dev/null
# The same scene as a camera that stops after 45 frames.
sed 's/^frames = 0$/frames = 45/' "$tmp/vk.cfg" >"$tmp/vk45.cfg"
grep -q '^frames = 45$' "$tmp/vk45.cfg" || fail "no frame limit in $(cat "$tmp/vk45.cfg")"
small=(--set camera.width=320 --set camera.height=240 --set recon.voxel_mm=2
  --set pipeline.head_faces=10000 --set storage.min_spool_free_mb=1 --set storage.obj=false)
live=(--set camera.backend=openni2 --set "camera.uri=booth-virtual-kinect:$tmp/vk.cfg"
  --set camera.capture_seconds=3)

# The state changes of a run's log, "From>To ..." (self-transitions left out).
states() {
  sed -n 's/.*boothd: \([A-Za-z]*\) --\([a-z-]*\)--> \([A-Za-z]*\).*/\1>\3/p' <<<"$1" |
    awk -F'>' '$1 != $2' | tr '\n' ' '
}

# 1. No camera until 4 s: Error "no camera" at once and after a press; Idle when it arrives; the
# press at 6 s scans and exports.
mkdir -p "$tmp/s1/stick"
log=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --camera-sim "absent@0s,present@4s" \
  --gpio-sim "start@1s,start@6s" --media "$tmp/s1/stick" --spool "$tmp/s1/spool" \
  --led-log "$tmp/s1/leds.log" --exit-when-idle "${small[@]}")
grep -q "no camera: no depth camera is plugged in" <<<"$log" || fail "no 'no camera': $log"
grep -q "camera plugged in: 045e:02ae bus 0 device 0 (sim)" <<<"$log" || fail "no arrival: $log"
seq=$(states "$log")
[[ $seq == "Idle>Error Error>Idle Idle>Capturing Capturing>Processing Processing>Exporting Exporting>Done "* ]] ||
  fail "1: state sequence '$seq'"
[[ -n $(awk '$2 == 2 && $3 == 1' "$tmp/s1/leds.log") ]] || fail "1: the error LED never came on"
check_library "$tmp/s1/stick" 1 >/dev/null
# A press in Error while the camera is still missing shows "no camera" again.
grep -q "Error --press--> Error" <<<"$log" || fail "1: the press without a camera: $log"

# 2. Unplugged at 2.5 s, inside the 3 s live capture; back at 5 s; the press at 7 s scans again.
mkdir -p "$tmp/s2/stick"
log=$(expect_exit 0 "$boothd" "${live[@]}" --camera-sim "unplug@2.5s,plug@5s" \
  --gpio-sim "start@0.5s,start@7s" --media "$tmp/s2/stick" --spool "$tmp/s2/spool" \
  --exit-when-idle "${small[@]}")
grep -q "no camera: capture: camera lost: the camera was unplugged after [1-9][0-9]* frames (frames kept in .*capture.partial.oni)" <<<"$log" ||
  fail "2: no 'camera lost': $log"
seq=$(states "$log")
[[ $seq == "Idle>Capturing Capturing>Error Error>Idle Idle>Capturing Capturing>Processing Processing>Exporting Exporting>Done "* ]] ||
  fail "2: state sequence '$seq'"
check_library "$tmp/s2/stick" 1 >/dev/null
# The second, whole capture was reconstructed beside the capture (live_recon.hpp), then went on
# from its recording: every frame of the recording in the volume once, whatever the live part
# reached on this machine. On a loaded machine OpenNI2's Recorder can drop a frame the capture
# loop integrated; the pipeline then starts over from the recording (its documented fallback),
# which is as correct: either way the live reconstruction must have run.
if ! grep -Eq "pipeline: reconstruction: [0-9]+ frames integrated during the capture, [0-9]+ after it" <<<"$log"; then
  grep -Eq "pipeline: reconstruction: the recording does not hold the [1-9][0-9]* frames integrated during the capture in their order; starting over from the recording" <<<"$log" ||
    fail "2: no reconstruction beside the live capture: $log"
  echo "note: 2: the recording missed a frame the live reconstruction had; it started over"
fi
lost=$(spool_jobs "$tmp/s2/spool")
[[ $(wc -w <<<"$lost") == 1 ]] || fail "2: expected the lost capture kept in the spool: '$lost'"
[[ -s $tmp/s2/spool/$lost/capture.partial.oni ]] || fail "2: the frames were not kept"
grep -q '"failed": true' "$tmp/s2/spool/$lost/state.json" || fail "2: the lost capture was not given up"

# 3. The stream stops after 45 frames: waited for again, the USB reset, then camera lost. The
# wait is 400 ms, 3 s under a sanitizer (under AddressSanitizer on a loaded machine the virtual
# Kinect's first frame took longer than three waits of 400 ms: "camera lost" after 0 frames).
wait_ms=400
[[ -z ${BOOTH_SANITIZER:-} ]] || wait_ms=3000
mkdir -p "$tmp/s3/stick"
log=$(expect_exit 1 "$boothd" --set camera.backend=openni2 \
  --set "camera.uri=booth-virtual-kinect:$tmp/vk45.cfg" --set camera.capture_seconds=3 \
  --set camera.frame_timeout_ms=$wait_ms --set camera.restarts=1 --camera-sim "present@0s" \
  --gpio-sim "start@0.5s" --media "$tmp/s3/stick" --spool "$tmp/s3/spool" --exit-when-idle \
  "${small[@]}")
grep -q "capture: no frame for $wait_ms ms after 45 frames; waiting again" <<<"$log" ||
  fail "3: no wait: $log"
grep -q "resetting the camera's USB device" <<<"$log" || fail "3: no USB reset: $log"
grep -q "capture: USB reset done; waiting once more" <<<"$log" || fail "3: reset result: $log"
grep -q "no camera: capture: camera lost: no frame after 45 frames in 3 waits of $wait_ms ms, the last after a USB reset (frames kept in" <<<"$log" ||
  fail "3: no 'camera lost': $log"
[[ -s $(echo "$tmp"/s3/spool/scan-*/capture.partial.oni) ]] || fail "3: the 45 frames were not kept"

# 4a. Cancel in Capturing (a press 1.5 s into the 3 s live capture).
mkdir -p "$tmp/s4/stick"
log=$(expect_exit 0 "$boothd" "${live[@]}" --gpio-sim "start@0.5s,press@2s" \
  --media "$tmp/s4/stick" --spool "$tmp/s4/spool" --exit-when-idle "${small[@]}")
grep -q "cancel requested in Capturing" <<<"$log" || fail "4a: no cancel: $log"
seq=$(states "$log")
[[ $seq == "Idle>Capturing Capturing>Idle " ]] || fail "4a: state sequence '$seq'"
grep -q '"error": "cancelled by the button"' "$tmp"/s4/spool/scan-*/state.json || fail "4a: job not kept as cancelled"
[[ ! -e $tmp/s4/stick/booth-avatars ]] || fail "4a: something was exported"
# 4b. Cancel in Processing: SIGUSR1 (a press) once the reconstruction is under way.
"$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.3s" --media "$tmp/s4/stick" \
  --spool "$tmp/s5" --exit-when-idle "${small[@]}" >"$tmp/s5.log" 2>&1 &
pid=$!
wait_log "$tmp/s5.log" 'reconstructing \(' 120 || { kill "$pid"; fail "4b: no reconstruction: $(cat "$tmp/s5.log")"; }
kill -USR1 "$pid"
wait "$pid" || fail "4b: boothd exited $?: $(tail -5 "$tmp/s5.log")"
log=$(cat "$tmp/s5.log")
grep -q "cancel requested in Processing" <<<"$log" || fail "4b: no cancel: $log"
seq=$(states "$log")
[[ $seq == "Idle>Capturing Capturing>Processing Processing>Idle " ]] || fail "4b: state sequence '$seq'"
grep -q '"error": "cancelled by the button"' "$tmp"/s5/scan-*/state.json || fail "4b: job not kept as cancelled"
grep -q '"done": "captured"' "$tmp"/s5/scan-*/state.json || fail "4b: the cancel did not stop the reconstruction"
[[ ! -e $tmp/s4/stick/booth-avatars ]] || fail "4b: something was exported"
echo "fault_camera: ok (no camera, unplugged mid-capture, stream stopped and USB reset, cancel in Capturing and Processing)"
