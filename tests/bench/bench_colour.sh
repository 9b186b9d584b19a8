#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The colour benchmark (issue 17's targets), a program that prints a table, not a timed test: the
# bundled head painted in each palette (booth paint: light, medium, dark), one turn on the virtual
# Kinect with its colour camera (booth synth), reconstructed with colour (booth reconstruct);
# the colour error is CIELAB dE76 at each vertex of the reconstruction against the painted
# truth's colour at the closest point. Each head is reconstructed twice from the same recording:
# the booth's fusion (views weighted by angle, each frame's exposure and white balance matched)
# and plain per-voxel averaging. Targets: median <= 6, 90th percentile <= 15.
# Usage: bench_colour.sh BUILD_DIR [--resolution 640x480|320x240] [--frames N]
set -euo pipefail
build=${1:?usage: bench_colour.sh BUILD_DIR [--resolution WxH] [--frames N]}
shift
resolution=320x240
frames=360
while [[ $# -gt 0 ]]; do
  case $1 in
    --resolution) resolution=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
booth="$build/firmware/booth"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The median, 90th percentile and fused frames of one reconstruction's report.
summary() {
  python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
e = r["colour_error"]
print("%.2f %.2f %d" % (e["median_de76"], e["p90_de76"], r["colour"]["frames_fused"]))' "$1"
}

printf '%-8s %-34s %8s %8s %8s %8s\n' palette fusion median p90 frames "fused s"
for palette in light medium dark; do
  "$booth" paint "$root/tests/data/igea-head.ply" "$tmp/$palette.ply" --palette "$palette" >/dev/null
  "$booth" synth "$tmp/$palette.ply" "$tmp/$palette.oni" --resolution "$resolution" \
    --frames "$frames" --degrees-per-frame "$(python3 -c "print(360 / $frames)")" \
    --ground-truth "$tmp/$palette-gt.ply" >/dev/null
  for fusion in weighted plain; do
    start=$(date +%s.%N)
    "$booth" reconstruct "$tmp/$palette.oni" "$tmp/$palette-$fusion.ply" --colour-fusion "$fusion" \
      --ground-truth-mesh "$tmp/$palette-gt.ply" --report "$tmp/$palette-$fusion.json" >/dev/null
    end=$(date +%s.%N)
    read -r median p90 fused <<<"$(summary "$tmp/$palette-$fusion.json")"
    label=$([[ $fusion == weighted ]] && echo "booth (weighted, exposure matched)" ||
      echo "plain per-voxel averaging")
    printf '%-8s %-34s %8s %8s %8s %8.1f\n' "$palette" "$label" "$median" "$p90" "$fused" \
      "$(python3 -c "print($end - $start)")"
  done
done
echo "targets: median <= 6, p90 <= 15 (CIELAB dE76); $resolution, $frames frames a turn"
