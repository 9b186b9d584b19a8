#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth reconstruct end to end: a short synthetic turn of the bundled head (booth synth, 320x240,
# 4 degrees a frame), reconstructed into a mesh with a JSON report and the trajectory error against
# the true poses; the settings from boothd's [recon] (--config, --set) with the effective crop in
# the summary and the report; and the errors (exit codes, messages that name the input or the key,
# no mesh written).
# Usage: reconstruct.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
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

# The virtual Kinect is in the tree: a synth that fails fails the test.
"$booth" synth "$head_mesh" "$tmp/head.oni" --resolution 320x240 --degrees-per-frame 4 \
  --frames 90 --seed 2 --ground-truth "$tmp/gt.ply" >"$tmp/synth.log" 2>&1 ||
  fail "synth: $(cat "$tmp/synth.log")"

summary=$("$booth" reconstruct "$tmp/head.oni" "$tmp/head.ply" --report "$tmp/r.json" \
  --ground-truth-poses "$tmp/gt.poses.json") || fail "reconstruct exited $?"
echo "$summary"
[[ $summary == *"90 frames, 90 tracked (0 losses)"* ]] || fail "summary: $summary"
[[ -s $tmp/head.ply ]] || fail "no mesh written"
grep -q '"trajectory_error"' "$tmp/r.json" || fail "no trajectory error in the report"
grep -q '"volume_bytes": 55296000' "$tmp/r.json" || fail "volume not 240^3 x 4 bytes"
# The worst camera-centre error over the turn, from the report: at most 8 mm.
max_mm=$(sed -n 's/.*"max_mm": \([0-9.]*\).*/\1/p' "$tmp/r.json" | head -1)
awk -v m="$max_mm" 'BEGIN { exit !(m != "" && m < 8.0) }' || fail "trajectory max $max_mm mm"
# The booth's default crop, in the summary and the report.
[[ $summary == *"crop: cylinder of radius 0.18 m"*"depth 0.4 to 1.5 m"* ]] || fail "crop: $summary"
grep -q '"far_m": 1.5' "$tmp/r.json" || fail "no crop in the report"

# The crop from the settings, as boothd takes it: one that ends in front of the subject (0.7 m
# away) leaves nothing to reconstruct: exit 5, the message says the crop; from --config or --set.
printf '[recon]\ncrop_far_m = 0.5\n' >"$tmp/near.toml"
msg=$(expect_exit 5 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --config "$tmp/near.toml")
[[ $msg == *"is the subject inside the crop?"*"depth 0.4 to 0.5 m"* ]] || fail "crop: $msg"
msg=$(expect_exit 5 "$booth" reconstruct --set recon.crop_far_m=0.5 "$tmp/head.oni" "$tmp/x.ply")
[[ $msg == *"depth 0.4 to 0.5 m"* ]] || fail "crop from --set: $msg"
# Bad settings are exit 3 and name the key: unknown, not a [recon] key, or out of range.
msg=$(expect_exit 3 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --set recon.crop_far=0.5)
[[ $msg == *'unknown key "recon.crop_far"'* ]] || fail "unknown key: $msg"
msg=$(expect_exit 3 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --set camera.width=320)
[[ $msg == *'"camera.width" is not a [recon] key'* ]] || fail "not a recon key: $msg"
msg=$(expect_exit 3 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --set recon.crop_far_m=0.3)
[[ $msg == *"recon.crop_near_m = 0.4: must be less than recon.crop_far_m = 0.3"* ]] ||
  fail "near/far: $msg"

# Errors: a missing file and a file that is not a recording are exit 3 and name the file; a
# volume over the budget is exit 4 and says the bytes; bad flags exit 2; no mesh is written.
msg=$(expect_exit 3 "$booth" reconstruct "$tmp/none.oni" "$tmp/x.ply")
[[ $msg == *"none.oni"* ]] || fail "the error does not name the recording: $msg"
printf 'not a recording\n' >"$tmp/junk.oni"
msg=$(expect_exit 3 "$booth" reconstruct "$tmp/junk.oni" "$tmp/x.ply")
[[ $msg == *"junk.oni"* ]] || fail "the error does not name the recording: $msg"
msg=$(expect_exit 4 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --resolution 400)
[[ $msg == *"needs 256000000 bytes"* ]] || fail "budget: $msg"
msg=$(expect_exit 3 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --ground-truth-poses "$tmp/junk.oni")
[[ $msg == *"junk.oni"* ]] || fail "the error does not name the poses file: $msg"
expect_exit 2 "$booth" reconstruct "$tmp/head.oni" "$tmp/x.ply" --threads 0 >/dev/null
[[ ! -e $tmp/x.ply ]] || fail "a failed reconstruct left x.ply"
echo "ok"
