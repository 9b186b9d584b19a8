#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth fuse from the command line: help, the Igea head on the shipped template (closed, one
# component, clean, with a report), a given cut plane, the head frame's cut on a reconstruction,
# a mask carried onto the fused mesh and its LOD set through the Khronos glTF-Validator, and the
# errors (exit codes, messages that name the input). The validator comes from `firmware/scripts/dev
# deps` ($BOOTH_NPM_DIR); without it (or without node) everything else runs and the test ends 77.
# usage: fuse.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
root=$(cd "$data/../.." && pwd)
tpl="$root/config/bodies/makehuman/makehuman.toml"
head="$data/igea-head.ply"
npm_dir=${BOOTH_NPM_DIR:-$(dirname "$(dirname "$booth")")/npm}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$root/tests/support/cli.sh"

help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q fuse <<<"$help" || fail "booth --help does not list fuse"
"$booth" fuse --help > "$tmp/help.txt" || fail "booth fuse --help failed"
for flag in --up --front --units --height --neck-fraction --cut-plane --mask --mask-out --fusion \
    --band-rings --band-width --report; do
  grep -q -- "$flag" "$tmp/help.txt" || fail "booth fuse --help does not document $flag"
done

"$booth" fuse "$head" "$tpl" "$tmp/fused.ply" --report "$tmp/fused.json" > "$tmp/out.txt" 2> "$tmp/err.txt"
[ -s "$tmp/fused.ply" ] || fail "no fused mesh"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "summary: $(cat "$tmp/out.txt")"
grep -q "scale clamped\|clamped" "$tmp/err.txt" || fail "no warning about the clamped scale"
for want in '"boundary_edges": 0' '"components": 1' '"clean": true' '"F1"' '"F2"' '"Fc"' \
    '"vertices_added"' '"fuse_ms"' '"seam_intersections": 0'; do
  grep -q "$want" "$tmp/fused.json" || fail "report lacks $want"
done

grep -q '"fusion": "improved"' "$tmp/fused.json" || fail "the default fusion is not improved"

# Both variants of Table 1: the original (Kanai's overlay) keeps more vertices in Fc.
"$booth" fuse "$head" "$tpl" "$tmp/orig.ply" --fusion original --report "$tmp/orig.json" > "$tmp/out.txt" 2> "$tmp/err.txt"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "--fusion original: $(cat "$tmp/out.txt")"
fc() { sed -n '/"Fc"/,/}/s/.*"vertices": \([0-9]*\).*/\1/p' "$1"; }
fc_o=$(fc "$tmp/orig.json")
fc_i=$(fc "$tmp/fused.json")
[ -n "$fc_o" ] && [ -n "$fc_i" ] || fail "no Fc vertex counts: '$fc_o' '$fc_i'"
[ "$fc_i" -lt "$fc_o" ] || fail "improved Fc has $fc_i vertices, original $fc_o"

# Igea is in its own units (0.099 tall): scaled to an adult head's 0.23 m it fuses cleanly too.
"$booth" fuse "$head" "$tpl" "$tmp/fused-h.ply" --height 0.23 > "$tmp/out.txt" 2> "$tmp/err.txt"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "--height: $(cat "$tmp/out.txt")"
cmp -s "$tmp/fused.ply" "$tmp/fused-h.ply" && fail "--height changed nothing"

# A plane given in the head's own units and axes (Igea: +y up, y from about -0.05 to 0.05): the
# cut is where it says, not at the default fraction.
"$booth" fuse "$head" "$tpl" "$tmp/plane.ply" --cut-plane "point:0,-0.025,0 normal:0,-1,0" \
  > "$tmp/out.txt" 2> "$tmp/err.txt" || fail "--cut-plane: $(cat "$tmp/err.txt")"
grep -q "cut at the plane given" "$tmp/out.txt" || fail "--cut-plane: $(cat "$tmp/out.txt")"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "--cut-plane: $(cat "$tmp/out.txt")"
cmp -s "$tmp/fused.ply" "$tmp/plane.ply" && fail "--cut-plane cut where the default does"

# A reconstruction in the first camera frame (up -y, facing the camera at the origin: -z), cut at
# its head frame's neck plane and prepared as boothd prepares a scan.
"$booth" fuse "$data/igea-recon-30k.ply" "$tpl" "$tmp/recon.ply" --up -y --front -z \
  --cut-plane head-frame --report "$tmp/recon.json" > "$tmp/out.txt" 2> "$tmp/err.txt" \
  || fail "--cut-plane head-frame: $(cat "$tmp/out.txt" "$tmp/err.txt")"
grep -q "cut at the head frame's neck plane" "$tmp/out.txt" || fail "head-frame: $(cat "$tmp/out.txt")"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "head-frame: $(cat "$tmp/out.txt")"
grep -q '"seam_intersections": 0' "$tmp/recon.json" || fail "head-frame: the seam self-intersects"

# The head scan's face mask follows its vertices into the fused mesh; the LOD set keeps it.
"$booth" fuse "$head" "$tpl" "$tmp/masked.ply" --mask "$root/config/masks/igea-face.toml" \
  --mask-out "$tmp/masked.toml" > "$tmp/out.txt" 2> "$tmp/err.txt" || fail "--mask: $(cat "$tmp/err.txt")"
cmp -s "$tmp/fused.ply" "$tmp/masked.ply" || fail "--mask changed the fused mesh"
masked=$(sed -n 's/.*mask: *\([0-9]*\) vertices of the fused mesh.*/\1/p' "$tmp/out.txt")
[ -n "$masked" ] && [ "$masked" -gt 1000 ] || fail "--mask: $(cat "$tmp/out.txt")"
grep -q 'shape = "vertices"' "$tmp/masked.toml" || fail "--mask-out: $(head -5 "$tmp/masked.toml")"
"$booth" lod "$tmp/masked.ply" "$tmp/set" --mask "$tmp/masked.toml" --report "$tmp/lod.json" \
  > "$tmp/out.txt" 2>&1 || fail "booth lod of the fused mesh: $(cat "$tmp/out.txt")"
kept=$(sed -n 's/.*"preserved_vertices": \([0-9]*\).*/\1/p' "$tmp/lod.json" | head -1)
[ -n "$kept" ] && [ "$kept" -gt 0 ] || fail "the fine level kept no masked vertex: $(cat "$tmp/lod.json")"

# expect RC PATTERN ARGS...: booth fuse fails with exit code RC and stderr matching PATTERN.
expect() {
  local want=$1 pattern=$2 rc
  shift 2
  set +e
  "$booth" fuse "$@" > /dev/null 2> "$tmp/err.txt"
  rc=$?
  set -e
  [ "$rc" -eq "$want" ] || fail "booth fuse $*: exit $rc, expected $want: $(cat "$tmp/err.txt")"
  grep -q -- "$pattern" "$tmp/err.txt" || fail "booth fuse $*: message: $(cat "$tmp/err.txt")"
  [ ! -e "$tmp/x.ply" ] || fail "booth fuse $*: left an output"
}
expect 3 "missing.ply" "$tmp/missing.ply" "$tpl" "$tmp/x.ply"
expect 3 "missing.toml" "$head" "$tmp/missing.toml" "$tmp/x.ply"
expect 2 "must be in (0, 1)" "$head" "$tpl" "$tmp/x.ply" --neck-fraction 1.5
expect 2 "must be m, dm, cm or mm" "$head" "$tpl" "$tmp/x.ply" --units inch
expect 2 "must be on another axis than --up" "$head" "$tpl" "$tmp/x.ply" --up y --front -y
expect 2 "zipper not in" "$head" "$tpl" "$tmp/x.ply" --fusion zipper
expect 2 "give one" "$head" "$tpl" "$tmp/x.ply" --neck-fraction 0.3 --cut-plane head-frame
expect 2 "expected \"point:x,y,z normal:x,y,z\"" "$head" "$tpl" "$tmp/x.ply" --cut-plane "point:1,2,3"
expect 2 "the normal must not be 0" "$head" "$tpl" "$tmp/x.ply" --cut-plane "point:0,0,0 normal:0,0,0"
expect 2 "give both or neither" "$head" "$tpl" "$tmp/x.ply" --mask "$root/config/masks/igea-face.toml"
expect 3 "a preset" "$head" "$tpl" "$tmp/x.ply" --mask "$root/config/masks/presets/default-face.toml" \
  --mask-out "$tmp/x.toml"

# A rigged body: booth fuse writes the skin into the PLY, booth lod --rig makes a skinned set with
# the walk and the idle; a static mesh or a template without a rig is refused, naming the file.
female="$root/config/bodies/female/female.toml"
"$booth" fuse "$data/igea-recon-30k.ply" "$female" "$tmp/rigged.ply" --up -y --front -z \
  --cut-plane head-frame > "$tmp/rig.txt" 2> /dev/null
grep -q "rig: rig.game_engine, 53 joints, four weights on every vertex" "$tmp/rig.txt" ||
  fail "the rigged fusion says nothing of its rig: $(cat "$tmp/rig.txt")"
"$booth" fuse "$head" "$tpl" "$tmp/static.ply" > "$tmp/static.txt" 2> /dev/null
grep -q "rig: none (the body template has no \[rig\]): a static avatar" "$tmp/static.txt" ||
  fail "the static fusion does not say it is static: $(cat "$tmp/static.txt")"
"$booth" lod "$tmp/rigged.ply" "$tmp/rigset" --rig "$female" > /dev/null
# Without --rig a skinned PLY is refused: its set would have no skeleton (it was written static).
set +e
"$booth" lod "$tmp/rigged.ply" "$tmp/norig-set" > /dev/null 2> "$tmp/err.txt"
rc=$?
set -e
[ "$rc" -eq 3 ] && grep -q "rigged.ply: carries skin weights (joint0..3, weight0..3) but no --rig" "$tmp/err.txt" ||
  fail "lod of a skinned mesh without --rig: exit $rc: $(cat "$tmp/err.txt")"
[ ! -e "$tmp/norig-set" ] || fail "the refused lod wrote its set"
# booth clean and booth simplify keep a skinned PLY's skin: the result still makes a rigged set.
"$booth" clean "$tmp/rigged.ply" "$tmp/rigged-clean.ply" > /dev/null
"$booth" simplify "$tmp/rigged-clean.ply" "$tmp/rigged-small.ply" --faces 8000 \
  --placement quadric > /dev/null 2>&1
"$booth" lod "$tmp/rigged-small.ply" "$tmp/rigset-small" --rig "$female" > /dev/null ||
  fail "the cleaned and simplified rigged avatar lost its skin"
python3 - "$tmp/rigset/manifest.json" <<'EOF' || fail "the rigged set's manifest has no rig"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["template"] == "female" and m["rig"]["name"] == "rig.game_engine", m["rig"]
assert [a["name"] for a in m["rig"]["animations"]] == ["walk", "idle"], m["rig"]
EOF
set +e
"$booth" lod "$tmp/fused.ply" "$tmp/x-set" --rig "$female" > /dev/null 2> "$tmp/err.txt"
rc=$?
set -e
[ "$rc" -eq 3 ] && grep -q "fused.ply: read: the vertex element has no 'joint0' property" "$tmp/err.txt" ||
  fail "lod --rig on a static mesh: exit $rc: $(cat "$tmp/err.txt")"
set +e
"$booth" lod "$tmp/rigged.ply" "$tmp/x-set" --rig "$tpl" > /dev/null 2> "$tmp/err.txt"
rc=$?
set -e
[ "$rc" -eq 3 ] && grep -q "makehuman.toml: the template has no \[rig\]" "$tmp/err.txt" ||
  fail "lod --rig with a static template: exit $rc: $(cat "$tmp/err.txt")"

# A painted head fused onto the rigged body keeps its colours (the body in its skin tone), and its
# rigged set is textured: each level a baked baseColorTexture.
"$booth" paint "$head" "$tmp/painted.ply" > /dev/null
"$booth" fuse "$tmp/painted.ply" "$female" "$tmp/painted-rigged.ply" > "$tmp/painted.txt" 2> /dev/null
grep -q "colour: the head's own; the body in the skin tone of the neck" "$tmp/painted.txt" ||
  fail "the painted fusion says nothing of its colour: $(cat "$tmp/painted.txt")"
"$booth" lod "$tmp/painted-rigged.ply" "$tmp/colourset" --rig "$female" > /dev/null
python3 - "$tmp/colourset/manifest.json" <<'EOF' || fail "the painted rigged set has no textures"
import json, sys
m = json.load(open(sys.argv[1]))
assert all(level["texture"]["format"] == "image/jpeg" for level in m["levels"]), m["levels"]
EOF

# Last, the Khronos glTF-Validator over the LOD sets (zero errors), and three.js playing the walk
# on every file of the rigged ones (the textured one with its texture as each material's map).
gltf_validate_or_skip "$npm_dir" 12 "$tmp/set"/*.glb "$tmp/rigset"/*.glb "$tmp/colourset"/*.glb
three_play_or_skip "$npm_dir" 53 walk,idle "$tmp/rigset"/*.glb "$tmp/colourset"/*.glb
echo "cli fuse: ok"
