#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth render from the command line: a mesh's three views and a LOD set's contact sheet as PNG,
# the sizes asked for, the same bytes twice, and bad input. Where no EGL display can be opened
# (exit 7) the test ends with 77 (skipped), or fails under `dev test` (skip_missing_tool).
# usage: render.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"
# PNG width and height from the IHDR chunk (bytes 16-23).
png_size() { od -An -tu1 -j16 -N8 "$1" | awk '{printf "%dx%d\n", $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8}'; }

help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q render <<<"$help" || fail "booth --help does not list render"
"$booth" render --help > "$tmp/help.txt"
for flag in --size --view --level; do
  grep -q -- "$flag" "$tmp/help.txt" || fail "booth render --help does not document $flag"
done

rc=0
"$booth" render "$data/makehuman-body.obj" "$tmp/body.png" --view front --size 160x120 \
  > "$tmp/out.txt" 2> "$tmp/err.txt" || rc=$?
# Exit 7 is "no EGL display" alone (Mesa is a declared package: under `dev test` that fails).
[ "$rc" -ne 7 ] || skip_missing_tool "no EGL display: $(cat "$tmp/err.txt")"
[ "$rc" -eq 0 ] || fail "booth render failed ($rc): $(cat "$tmp/err.txt")"
cat "$tmp/out.txt"
[ "$(png_size "$tmp/body.png")" = 160x120 ] || fail "body.png is $(png_size "$tmp/body.png"), not 160x120"
for v in three-quarter side; do
  "$booth" render "$data/makehuman-body.obj" "$tmp/body-$v.png" --view "$v" --size 160x120 > /dev/null \
    || fail "--view $v failed"
  cmp -s "$tmp/body.png" "$tmp/body-$v.png" && fail "--view $v drew the same picture as front"
done
"$booth" render "$data/makehuman-body.obj" "$tmp/again.png" --view front --size 160x120 > /dev/null
cmp -s "$tmp/body.png" "$tmp/again.png" || fail "the same render gave different bytes"

# A small LOD set of the body (MakeHuman is in decimetres: the set is what `booth lod` makes of
# it as it is), its contact sheet (3 levels of 100x120 pictures) and one level's view.
cat > "$tmp/ladder.toml" <<'TOML'
name = "test"
[[level]]
name = "fine"
faces = "full"
switch_distance_m = 0.0
[[level]]
name = "medium"
faces = 2000
switch_distance_m = 40.0
[[level]]
name = "rough"
faces = 500
switch_distance_m = 100.0
TOML
"$booth" lod "$data/makehuman-body.obj" "$tmp/body-1" --ladder "$tmp/ladder.toml" --samples 2000 \
  > /dev/null || [ $? -eq 5 ] || fail "booth lod failed"
"$booth" render "$tmp/body-1" "$tmp/sheet.png" --size 100x120 > "$tmp/out.txt" || fail "sheet failed"
cat "$tmp/out.txt"
grep -q "sheet of $tmp/body-1 (3 levels)" "$tmp/out.txt" || fail "the sheet is not of 3 levels"
# 3 columns of 100 px and 3 rows of 120 px, 8 px apart and around: 8+3*100+2*8+8 = 332 wide;
# 8 + title (17+8) + 3*120 + 2*8 + 4 caption lines (4*17+4) + 8 = 489 high.
[ "$(png_size "$tmp/sheet.png")" = 332x489 ] || fail "sheet.png is $(png_size "$tmp/sheet.png")"
"$booth" render "$tmp/body-1" "$tmp/rough.png" --view side --level 2 --size 80x80 > /dev/null \
  || fail "--level 2 failed"

# Bad input: exit 2 for flags, 3 for files, with a message naming them.
set +e
"$booth" render "$data/makehuman-body.obj" "$tmp/x.png" --size 0x10 2> "$tmp/err.txt"
[ $? -eq 2 ] && grep -q -- "--size 0x10" "$tmp/err.txt" || fail "--size 0x10 was not refused"
# A size every side of which is allowed, but whose framebuffers the driver would refuse (it was
# exit 6, "the multisampled framebuffer is incomplete", after the mesh was read).
"$booth" render "$data/makehuman-body.obj" "$tmp/x.png" --size 16384x16384 2> "$tmp/err.txt"
[ $? -eq 2 ] && grep -q -- "--size 16384x16384: 268435456 pixels, more than the 33554432" "$tmp/err.txt" ||
  fail "--size 16384x16384 was not refused: $(cat "$tmp/err.txt")"
"$booth" render "$data/makehuman-body.obj" "$tmp/x.png" --view top 2> /dev/null
[ $? -eq 2 ] || fail "--view top was not refused"
"$booth" render "$tmp/body-1" "$tmp/x.png" --level 7 --view front 2> "$tmp/err.txt"
[ $? -eq 2 ] && grep -q "the set has 3 levels" "$tmp/err.txt" || fail "--level 7 was not refused"
"$booth" render "$tmp/missing.ply" "$tmp/x.png" 2> "$tmp/err.txt"
[ $? -eq 3 ] && grep -q "missing.ply" "$tmp/err.txt" || fail "a missing mesh was not refused"
mkdir "$tmp/not-a-set"
"$booth" render "$tmp/not-a-set" "$tmp/x.png" 2> "$tmp/err.txt"
[ $? -eq 3 ] && grep -q "manifest.json" "$tmp/err.txt" || fail "a folder without a manifest was not refused"
set -e
echo "render: ok"
