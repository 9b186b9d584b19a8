#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Flags checked before any work: an unsigned flag given a negative number (CLI11 read "-5" as
# 2^64 - 5: `simplify --faces -5` did nothing and exited 0, `--memory-budget-mb -1` meant no
# limit), a level past the input's levels (`render --level 5` of a mesh crashed), and the inputs
# that made a run unbounded (`synth --degrees-per-frame 0` recorded without end, `fuse
# --band-rings 1000000` ran for minutes). Each is refused at once, naming the flag.
set -euo pipefail
booth=$1
data=$2
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
head_mesh="$data/igea-head.ply"

# refused CODE CMD... -- TEXT: exits CODE within 20 s, saying TEXT; writes nothing.
refused() {
  local code=$1 text=${*: -1} out
  out=$(expect_exit "$code" timeout 20 "${@:2:$#-2}")
  grep -qF -- "$text" <<<"$out" || fail "'${*:2:$#-2}' did not say '$text': $out"
  [[ -z $(ls -A "$tmp") ]] || fail "'${*:2:$#-2}' wrote $(ls -A "$tmp")"
}

refused 2 "$booth" simplify "$head_mesh" "$tmp/s.ply" --faces -5 "--faces: must not be negative"
refused 2 "$booth" simplify "$head_mesh" "$tmp/s.ply" --faces 1000 --memory-budget-mb -1 \
  "--memory-budget-mb: must not be negative"
refused 2 "$booth" simplify "$head_mesh" "$tmp/s.ply" --faces 1000 --seed ' -3' "--seed: must not be negative"
refused 2 "$booth" lod "$head_mesh" "$tmp/set" --memory-budget-mb -1 "--memory-budget-mb: must not be negative"
refused 2 "$booth" synth "$head_mesh" "$tmp/r.oni" --seed -1 "--seed: must not be negative"
refused 2 "$booth" render "$head_mesh" "$tmp/r.png" --level -1 "--level: must not be negative"
refused 2 "$booth" render "$head_mesh" "$tmp/r.png" --level 5 "--level 5: the mesh has 1 level"
refused 2 "$booth" crowd "$tmp/none" --seed -1 "--seed: must not be negative"
refused 2 "$booth" fuse "$head_mesh" "$data/makehuman-body.obj" "$tmp/f.ply" --band-rings 1000000 \
  "--band-rings: 1000000: at most 100"
refused 3 "$booth" synth "$head_mesh" "$tmp/r.oni" --degrees-per-frame 0 \
  "--degrees-per-frame 0: one turn would take more than 54000 frames; give --frames"
refused 3 "$booth" synth "$head_mesh" "$tmp/r.oni" --frames 54001 "--frames 54001: must be 1 to 54000"
# boothd's settings, checked at start (booth replay runs boothd's code): a library folder off the
# stick (accepted, it failed after a whole scan, on every stick) and a spool inside the media
# root (the next start moved the stick's library into the spool's quarantine/).
media=$(mktemp -d)
trap 'rm -rf "$tmp" "$media"' EXIT
for library in ../escape /abs a/../b .; do
  refused 3 "$booth" replay "$tmp/none.oni" --media "$media" --spool "$media.spool" \
    --set "storage.library=$library" "storage.library = \"$library\": \"$library\" must be a folder below the stick's root"
done
refused 3 "$booth" replay "$tmp/none.oni" --media "$media" --spool "$media/spool" \
  "--media = \"$media\": must not be the same folder or one inside the other"
refused 3 "$booth" replay "$tmp/none.oni" --media "$media" --spool "$media.spool" \
  --set "storage.media_root=$media.spool/sticks" "must not be the same folder or one inside the other"
[[ -z $(ls -A "$media") && ! -e $media.spool ]] || fail "a refused start made folders"
echo "flags: every bad flag refused up front"
