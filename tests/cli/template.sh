#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth template from the command line: help, the shipped bodies remade byte for byte, the
# report, a plane cut, and the errors (exit codes, messages that name the input, no file left).
# usage: template.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
root=$(cd "$data/../.." && pwd)
body="$data/makehuman-body.obj"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q template <<<"$help" || fail "booth --help does not list template"
"$booth" template --help > "$tmp/help.txt" || fail "booth template --help failed"
for flag in --cut-plane --cut-height --search --units --up --front --name --licence --head-scale --report \
    --rig --weights --groups --gender --ethnic --macro-targets --target; do
  grep -q -- "$flag" "$tmp/help.txt" || fail "booth template --help does not document $flag"
done

# The static body, remade with the command config/bodies/README.md gives: the same bytes.
licence="CC0 1.0 Universal: MakeHuman base mesh, makehumancommunity/makehuman, makehuman/data/3dobjs/base.obj (see that repository's LICENSE.ASSETS.md)"
mkdir "$tmp/default"
"$booth" template "$body" "$tmp/default/makehuman.toml" --cut-height 5.95 --units dm \
  --name "MakeHuman base mesh" --licence "$licence" > "$tmp/out.txt"
cmp -s "$tmp/default/makehuman.toml" "$root/config/bodies/makehuman/makehuman.toml" ||
  fail "the remade default TOML differs from config/bodies/makehuman/makehuman.toml"
cmp -s "$tmp/default/makehuman.ply" "$root/config/bodies/makehuman/makehuman.ply" ||
  fail "the remade default mesh differs from config/bodies/makehuman/makehuman.ply"
grep -q "1 component, 92 boundary edges in 1 loop; clean" "$tmp/out.txt" ||
  fail "summary does not say one clean loop: $(cat "$tmp/out.txt")"

# The rigged bodies of the library, remade with the commands config/bodies/README.md gives.
mh="$data/makehuman"
rig_flags=(--rig "$mh/rig.game_engine.json" --weights "$mh/weights.game_engine.json"
  --groups "$mh/basemesh_vertex_groups.json" --macro-targets "$mh/targets" --units dm)
rig_licence="CC0 1.0 Universal: MakeHuman base mesh, rig.game_engine and macro targets, makehumancommunity/makehuman and makehumancommunity/mpfb2 (see tests/data/makehuman/LICENSE.ASSETS.md)"
for spec in female:0:5.33 male:1:6.71; do
  IFS=: read -r name gender height <<<"$spec"
  mkdir "$tmp/$name"
  "$booth" template "$mh/base.obj" "$tmp/$name/$name.toml" "${rig_flags[@]}" --gender "$gender" \
    --cut-height "$height" --name "MakeHuman $name" --licence "$rig_licence" > "$tmp/out.txt"
  for f in "$name.toml" "$name.ply" "$name-head.ply"; do
    cmp -s "$tmp/$name/$f" "$root/config/bodies/$name/$f" ||
      fail "the remade $name body's $f differs from config/bodies/$name/$f"
  done
  grep -q "rig:   rig.game_engine, 53 joints" "$tmp/out.txt" || fail "$name: no rig in the summary"
done

# The narrowest section near a height, with a report; no --licence: a warning, and the TOML says so.
"$booth" template "$body" "$tmp/fit.toml" --cut-height 6 --search 0.1 --units dm \
  --report "$tmp/fit.json" > /dev/null 2> "$tmp/err.txt"
grep -q "no --licence given" "$tmp/err.txt" || fail "no warning without --licence"
grep -q '^licence = "unknown' "$tmp/fit.toml" || fail "licence not marked unknown"
for want in '"mode": "height"' '"boundary_loops": 1' '"components": 1' '"clean": true' \
    '"section_curves": 1' '"input_faces": 26756'; do
  grep -q "$want" "$tmp/fit.json" || fail "fit report lacks $want"
done
[ -s "$tmp/fit.ply" ] || fail "no mesh beside fit.toml"
grep -q 'mesh = "fit.ply"' "$tmp/fit.toml" || fail "fit.toml does not name fit.ply"

# A tilted plane, given in the input's units.
"$booth" template "$body" "$tmp/tilt.toml" --cut-plane "point:0,6,0 normal:0,1,0.2" --units dm \
  --licence test --report "$tmp/tilt.json" > /dev/null 2>&1
grep -q '"boundary_loops": 1' "$tmp/tilt.json" || fail "tilted cut: not one loop"

# expect RC PATTERN ARGS...: booth template fails with exit code RC, stderr matching PATTERN,
# and writes no x.toml or x.ply.
expect() {
  local want=$1 pattern=$2 rc
  shift 2
  set +e
  "$booth" template "$@" > /dev/null 2> "$tmp/err.txt"
  rc=$?
  set -e
  [ "$rc" -eq "$want" ] || fail "booth template $*: exit $rc, expected $want: $(cat "$tmp/err.txt")"
  grep -q -- "$pattern" "$tmp/err.txt" || fail "booth template $*: message: $(cat "$tmp/err.txt")"
  [ ! -e "$tmp/x.toml" ] && [ ! -e "$tmp/x.ply" ] || fail "booth template $*: left an output"
}
expect 3 "plane through (0, 60, 0) with normal (0, 1, 0): misses the mesh: no vertex is on the dropped side" \
  "$body" "$tmp/x.toml" --cut-plane "point:0,60,0 normal:0,1,0" --units dm
expect 3 "the kept part has 2 boundary loops on the plane, expected 1" \
  "$body" "$tmp/x.toml" --cut-plane "point:0,-2,0 normal:0,-1,0" --units dm
expect 3 "the heights 29 to 31 along up miss the mesh, whose heights span -8.1676 to 8.4913" \
  "$body" "$tmp/x.toml" --cut-height 30 --search 1 --units dm
expect 3 "missing.obj" "$tmp/missing.obj" "$tmp/x.toml" --cut-height 6
expect 2 'point needs 3 finite numbers x,y,z, got "0,6"' \
  "$body" "$tmp/x.toml" --cut-plane "point:0,6 normal:0,1,0"
expect 2 "excludes" "$body" "$tmp/x.toml" --cut-height 6 --cut-plane "point:0,6,0 normal:0,1,0"
expect 2 "give exactly one" "$body" "$tmp/x.toml"
expect 2 "must be m, dm, cm or mm" "$body" "$tmp/x.toml" --cut-height 6 --units inch
expect 2 'must be on another axis than --up' "$body" "$tmp/x.toml" --cut-height 6 --up y --front -y
expect 2 "must end in .toml" "$body" "$tmp/x.ply" --cut-height 6
expect 2 "must be 0 < MIN <= MAX" "$body" "$tmp/x.toml" --cut-height 6 --head-scale 1.2,0.9
# Not a whole body (both were accepted): a tetrahedron, and an open grid of 1,682 faces.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' > "$tmp/tet.obj"
python3 -c "
n = 30
print('\n'.join(f'v {x} {y} 0' for y in range(n) for x in range(n)))
for y in range(n - 1):
    for x in range(n - 1):
        a = y * n + x + 1
        print(f'f {a} {a + 1} {a + n + 1}')
        print(f'f {a} {a + n + 1} {a + n}')" > "$tmp/grid.obj"
expect 3 "tet.obj: not a body: 4 faces, fewer than a whole body's 500" "$tmp/tet.obj" "$tmp/x.toml" \
  --cut-height 0.5
expect 3 "grid.obj: not a body: not closed (116 boundary edges, 1 loop)" "$tmp/grid.obj" \
  "$tmp/x.toml" --cut-height 10
# Bad MakeHuman input: the flags that need --rig, and files that are not what they say.
expect 2 "need --rig" "$mh/base.obj" "$tmp/x.toml" --cut-height 5.33 --units dm --gender 0
expect 2 "needs --weights and --groups" "$mh/base.obj" "$tmp/x.toml" --cut-height 5.33 --units dm \
  --rig "$mh/rig.game_engine.json"
expect 2 "give both or neither" "$mh/base.obj" "$tmp/x.toml" --cut-height 5.33 \
  "${rig_flags[@]:0:6}" --units dm --gender 0
expect 3 "gender 2: must be in \[0, 1\]" "$mh/base.obj" "$tmp/x.toml" --cut-height 5.33 \
  "${rig_flags[@]}" --gender 2
expect 3 "ethnic shares sum to 1.2" "$mh/base.obj" "$tmp/x.toml" --cut-height 5.33 \
  "${rig_flags[@]}" --gender 0 --ethnic 0.4,0.4,0.4
printf '10 0.1 0 0\n25000 0.1 0 0\n' > "$tmp/alien.target"
expect 3 "alien.target: line 2: vertex 25000, but the base mesh has 19158: a target of another mesh" \
  "$mh/base.obj" "$tmp/x.toml" --cut-height 5.33 "${rig_flags[@]}" --gender 0 \
  --target "$tmp/alien.target:0.5"
printf '{"weights": {"head": [[0, 1.0]]}}' > "$tmp/weights.json"
expect 3 "weights.json: the weights do not cover the body: base-mesh vertex 1 has no weight" \
  "$mh/base.obj" "$tmp/x.toml" --cut-height 5.95 --units dm --rig "$mh/rig.game_engine.json" \
  --weights "$tmp/weights.json" --groups "$mh/basemesh_vertex_groups.json"
printf '{"weights": {"jaw": [[0, 1.0]]}}' > "$tmp/weights.json"
expect 3 "weights.json: bone 'jaw' is not in the rig" \
  "$mh/base.obj" "$tmp/x.toml" --cut-height 5.95 --units dm --rig "$mh/rig.game_engine.json" \
  --weights "$tmp/weights.json" --groups "$mh/basemesh_vertex_groups.json"
[ ! -e "$tmp/x-head.ply" ] || fail "a refused rigged template left its head"
echo "cli template: ok"
