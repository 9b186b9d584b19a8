#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Colour from the command line (issue 17): a painted head recorded with the virtual Kinect's colour
# camera (booth synth), reconstructed with its colour (booth reconstruct): the mesh's vertices
# carry red, green and blue, the report the frames fused and the colour error against the painted
# truth; a recording without colour, and --no-colour, give a grey mesh and say why.
# usage: colour.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

expect_exit 0 "$booth" paint "$data/igea-head.ply" "$tmp/painted.ply" --palette medium >/dev/null
out=$(expect_exit 0 "$booth" synth "$tmp/painted.ply" "$tmp/scan.oni" --resolution 320x240 \
  --frames 60 --degrees-per-frame 6 --ground-truth "$tmp/gt.ply")
grep -q "60 frames of 320x240 depth and colour" <<<"$out" || fail "synth: $out"
out=$(expect_exit 0 "$booth" reconstruct "$tmp/scan.oni" "$tmp/recon.ply" \
  --ground-truth-mesh "$tmp/gt.ply" --report "$tmp/recon.json")
grep -q "colour: fused from 60 frames" <<<"$out" || fail "reconstruct: $out"
grep -q "colour error (CIELAB dE76" <<<"$out" || fail "no colour error: $out"
python3 - "$tmp" <<'PY' || fail "the reconstruction's colour"
import json, sys
tmp = sys.argv[1]
r = json.load(open(f"{tmp}/recon.json"))
c, e = r["colour"], r["colour_error"]
assert c["fused"] and c["written"] and c["frames_fused"] == 60, c
assert c["frames_missing"] == 0 and c["frames_corrupt"] == 0 and c["bricks_dropped"] == 0, c
# Issue 17's targets: median <= 6, 90th percentile <= 15.
assert e["median_de76"] <= 6 and e["p90_de76"] <= 15, e
header = open(f"{tmp}/recon.ply", "rb").read(600).split(b"end_header")[0].decode()
assert "property uchar red" in header and "property uchar blue" in header, header
PY
# --no-colour, and a recording without a colour stream: grey, and the line says why.
out=$(expect_exit 0 "$booth" reconstruct "$tmp/scan.oni" "$tmp/grey.ply" --no-colour)
grep -q "colour: not fused (--no-colour)" <<<"$out" || fail "--no-colour: $out"
expect_exit 0 "$booth" synth "$data/igea-head.ply" "$tmp/depth-only.oni" --resolution 320x240 \
  --frames 40 --degrees-per-frame 9 >/dev/null
out=$(expect_exit 0 "$booth" reconstruct "$tmp/depth-only.oni" "$tmp/grey2.ply")
grep -q "colour: none: the recording has no colour stream" <<<"$out" || fail "depth only: $out"
for f in grey grey2; do
  header=$(head -c 400 "$tmp/$f.ply" | tr -d '\0')
  ! grep -q "property uchar red" <<<"$header" || fail "$f.ply has colours"
done
# --colour on for an uncoloured mesh: the colour camera sees it grey; off: depth only.
out=$(expect_exit 0 "$booth" synth "$data/igea-head.ply" "$tmp/grey-colour.oni" \
  --resolution 320x240 --frames 2 --colour on)
grep -q "and colour (the mesh has none: grey)" <<<"$out" || fail "--colour on: $out"
out=$(expect_exit 0 "$booth" synth "$tmp/painted.ply" "$tmp/off.oni" --resolution 320x240 \
  --frames 2 --colour off)
! grep -q "and colour" <<<"$out" || fail "--colour off: $out"
out=$(expect_exit 2 "$booth" synth "$tmp/painted.ply" "$tmp/x.oni" --colour maybe)
grep -q -- "--colour" <<<"$out" || fail "--colour maybe: $out"
echo "cli colour: ok"
