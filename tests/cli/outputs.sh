#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The one output check of every `booth` command that writes (firmware/src/outputs.hpp): an output
# equal to an input, a destination that exists and is not a regular file, a missing folder, a
# wrong extension and two outputs on one path are refused with exit 3 before any work, naming
# the flag and the path, and nothing on disk changes.
set -euo pipefail
booth=$1
data=$2
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

head_mesh="$data/igea-head.ply"
cp "$head_mesh" "$tmp/head.ply"
sum=$(sha256sum "$tmp/head.ply")
mkfifo "$tmp/fifo.oni"
mkdir "$tmp/folder.ply"
# Fixtures with the bundled head's time, older than head.ply: the last check below finds every
# file a refused command wrote as newer than head.ply.
mkdir "$tmp/set" "$tmp/body" "$tmp/lib"
cp "$head_mesh" "$tmp/set/lod0.ply"
cp "$root/config/bodies/makehuman/makehuman.toml" "$root/config/bodies/makehuman/makehuman.ply" \
  "$tmp/body/"
touch -r "$head_mesh" "$tmp/set/lod0.ply" "$tmp/body/makehuman.toml" "$tmp/body/makehuman.ply"

# refused CMD... -- REASON: exit 3 and the message names the reason; the input is untouched.
refused() {
  local reason=${*: -1} out
  out=$(expect_exit 3 "${@:1:$#-1}")
  grep -qF -- "$reason" <<<"$out" || fail "'${*:1:$#-1}' did not say '$reason': $out"
  [[ $(sha256sum "$tmp/head.ply") == "$sum" ]] || fail "'${*:1:$#-1}' changed its input"
}

# booth synth: the ground truth on its own input (it was replaced, exit 0), a FIFO, any extension.
refused "$booth" synth "$tmp/head.ply" "$tmp/r.oni" --frames 2 --ground-truth "$tmp/head.ply" \
  "--ground-truth $tmp/head.ply: is an input of the command"
refused "$booth" synth "$tmp/head.ply" "$tmp/fifo.oni" --frames 2 "exists and is not a regular file"
[[ -p $tmp/fifo.oni ]] || fail "the FIFO was replaced"
refused "$booth" synth "$tmp/head.ply" "$tmp/r.ply" --frames 2 "the extension '.ply': must be .oni"
refused "$booth" synth "$tmp/head.ply" "$tmp/r.oni" --frames 2 --ground-truth "$tmp/r.oni" \
  "the extension '.oni': must be .ply, .obj"
refused "$booth" synth "$tmp/head.ply" "$tmp/missing/r.oni" --frames 2 "does not exist"
refused "$booth" synth "$tmp/head.ply" "$tmp/r" --frames 2 "OUT $tmp/r: no extension: must be .oni"
if [[ $(id -u) == 0 && -c /dev/full ]]; then
  refused "$booth" synth "$tmp/head.ply" /dev/full --frames 2 "OUT /dev/full: exists and is not a regular file"
  refused "$booth" clean "$tmp/head.ply" /dev/full "OUT /dev/full: exists and is not a regular file"
  [[ -c /dev/full ]] || fail "/dev/full is no longer a device"
fi
[[ ! -e $tmp/r.oni ]] || fail "a refused synth wrote its recording"

# The other writers: an output that is the input, a folder, another output, a wrong extension.
refused "$booth" clean "$tmp/head.ply" "$tmp/head.ply" "OUT $tmp/head.ply: is an input of the command"
refused "$booth" clean "$tmp/head.ply" "$tmp/folder.ply" "exists and is not a regular file"
refused "$booth" simplify "$tmp/head.ply" "$tmp/s.ply" --faces 100 --report "$tmp/s.ply" \
  "--report $tmp/s.ply: the extension '.ply': must be .json"
refused "$booth" masks "$tmp/head.ply" "$tmp/m.ply" "OUT $tmp/m.ply: the extension '.ply': must be .toml"
refused "$booth" masks "$tmp/head.ply" "$tmp" "exists and is not a regular file"
refused "$booth" render "$tmp/head.ply" "$tmp" "exists and is not a regular file"
refused "$booth" render "$tmp/head.ply" "$tmp/h.jpg" "must be .png"
refused "$booth" reconstruct "$tmp/fifo.oni" "$tmp/head.ply" --ground-truth-mesh "$tmp/head.ply" \
  "OUT $tmp/head.ply: is an input of the command"
refused "$booth" fuse "$tmp/head.ply" "$data/makehuman-body.obj" "$tmp/f.ply" --report "$tmp/f.ply" \
  "--report $tmp/f.ply: the extension '.ply': must be .json"
# Folders written into: lod's OUTDIR holding its input (--formats ply wrote lod0.ply over it),
# a library holding the set, an OUTDIR that is a file; fuse over its template's own body mesh;
# crowd's report inside the set it reads, not .json, and frames into a file.
refused "$booth" lod "$tmp/set/lod0.ply" "$tmp/set" --formats ply \
  "OUTDIR $tmp/set: holds $tmp/set/lod0.ply, an input of the command"
refused "$booth" lod "$tmp/head.ply" "$tmp/lib/s" --library "$tmp/lib" \
  "OUTDIR $tmp/lib/s: lies inside the set's place in --library $tmp/lib/s"
refused "$booth" lod "$tmp/head.ply" "$tmp/s" --library "$tmp/lib" --report "$tmp/lib/index.json" \
  "--report $tmp/lib/index.json: is an input of the command"
refused "$booth" lod "$tmp/head.ply" "$tmp/set" --report "$tmp/set/manifest.json" \
  "--report $tmp/set/manifest.json: lies inside OUTDIR $tmp/set"
refused "$booth" lod "$tmp/head.ply" "$tmp/head.ply" "OUTDIR $tmp/head.ply: exists and is not a folder"
refused "$booth" lod "$tmp/head.ply" "" "OUTDIR: empty: name a folder"
ln -s "$tmp/nowhere" "$tmp/dangling"
refused "$booth" lod "$tmp/head.ply" "$tmp/dangling" "OUTDIR $tmp/dangling: is a link to nothing"
refused "$booth" fuse "$tmp/head.ply" "$tmp/body/makehuman.toml" "$tmp/body/makehuman.ply" \
  "OUT $tmp/body/makehuman.ply: is an input of the command"
refused "$booth" crowd "$tmp/set" --report "$tmp/set/manifest.json" \
  "--report $tmp/set/manifest.json: lies inside SET $tmp/set"
refused "$booth" crowd "$tmp/set" --report "$tmp/r.txt" "--report $tmp/r.txt: the extension '.txt'"
refused "$booth" crowd "$tmp/set" --out "$tmp/head.ply" "--out $tmp/head.ply: exists and is not a folder"
refused "$booth" crowd "$tmp/set" --out "$tmp/set/frames" "--out $tmp/set/frames: lies inside SET"
[[ -z $(find "$tmp" -newer "$tmp/head.ply" -type f) ]] || fail "a refused command wrote a file"
echo "outputs: every refused output named, nothing written"
