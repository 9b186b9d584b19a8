#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth masks end to end: the bundled head placed as the virtual Kinect sees it at frame 0 (booth
# synth --ground-truth writes it in the first camera frame), its head frame and the default face
# preset placed on it, the mask file read back by booth simplify --mask, and the errors (exit
# codes, messages that name the input, no file left behind).
# Usage: masks.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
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

# One frame is enough: only the ground truth (the mesh in the first camera frame) is used.
"$booth" synth "$head_mesh" "$tmp/one.oni" --frames 1 --resolution 320x240 \
  --ground-truth "$tmp/gt.ply" >/dev/null || fail "synth exited $?"

"$booth" masks "$tmp/gt.ply" "$tmp/masks.toml" --report "$tmp/masks.json" || fail "masks exited $?"
[[ -s $tmp/masks.toml ]] || fail "no mask file"
for region in nose right_eye left_eye mouth right_ear left_ear; do
  grep -q "name = \"$region\"" "$tmp/masks.toml" || fail "masks.toml has no region $region"
done
grep -q 'shape = "vertices"' "$tmp/masks.toml" || fail "masks.toml has no vertices regions"

# The truth at frame 0 is the camera's -y (up) and -z (front, toward the camera) turned by the
# turntable's wobble, 0.5 degrees: within 3 degrees of these axes is checked.
angle() { # angle in degrees between the report's vector $1 and (x, y, z)
  python3 -c "import json,math,sys
v=json.load(open('$tmp/masks.json'))['$1']; t=[$2]
d=sum(a*b for a,b in zip(v,t))/math.sqrt(sum(a*a for a in v)*sum(b*b for b in t))
print('%.3f' % math.degrees(math.acos(max(-1,min(1,d)))))"
}
up_err=$(angle up 0,-1,0)
front_err=$(angle front 0,0,-1)
echo "up $up_err deg, front $front_err deg from the camera's axes"
python3 -c "import sys; sys.exit(0 if $up_err < 3 and $front_err < 3 else 1)" ||
  fail "head frame off: up $up_err deg, front $front_err deg"

# The simplifier takes the file as it is.
out=$("$booth" simplify "$tmp/gt.ply" "$tmp/simple.ply" --rate 0.9 --mask "$tmp/masks.toml") ||
  fail "simplify --mask exited $?"
[[ $out == *"preserved regions:"* ]] || fail "simplify did not use the mask: $out"

# A preset of its own, given by file: one sphere on the nose tip.
cat >"$tmp/nose.toml" <<'TOML'
frame = "head"
[[region]]
name = "tip"
shape = "sphere"
center = [0.0, 0.4, 0.0]
radius = 0.1
a = 2.5
TOML
"$booth" masks "$tmp/gt.ply" "$tmp/tip.toml" --preset "$tmp/nose.toml" >/dev/null ||
  fail "masks --preset exited $?"
grep -q 'name = "tip"' "$tmp/tip.toml" || fail "tip.toml has no region tip"
grep -q 'a = 2.5' "$tmp/tip.toml" || fail "tip.toml lost a = 2.5"

# Errors: exit 3 naming the input, exit 2 for bad flags; nothing written.
msg=$(expect_exit 3 "$booth" masks "$tmp/none.ply" "$tmp/x.toml")
[[ $msg == *"none.ply"* ]] || fail "the error does not name the mesh: $msg"
msg=$(expect_exit 3 "$booth" masks "$tmp/gt.ply" "$tmp/x.toml" --preset "$data/../../config/masks/igea-face.toml")
[[ $msg == *"igea-face.toml: not a preset"* ]] || fail "mesh mask as preset: $msg"
msg=$(expect_exit 3 "$booth" masks "$tmp/gt.ply" "$tmp/x.toml" --up 0,0,0)
[[ $msg == *"up hint (0, 0, 0): must be finite and not zero"* ]] || fail "zero up: $msg"
expect_exit 2 "$booth" masks "$tmp/gt.ply" "$tmp/x.toml" --up sideways >/dev/null
printf 'OFF\n8 12 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n' >"$tmp/cube.off"
msg=$(expect_exit 3 "$booth" masks "$tmp/cube.off" "$tmp/x.toml")
[[ $msg == *"cube.off"*"8 referenced vertices: a head needs at least 100"* ]] || fail "cube: $msg"
# Upside down (up given as +y, camera down): the profile has no chin below the nose.
msg=$(expect_exit 3 "$booth" masks "$tmp/gt.ply" "$tmp/x.toml" --up 0,1,0 --no-symmetry)
[[ $msg == *"no chin"* ]] || fail "upside down: $msg"
[[ ! -e $tmp/x.toml ]] || fail "a failed masks left x.toml"
echo "ok"
