#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The whole booth replayed end to end (boothd's own code): a synthetic recording of the bundled
# head as the camera, a simulated press, a folder as the stick. Checks the exported LOD set against
# its manifest, the state sequence in the log and on the LEDs, a second scan appending to
# index.json, the missing-stick Error with the job kept and exported once a stick is there, and the
# refusal of bad settings before any device is opened.
# Usage: replay.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
# BOOTH_REPLAY_FIRST_SCAN_ONLY=1 (set by firmware/scripts/sanitize tsan-ci, CI's ThreadSanitizer
# run) keeps the recording, the first scan with its stick checks (1.) and the refused settings
# (4.), and leaves out the second scan, the missing stick and its resume (2., 3.): the first scan
# already runs every thread of boothd's code (the job thread, the event queue, the simulated
# button's thread, the reconstruction workers, the render thread), and under ThreadSanitizer each
# whole scan costs minutes (tests/sanitizers/README). Every other build runs all of it.
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
[[ -f $head_mesh ]] || { echo "skip: no $head_mesh"; exit 77; }
[[ -x $boothd ]] || { echo "FAIL: no boothd beside $booth" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

# A short turn at 320x240 keeps the test quick; the demo replays a full one.
"$booth" synth "$head_mesh" "$tmp/rec.oni" --frames 180 --resolution 320x240 \
  --degrees-per-frame 2 --seed 1 >/dev/null
small=(--set camera.width=320 --set camera.height=240)

# 1. One scan onto the stick.
mkdir -p "$tmp/stick"
out=$(expect_exit 0 "$booth" replay "$tmp/rec.oni" --media "$tmp/stick" --spool "$tmp/spool" \
  --led-log "$tmp/leds.log" "${small[@]}")
lib="$tmp/stick/booth-avatars"
[[ -f $lib/index.json ]] || fail "no index.json on the stick: $out"
grep -q '"format": "booth-lod-library/1"' "$lib/index.json" || fail "index.json: $(cat "$lib/index.json")"
sets=$(find "$lib" -mindepth 1 -maxdepth 1 -type d -name 'scan-*' | wc -l)
[[ $sets == 1 ]] || fail "expected 1 set on the stick, found $sets"
set_dir=$(find "$lib" -mindepth 1 -maxdepth 1 -type d -name 'scan-*')
for f in lod0.glb lods.glb manifest.json; do
  [[ -s $set_dir/$f ]] || fail "$set_dir/$f missing"
done
# Every file the manifest lists has its SHA-256 (the booth verified it; check again here).
python3 - "$set_dir" <<'EOF' || fail "manifest check failed"
import hashlib, json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "manifest.json")))
for f in m["files"]:
    h = hashlib.sha256(open(os.path.join(d, f["path"]), "rb").read()).hexdigest()
    assert h == f["sha256"], (f["path"], h, f["sha256"])
    assert os.path.getsize(os.path.join(d, f["path"])) == f["bytes"]
assert len(m["levels"]) >= 2
EOF
# No temporary or hidden leftovers on the stick, and the spool copy is gone.
leftover=$(find "$tmp/stick" -name '*.tmp' -o -name '.incoming-*' | head -1)
[[ -z $leftover ]] || fail "leftover on the stick: $leftover"
jobs=$(find "$tmp/spool" -mindepth 1 -maxdepth 1 -type d -name 'scan-*' | wc -l)
[[ $jobs == 0 ]] || fail "the spool still holds $jobs job(s) after a verified export"
grep -q "job scan-" <<<"$out" || fail "no summary: $out"
if [[ ${BOOTH_REPLAY_FIRST_SCAN_ONLY:-} == 1 ]]; then
  echo "replay: first scan only (BOOTH_REPLAY_FIRST_SCAN_ONLY=1): 2. and 3. left out"
else
  # The states, in order (boothd logs every transition).
  # The second scan is on the static body (the first got the default, rigged one).
  log=$(expect_exit 0 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" --media "$tmp/stick" \
    --spool "$tmp/spool" --exit-when-idle --led-log "$tmp/leds2.log" "${small[@]}" \
    --set pipeline.body=makehuman)
  seq=$(printf '%s\n' "$log" | sed -n 's/.*boothd: \([A-Za-z]*\) --\([a-z-]*\)--> \([A-Za-z]*\).*/\1>\3/p' |
    awk -F'>' '$1 != $2' | tr '\n' ' ')
  [[ $seq == "Idle>Capturing Capturing>Processing Processing>Exporting Exporting>Done "* ]] ||
    fail "state sequence: '$seq'"
  # The fuse step used the FCF fusion, not the zipper it falls back to (issue 3: the neck loop of
  # the reconstructed head ran round the holes of its end cap, and no band beside it mapped).
  grep -q "pipeline: neck cut" <<<"$log" || fail "no neck cut logged: $log"
  if grep -q "no FCF fusion" <<<"$log"; then
    fail "the fusion fell back: $(grep "no FCF fusion" <<<"$log")"
  fi
  # ... and the avatar has no self-intersections left (issue 3: core::untangle repairs the head and
  # the seam; boothd warns for any pair left).
  if grep -q "self-intersects" <<<"$log"; then
    fail "the avatar self-intersects: $(grep "self-intersects" <<<"$log")"
  fi
  # The attached display (display.enabled = auto): boothd says once whether it drives one; where no
  # /dev/dri card has a connected screen (CI, this machine) that is "no display", and nothing more.
  shown=$(grep -cE "boothd: (no display|display /dev/dri)" <<<"$log" || true)
  [[ $shown == 1 ]] || fail "boothd said $shown times whether it has a display, not once"
  if ! grep -q "boothd: display /dev/dri" <<<"$log"; then
    grep -q "boothd: no display (no /dev/dri card with a connected connector" <<<"$log" ||
      fail "no display, and boothd did not say why: $(grep -i display <<<"$log")"
  fi
  # LEDs: the log has changes; the error LED (2) never came on in a good run; busy (1) blinked.
  [[ -s $tmp/leds2.log ]] || fail "no LED changes logged"
  [[ -z $(awk '$2 == 2 && $3 == 1' "$tmp/leds2.log") ]] || fail "error LED on in a good run"
  blinks=$(awk '$2 == 1 && $3 == 1' "$tmp/leds2.log" | wc -l)
  ((blinks >= 2)) || fail "busy LED came on $blinks times"
  # 2. The second scan was appended to index.json.
  n=$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["sets"]))' "$lib/index.json")
  [[ $n == 2 ]] || fail "index.json lists $n sets after two scans"
  # The first set is rigged, with its clips in the manifest; the second is static and says so.
  grep -q "pipeline: rig: none (the body template has no \[rig\]): a static avatar" <<<"$log" ||
    fail "the static body's scan does not say it is static: $log"
  python3 - "$lib" "$set_dir" <<'EOF' || fail "manifest rig check failed"
import json, os, sys
lib, first = sys.argv[1], sys.argv[2]
sets = sorted(d for d in os.listdir(lib) if d.startswith("scan-"))
second = [os.path.join(lib, d) for d in sets if os.path.join(lib, d) != first][0]
m1 = json.load(open(os.path.join(first, "manifest.json")))
m2 = json.load(open(os.path.join(second, "manifest.json")))
assert m1["template"] == "female", m1["template"]
assert m1["rig"]["name"] == "rig.game_engine" and len(m1["rig"]["joints"]) == 53, m1["rig"]
assert [a["name"] for a in m1["rig"]["animations"]] == ["walk", "idle"], m1["rig"]
assert m2["rig"] is None and m2["template"] == "makehuman", (m2["rig"], m2["template"])
EOF

  # 3. No stick: Error "stick missing", the job kept in the spool (built); exported once a stick is
  # there, by the next start (resume), exactly once.
  out=$(expect_exit 1 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" --media "$tmp/nostick" \
    --spool "$tmp/spool3" --exit-when-idle "${small[@]}")
  grep -q "stick missing" <<<"$out" || fail "no 'stick missing' error: $out"
  grep -q '"done": "built"' "$tmp"/spool3/scan-*/state.json || fail "the job was not kept as built"
  mkdir -p "$tmp/nostick"
  out=$(expect_exit 0 "$boothd" --media "$tmp/nostick" --spool "$tmp/spool3" --gpio-sim "" \
    --set gpio.backend=sim --exit-when-idle "${small[@]}")
  grep -q "resumes: export" <<<"$out" || fail "no resume: $out"
  n=$(find "$tmp/nostick/booth-avatars" -mindepth 1 -maxdepth 1 -type d -name 'scan-*' | wc -l)
  [[ $n == 1 ]] || fail "expected the kept job on the stick once, found $n"
  [[ -z $(find "$tmp/spool3" -mindepth 1 -maxdepth 1 -name 'scan-*') ]] || fail "spool3 not emptied"
fi

# 4. Bad settings are refused before any device is opened, naming the key and the reason.
out=$(expect_exit 3 "$boothd" --set camera.width=500 --print-config)
grep -q "camera.width = 500: must be one of 320, 640" <<<"$out" || fail "$out"
printf 'log_level = "info"\n[camera]\nwidht = 320\n' >"$tmp/bad.toml"
out=$(expect_exit 3 "$boothd" --config "$tmp/bad.toml")
grep -q "bad.toml:3:1: camera.widht = 320: unknown key" <<<"$out" || fail "$out"
out=$(expect_exit 0 "$boothd" --print-config --set camera.width=320 --set camera.height=240)
grep -q "^width = 320" <<<"$out" || fail "--print-config: $out"
# A missing recording is named.
out=$(expect_exit 3 "$booth" replay "$tmp/none.oni" --media "$tmp/stick")
grep -q "none.oni" <<<"$out" || fail "$out"
echo "replay: ok"
