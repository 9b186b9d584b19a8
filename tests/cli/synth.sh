#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth synth end to end: a short recording of the bundled head through the virtual Kinect and
# OpenNI2's Recorder, its ground truth, determinism by seed, and the errors (exit codes, messages
# that name the input, no file left behind).
# Usage: synth.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
set -euo pipefail
booth=$1
data=$2
head_mesh="$data/igea-head.ply"
if [[ ! -f $head_mesh ]]; then
  echo "skip: no $head_mesh"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

summary=$("$booth" synth "$head_mesh" "$tmp/a.oni" --frames 10 --resolution 320x240 --seed 5 \
  --ground-truth "$tmp/gt.ply") || fail "synth exited $?"
echo "$summary"
[[ $summary == *"a.oni: 10 frames of 320x240 depth"* ]] || fail "summary: $summary"
[[ $(head -c 4 "$tmp/a.oni") == NI10 ]] || fail "a.oni is not an .oni recording"
[[ -s $tmp/gt.ply ]] || fail "no ground-truth mesh"
poses=$(grep -c '"camera_to_reference"' "$tmp/gt.poses.json") || true
[[ $poses == 10 ]] || fail "gt.poses.json holds $poses poses, expected 10"
leftovers=$(find "$tmp" -name '*.tmp*' -o -name '*placed*')
[[ -z $leftovers ]] || fail "temporary files left: $leftovers"

# The same seed gives the same file, byte for byte; another seed another.
"$booth" synth "$head_mesh" "$tmp/b.oni" --frames 10 --resolution 320x240 --seed 5 >/dev/null
cmp -s "$tmp/a.oni" "$tmp/b.oni" || fail "the same seed gave two different recordings"
"$booth" synth "$head_mesh" "$tmp/c.oni" --frames 10 --resolution 320x240 --seed 6 >/dev/null
if cmp -s "$tmp/a.oni" "$tmp/c.oni"; then fail "another seed gave the same recording"; fi

# Shoulders: in --help (with the ground truth staying the head alone), accepted, in the depth only.
help=$("$booth" synth --help)
[[ $help == *"--shoulders"* ]] || fail "--help does not show --shoulders"
[[ $help == *"the head alone"* ]] || fail "--help does not say the ground truth is the head alone"
"$booth" synth "$head_mesh" "$tmp/s.oni" --frames 2 --resolution 320x240 --seed 5 --shoulders \
  --ground-truth "$tmp/gt-s.ply" >/dev/null || fail "synth --shoulders exited $?"
cmp -s "$tmp/gt.ply" "$tmp/gt-s.ply" || fail "--shoulders changed the ground-truth mesh"
grep -q '"shoulders_m": 0.43' "$tmp/gt-s.poses.json" || fail "gt-s.poses.json: no shoulders_m 0.43"

# Errors: bad input is exit 3 and names it, bad flags exit 2; nothing is written.
msg=$(expect_exit 3 "$booth" synth "$tmp/none.ply" "$tmp/x.oni")
[[ $msg == *"none.ply"* ]] || fail "the error does not name the mesh: $msg"
expect_exit 2 "$booth" synth "$head_mesh" "$tmp/x.oni" --resolution 800x600 >/dev/null
msg=$(expect_exit 3 "$booth" synth "$head_mesh" "$tmp/x.oni" --up y --front +y)
[[ $msg == *"--up y --front +y: must be different axes"* ]] || fail "axes: $msg"
msg=$(expect_exit 3 "$booth" synth "$head_mesh" "$tmp/x.oni" --distance 9)
[[ $msg == *"distance_m = 9"* ]] || fail "distance: $msg"
[[ ! -e $tmp/x.oni ]] || fail "a failed synth left x.oni"

# SIGTERM mid-recording: no temporary is left (the recording's .tmp, the driver's settings, the
# placed mesh), nor a partial recording; the exit is the signal's. (They were all left.)
mkdir "$tmp/term"
"$booth" synth "$head_mesh" "$tmp/term/r.oni" --frames 54000 --resolution 320x240 >/dev/null 2>&1 &
pid=$!
for _ in $(seq 2400); do  # up to 2 minutes: the recorder starts slowly under a sanitizer
  [[ -e $tmp/term/r.oni.tmp ]] && break
  sleep 0.05
done
[[ -e $tmp/term/r.oni.tmp ]] || fail "SIGTERM: the recording never began"
kill -TERM "$pid"
rc=0
wait "$pid" || rc=$?
[[ $rc == 143 ]] || fail "SIGTERM: exit $rc, expected 143"
[[ -z $(ls -A "$tmp/term") ]] || fail "SIGTERM left $(ls "$tmp/term")"
echo "ok"
