#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The body library at the booth: a visitor steps to the next body with the body button before
# pressing start, the ready LED blinks the body's place in the list, the scan is fused onto that
# body (its manifest names it and its rig), and the next visitor starts from the default again;
# every level switch of both avatars holds at SSIM 0.97.
# Then the settings that make no sense are refused before any device is opened.
# Usage: bodies.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
[[ -x $boothd ]] || { echo "FAIL: no boothd beside $booth" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

# Every level switch of a set the booth made holds: the manifest has the check's SSIM for each
# (boothd's ladder asks for 0.97), and booth crowd, judging the switches again from the files,
# agrees (exit 0; 7 when there is no EGL display, reported at the end).
no_display=""
check_switches() {
  local set_dir=$1 rc=0 out
  out=$("$booth" crowd "$set_dir" --agents 1 --frames 1 --lod auto 2>&1) || rc=$?
  # No EGL display (qemu's softpipe has no 4x multisampling): boothd could not check the switches
  # either, so the manifest has none to hold to.
  [[ $rc == 7 ]] && { no_display=$out; return 0; }
  [[ $rc == 0 ]] || fail "booth crowd judges a switch of $set_dir below 0.97 (exit $rc): $out"
  python3 - "$set_dir/manifest.json" <<'EOF' || fail "$set_dir: a level switch below the ladder's"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["ladder"]["switch_ssim"] == 0.97, m["ladder"]
assert m["order"]["switches_hold"], m["order"]
for level in m["levels"][1:]:
    assert level["switch_ssim"] is not None and level["switch_ssim"] >= 0.97, level
EOF
}

"$booth" synth "$data/igea-head.ply" "$tmp/rec.oni" --frames 180 --resolution 320x240 \
  --degrees-per-frame 2 --seed 1 > /dev/null
choice=(--set camera.width=320 --set camera.height=240 --set gpio.body_button=GPIO27
  --set 'pipeline.bodies=["female", "male"]' --set pipeline.body=female)

# One press of the body button (button 1) at 0.3 s, then start at 1.5 s.
mkdir -p "$tmp/stick"
log=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "b1:press@0.3s,start@1.5s" \
  --media "$tmp/stick" --spool "$tmp/spool" --exit-when-idle --led-log "$tmp/leds.log" "${choice[@]}")
grep -q "boothd: body: male (2 of 2), for the next scan" <<<"$log" || fail "no choice logged: $log"
grep -q "capturing from .*, body male" <<<"$log" || fail "the job does not carry the body: $log"
set_dir=$(find "$tmp/stick/booth-avatars" -mindepth 1 -maxdepth 1 -type d -name 'scan-*')
python3 - "$set_dir/manifest.json" <<'EOF' || fail "the set is not the male body's"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["template"] == "male", m["template"]
assert m["rig"]["name"] == "rig.game_engine", m["rig"]
EOF
check_switches "$set_dir"
# The ready LED (index 0) blinked twice for the second body within 1 s of the press (the press is
# held 100 ms; then 400 ms dark and blinks of 150 ms on, 150 ms off).
blinks=$(awk '$2 == 0 && $3 == 1 && $1 >= 0.35 && $1 < 1.45' "$tmp/leds.log" | wc -l)
[[ $blinks == 2 ]] || fail "the ready LED came on $blinks times after the choice, not 2: $(cat "$tmp/leds.log")"

# The next visitor, without a press of the body button, gets the default (female).
log=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" --media "$tmp/stick" \
  --spool "$tmp/spool" --exit-when-idle "${choice[@]}")
grep -q "capturing from .*, body female" <<<"$log" || fail "the default is not back: $log"
for d in "$tmp/stick/booth-avatars"/scan-*; do
  [[ $d == "$set_dir" ]] || check_switches "$d"
done

# Settings refused at start, naming the key and the reason.
out=$(expect_exit 3 "$boothd" --set gpio.body_button=GPIO27 --print-config)
grep -q "gpio.body_button = \"GPIO27\": needs pipeline.bodies with two or more bodies" <<<"$out" ||
  fail "$out"
out=$(expect_exit 3 "$boothd" --set 'pipeline.bodies=["female", "giraffe"]' --print-config)
grep -q 'pipeline.bodies: "giraffe": no such body in .*(the choices: female, makehuman, male)' <<<"$out" ||
  fail "$out"
out=$(expect_exit 3 "$boothd" --set 'pipeline.bodies=["male", "makehuman"]' --print-config)
grep -q 'pipeline.body = "female": must be one of pipeline.bodies' <<<"$out" || fail "$out"
out=$(expect_exit 3 "$boothd" --set 'pipeline.bodies=["male", "male"]' --print-config)
grep -q 'pipeline.bodies\[1\] = "male": is named twice' <<<"$out" || fail "$out"
out=$(expect_exit 3 "$boothd" --set gpio.body_button=GPIO17 --set 'pipeline.bodies=["female", "male"]' \
  --set pipeline.body=female --print-config)
grep -q 'is the start button' <<<"$out" || fail "$out"
[[ -z $no_display ]] || skip_missing_tool "no EGL display: the level switches were not drawn: $no_display"
echo "cli bodies: ok"
