#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Fault matrix, bad inputs: corrupt and truncated .oni recordings, malformed meshes, masks, configs
# and presets, through the booth tool and through boothd. Each is refused with an error that names
# the input and the reason, and the documented exit code (booth: 3 = bad input; boothd: 3 = bad
# settings, before any device is opened; 1 = a replay that ended in Error, its job kept).
# Usage: fault_inputs.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
set -euo pipefail
booth=$(realpath "$1")
data=$(realpath "$2")
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
mesh="$data/igea-recon-30k.ply"
[[ -f $head_mesh && -f $mesh ]] || { echo "skip: no $head_mesh or $mesh"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/../support/cli.sh"
source "$here/../support/boothd.sh"
cd "$tmp"
cases=0
# refused CODE REGEX COMMAND...: the command exits CODE and its output matches REGEX (grep -E).
refused() {
  local code=$1 rx=$2
  shift 2
  local out
  out=$(expect_exit "$code" "$@")
  grep -Eq -- "$rx" <<<"$out" || fail "'$*': expected /$rx/, got: $out"
  cases=$((cases + 1))
}

"$booth" synth "$head_mesh" rec.oni --frames 60 --resolution 320x240 --degrees-per-frame 6 \
  --seed 1 >/dev/null
size=$(stat -c %s rec.oni)

# .oni recordings: truncated mid-frame, cut to its header, a bad magic, garbage, empty, and a
# frame's compressed data overwritten.
head -c $((size / 2)) rec.oni >trunc.oni
head -c 30 rec.oni >header.oni
cp rec.oni magic.oni && printf 'XXXX' | dd of=magic.oni bs=1 conv=notrunc status=none
head -c 5000 /dev/urandom >garbage.oni
: >empty.oni
cp rec.oni frame.oni
head -c 3000 /dev/zero | tr '\0' '\377' | dd of=frame.oni bs=1 seek=$((size / 2)) conv=notrunc status=none
refused 3 'trunc\.oni: open: truncated at byte [0-9]+ inside a NEW_DATA record \(frame [0-9]+\)' \
  "$booth" reconstruct trunc.oni out.ply
refused 3 'header\.oni: open: ' "$booth" reconstruct header.oni out.ply
refused 3 'magic\.oni: open: not an \.oni recording: the file does not start with "NI10"' \
  "$booth" reconstruct magic.oni out.ply
refused 3 'garbage\.oni: open: not an \.oni recording' "$booth" reconstruct garbage.oni out.ply
refused 3 'empty\.oni: open: not an \.oni recording: 0 bytes' "$booth" reconstruct empty.oni out.ply
refused 3 'frame\.oni: (open: corrupt|frame [0-9]+ \(byte [0-9]+\): decode: corrupt)' \
  "$booth" reconstruct frame.oni out.ply
# ... and replayed through boothd: Error "recording unusable" (the log names the code the LEDs
# blink, 10 times: Indicators.* test the counts; it said "no camera", check the cable, and
# "internal error" for a corrupt frame) naming the file and the reason, the job kept. A recording
# too short for a scan is one too.
"$booth" synth "$head_mesh" short.oni --frames 5 --resolution 320x240 --seed 1 >/dev/null
small=(--set camera.width=320 --set camera.height=240 --set storage.min_spool_free_mb=1)
mkdir -p stick
for f in trunc magic empty frame short; do
  refused 1 "recording unusable: capture: .*$f\.oni(: | delivered only 5 frames)" "$boothd" \
    --replay "$f.oni" --gpio-sim "start@0.2s" --media stick --spool "spool-$f" \
    --exit-when-idle "${small[@]}"
  grep -q '"failed": true' spool-$f/scan-*/state.json || fail "$f.oni: the job was not kept as failed"
done
[[ ! -e stick/booth-avatars ]] || fail "a bad recording exported something"

# Meshes: truncated binary PLY, NaN, an index out of range, a bad OBJ face, empty, not a mesh.
head -c 300000 "$mesh" >trunc.ply
ply_head='ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
printf "${ply_head}0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n" >nan.ply
printf "${ply_head}0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n" >range.ply
printf 'v 0 0 0\nv 1 0 0\nf 1 2 x\n' >bad.obj
: >empty.ply
printf 'hello\n' >text.ply
refused 3 'trunc\.ply: read: truncated: the header declares [0-9]+ faces, but the file ends inside face' \
  "$booth" clean trunc.ply out.ply
refused 3 'nan\.ply: read: line 11: vertex 1 has a non-finite coordinate \(y = nan\)' "$booth" clean nan.ply out.ply
refused 3 'range\.ply: read: line 13: face 0 references vertex 7, but the file has 3 vertices' \
  "$booth" clean range.ply out.ply
refused 3 "bad\.obj: read: line 3: face 0: 'x' is not a vertex reference" "$booth" clean bad.obj out.ply
refused 3 'empty\.ply: read: empty file' "$booth" clean empty.ply out.ply
refused 3 "text\.ply: read: not a PLY file" "$booth" simplify text.ply out.ply --rate 0.5
# A mesh of one degenerate face: clean wrote a 0-face mesh with exit 0.
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n' >degenerate.obj
refused 3 'degenerate\.obj: no face is left after cleaning \(1 in\): nothing written' \
  "$booth" clean degenerate.obj out.ply
[[ ! -e out.ply ]] || fail "a refused input left an output"

# Masks: a syntax error, an unknown key, a wrong value.
printf '[[region\nname = "x"\n' >syntax.toml
printf 'frobnicate = 3\n' >key.toml
printf '[[region]]\nname = "nose"\nshape = "ellipsoid"\ncenter = [0.0, 0.0]\nradii = [0.01, 0.01, 0.01]\n' >value.toml
refused 3 'syntax\.toml:1:9: syntax error' "$booth" simplify "$mesh" out.ply --rate 0.5 --mask syntax.toml
refused 3 'key\.toml:1:1: frobnicate = 3: unknown key' "$booth" simplify "$mesh" out.ply --rate 0.5 --mask key.toml
refused 3 'value\.toml:4:10: region\[0\]\.center = \[0\.0, 0\.0\]: must be an array of 3 numbers, has 2' \
  "$booth" simplify "$mesh" out.ply --rate 0.5 --mask value.toml

# Configs: syntax, type, unknown section, range, a missing file; presets that exist but are damaged
# (refused up front, not after a scan); a bad --camera-sim script.
printf '[camera\n' >c-syntax.toml
printf '[camera]\nwidth = "wide"\n' >c-type.toml
printf '[cameras]\nwidth = 320\n' >c-section.toml
printf '[memory]\nbudget_mb = 1\n' >c-range.toml
refused 3 'c-syntax\.toml:1:8: syntax error' "$boothd" --config c-syntax.toml --print-config
refused 3 'c-type\.toml:2:9: camera\.width = "wide": must be an integer' "$boothd" --config c-type.toml
refused 3 'c-section\.toml:1:2: cameras = .*: unknown key \(accepted: ' "$boothd" --config c-section.toml
refused 3 'c-range\.toml:2:13: memory\.budget_mb = 1: must be from 16 to 65536' "$boothd" --config c-range.toml
refused 3 'none\.toml: cannot open config file' "$boothd" --config none.toml
refused 3 'pipeline\.ladder = ".*syntax\.toml": .*syntax\.toml:1:9: syntax error' \
  "$boothd" --set pipeline.ladder=syntax.toml --print-config
refused 3 'pipeline\.mask_preset = ".*value\.toml": .*value\.toml:4:10: region\[0\]\.center' \
  "$boothd" --set pipeline.mask_preset=value.toml --print-config
refused 3 'pipeline\.body_template = ".*key\.toml": .*key\.toml' \
  "$boothd" --set pipeline.body_template=key.toml --print-config
refused 3 'pipeline\.body_template = "/nonexistent\.toml": no such file' \
  "$boothd" --set pipeline.body_template=/nonexistent.toml --print-config
refused 3 'pipeline\.body = "giraffe": no such body in .*bodies \(the choices: female, makehuman, male\)' \
  "$boothd" --set pipeline.body=giraffe --print-config
refused 3 'pipeline\.require_rig = true: the body template ".*makehuman\.toml" has no \[rig\]' \
  "$boothd" --set pipeline.require_rig=true --set pipeline.body=makehuman --print-config
"$boothd" --set pipeline.require_rig=true --print-config > /dev/null ||
  fail "require_rig refused the default body, which is rigged"
printed=$("$boothd" --set pipeline.body=male --print-config)
grep -q '^body = "male"' <<<"$printed" || fail "print-config does not show the body picked: $printed"
grep -q '^body_template = ".*bodies/male/male.toml"' <<<"$printed" ||
  fail "print-config does not show the body's template: $printed"
refused 3 'bad settings: camera-sim script "absent@x": event 1 "absent@x": the time needs a unit' \
  "$boothd" --camera-sim "absent@x" --print-config
refused 3 'bad settings: gpio-sim script "start@x": event 1' "$boothd" --replay rec.oni --gpio-sim "start@x" --media stick --spool spool-g
echo "fault_inputs: ok ($cases bad inputs refused with their name and reason)"
