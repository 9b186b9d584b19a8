#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth lod from the command line: the head scan's whole LOD set once (timed), its files checked
# against the manifest with sha256sum and through the Khronos glTF-Validator, a library, the same
# bytes on a replay, and bad input. The validator comes from `firmware/scripts/dev deps`
# ($BOOTH_NPM_DIR); without it (or without node) everything else runs and the test ends with 77.
# usage: lod.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
root=$(cd "$data/../.." && pwd)
npm_dir=${BOOTH_NPM_DIR:-$(dirname "$(dirname "$booth")")/npm}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$root/tests/support/cli.sh"

help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q lod <<<"$help" || fail "booth --help does not list lod"
"$booth" lod --help > "$tmp/help.txt"
for flag in --ladder --mask --formats --report --library --id --template; do
  grep -q -- "$flag" "$tmp/help.txt" || fail "booth lod --help does not document $flag"
done

# The whole head scan (268,686 faces) down the default ladder with the face mask, once.
set="$tmp/out/igea-1"
"$booth" lod "$data/igea-head.ply" "$set" --mask "$root/config/masks/igea-face.toml" \
  --formats obj,ply --template makehuman-default --report "$tmp/report.json" \
  --library "$tmp/stick/library" > "$tmp/out.txt" || fail "booth lod failed: $(cat "$tmp/out.txt")"
cat "$tmp/out.txt"
grep -q '"faces_decrease": true' "$tmp/report.json" || fail "faces do not decrease"
grep -q '"errors_rise": true' "$tmp/report.json" || fail "errors do not rise"
grep -q '"set_id": "igea-1"' "$set/manifest.json" || fail "the set id is not the folder's name"
grep -q '"template": "makehuman-default"' "$set/manifest.json" || fail "no template in the manifest"
grep -q '"mask_preset": "igea-face"' "$set/manifest.json" || fail "no mask preset in the manifest"
for f in lod0.glb lod1.glb lod2.glb lods.glb lod0.obj lod1.ply lod2.ply; do
  [ -f "$set/$f" ] || fail "$f was not written"
done
ls "$set" | grep -q '\.tmp$' && fail "a temporary file was left behind"

# Every file the set holds is in the manifest with the SHA-256 that sha256sum computes.
n=0
for f in "$set"/*; do
  name=$(basename "$f")
  [ "$name" = manifest.json ] && continue
  sum=$(sha256sum "$f" | cut -d' ' -f1)
  grep -q "\"path\": \"$name\"" "$set/manifest.json" || fail "$name is not in the manifest"
  grep -q "\"sha256\": \"$sum\"" "$set/manifest.json" || fail "$name: SHA-256 $sum is not in the manifest"
  n=$((n + 1))
done
[ "$n" -eq 10 ] || fail "expected 10 files besides the manifest, found $n"

# The library on the "stick": the set copied under its id, the index naming it.
grep -q '"set_id": "igea-1"' "$tmp/stick/library/index.json" || fail "the index lacks the set"
cmp -s "$set/lods.glb" "$tmp/stick/library/igea-1/lods.glb" || fail "the library's copy differs"

# Replayed with a pinned clock, the same input gives the same bytes, manifest included.
cat > "$tmp/ladder.toml" <<'EOF'
name = "small"
[[level]]
name = "all"
faces = "full"
switch_distance_m = 0
[[level]]
name = "few"
faces = 500
switch_distance_m = 25
EOF
for run in a b; do
  SOURCE_DATE_EPOCH=1714564800 "$booth" lod "$set/lod1.ply" "$tmp/$run/small" \
    --ladder "$tmp/ladder.toml" > /dev/null || fail "small set $run failed"
done
for f in manifest.json lod0.glb lod1.glb lods.glb; do
  cmp -s "$tmp/a/small/$f" "$tmp/b/small/$f" || fail "$f differs between two identical runs"
done
grep -q '"created_utc": "2024-05-01T12:00:00Z"' "$tmp/a/small/manifest.json" \
  || fail "SOURCE_DATE_EPOCH was not used"

# Levels out of order (a mesh smaller than the medium target): files written, exit 5, says why.
set +e
"$booth" lod "$set/lod2.ply" "$tmp/tiny" 2> "$tmp/err.txt" > /dev/null; rc=$?
set -e
[ "$rc" -eq 5 ] || fail "out-of-order levels: exit $rc, expected 5"
grep -q "level 1 (medium) has 1000 faces, not fewer than the 1000 of level 0" "$tmp/err.txt" \
  || fail "out-of-order levels: $(cat "$tmp/err.txt")"
grep -q '"faces_decrease": false' "$tmp/tiny/manifest.json" || fail "the manifest hides the order"

# Bad input: exit 3 and a message that names the file and the reason.
printf '[[level]]\nname = "a"\nfaces = 0\nswitch_distance_m = 0\n' > "$tmp/bad.toml"
set +e
"$booth" lod "$set/lod1.ply" "$tmp/x" --ladder "$tmp/bad.toml" 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 3 ] || fail "bad ladder: exit $rc, expected 3"
grep -q "bad.toml:3:9: level\[0\].faces = 0: must be at least 4" "$tmp/err.txt" \
  || fail "bad ladder: $(cat "$tmp/err.txt")"
[ ! -e "$tmp/x" ] || fail "a set was written for a bad ladder"

set +e
"$booth" lod "$tmp/missing.ply" "$tmp/x" 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 3 ] || fail "missing mesh: exit $rc, expected 3"
grep -q "missing.ply" "$tmp/err.txt" || fail "missing mesh: message does not name it"

set +e
"$booth" lod "$set/lod1.ply" "$tmp/.hidden" 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "bad set id: exit $rc, expected 2"

mkdir -p "$tmp/badlib"
printf '{"format": "booth-lod-library/1", "sets": [' > "$tmp/badlib/index.json"
set +e
"$booth" lod "$set/lod1.ply" "$tmp/y/s" --ladder "$tmp/ladder.toml" --library "$tmp/badlib" \
  2> "$tmp/err.txt" > /dev/null; rc=$?
set -e
[ "$rc" -eq 3 ] || fail "garbage index: exit $rc, expected 3"
grep -q "badlib/index.json: read index: not JSON" "$tmp/err.txt" \
  || fail "garbage index: $(cat "$tmp/err.txt")"

# A mesh the simplifier would refuse (an edge of three faces) is refused before any level: it
# made a set of out-of-order levels, exit 5.
cat > "$tmp/fin.off" <<'MESH'
OFF
5 3 0
0 0 0
1 0 0
0.5 1 0
0.5 -1 0
0.5 0 1
3 0 1 2
3 1 0 3
3 0 1 4
MESH
set +e
"$booth" lod "$tmp/fin.off" "$tmp/fin" 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 3 ] && grep -q "lod: the mesh is not a clean surface (.*non-manifold" "$tmp/err.txt" ||
  fail "a non-manifold mesh: exit $rc: $(cat "$tmp/err.txt")"
[ ! -e "$tmp/fin" ] || fail "a set was written for a non-manifold mesh"

# Last, the Khronos glTF-Validator over every .glb written: zero errors.
gltf_validate_or_skip "$npm_dir" 7 "$set"/*.glb "$tmp/a/small"/*.glb
echo "ok"
