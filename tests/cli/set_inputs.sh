#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# `booth render` and `booth crowd` read a LOD set as the library does: a level file that is not
# the manifest's (a swapped lod0.glb drew as the set's), a switch distance that is negative or out
# of order, levels beyond a ladder's 16 or two levels on one file are refused (exit 3, naming the
# file and the field); and crowd's SSIM gate fails when an agent covers no pixel at a switch
# (it passed on two empty pictures).
set -euo pipefail
booth=$1
data=$2
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cat >"$tmp/ladder.toml" <<'TOML'
name = "test"
vertical_fov_deg = 60.0
avatar_height_m = 1.75
[[level]]
name = "fine"
faces = 2000
switch_distance_m = 0.0
[[level]]
name = "rough"
faces = 400
switch_distance_m = 400.0
TOML
"$booth" lod "$data/makehuman-body.obj" "$tmp/set" --ladder "$tmp/ladder.toml" --samples 2000 \
  >/dev/null || [ $? -eq 5 ] || fail "booth lod failed"

# variant NAME PYTHON: a copy of the set whose manifest.json PYTHON changes (m is the manifest).
variant() {
  cp -r "$tmp/set" "$tmp/$1"
  python3 - "$tmp/$1/manifest.json" "$2" <<'PY'
import json, sys
path, change = sys.argv[1], sys.argv[2]
m = json.load(open(path))
exec(change)
json.dump(m, open(path, "w"), indent=2)
PY
}

cp -r "$tmp/set" "$tmp/swapped"
cp "$tmp/set/lod1.glb" "$tmp/swapped/lod0.glb"
variant negative 'm["levels"][1]["switch_distance_m"] = -30.0'
variant many 'm["levels"] = [m["levels"][0]] * 300'
variant shared 'm["levels"][1]["files"]["glb"]["path"] = m["levels"][0]["files"]["glb"]["path"]'

for cmd in render crowd; do
  args=("$tmp/r.png")
  [[ $cmd == crowd ]] && args=(--agents 4 --frames 1 --width 64 --height 36)
  out=$(expect_exit 3 "$booth" "$cmd" "$tmp/swapped" "${args[@]}")
  grep -q "lod0.glb" <<<"$out" || fail "$cmd of a swapped lod0.glb: $out"
  out=$(expect_exit 3 "$booth" "$cmd" "$tmp/negative" "${args[@]}")
  grep -q "levels\[1\].switch_distance_m: must be finite and farther" <<<"$out" ||
    fail "$cmd of a negative switch distance: $out"
  out=$(expect_exit 3 "$booth" "$cmd" "$tmp/many" "${args[@]}")
  grep -q "levels: 300 levels, more than a ladder has (16)" <<<"$out" || fail "$cmd of 300 levels: $out"
  out=$(expect_exit 3 "$booth" "$cmd" "$tmp/shared" "${args[@]}")
  grep -q "is another level's file too" <<<"$out" || fail "$cmd of two levels on one file: $out"
done
[[ ! -e $tmp/r.png ]] || fail "a refused render wrote its picture"

# The switch at 400 m in a 16x16 picture: the agent covers no pixel, so the gate cannot pass.
rc=0
out=$("$booth" crowd "$tmp/set" --agents 4 --frames 1 --width 16 --height 16 --ssim 0 2>&1) || rc=$?
if [[ $rc == 7 ]]; then
  # No EGL display (qemu's softpipe has no 4x multisampling): nothing is drawn, nothing judged.
  skip_missing_tool "no EGL display: crowd's gate at 0 px not checked: $out"
fi
[[ $rc == 5 ]] || fail "crowd's gate at 0 px: exit $rc, expected 5: $out"
grep -q "agent not on screen (0 px): the switch cannot be judged" <<<"$out" ||
  fail "crowd's gate at 0 px: $out"
echo "set_inputs: every bad set refused, the gate needs the agent on screen"
