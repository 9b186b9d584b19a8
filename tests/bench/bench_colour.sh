#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The colour benchmark (issue 17's targets), a program that prints a table, not a timed test: the
# bundled head painted in each palette (booth paint: light, medium, dark) and a second head shape
# (the head broadened, painted medium), each one turn on the virtual Kinect with its colour camera
# (booth synth), reconstructed with colour (booth reconstruct);
# the colour error is CIELAB dE76 at each vertex of the reconstruction against the painted
# truth's colour at the closest point. Each head is reconstructed twice from the same recording:
# the booth's fusion (views weighted by angle, each frame's exposure and white balance matched)
# and plain per-voxel averaging; and, where the build has it, by Open3D's coloured TSDF fed with
# the booth's poses (bench_colour_open3d.cpp). Targets: median <= 6, 90th percentile <= 15.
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
peer="$build/tests/bench/bench_colour_open3d"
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

# A second head shape: the painted head made broader and shallower (x 1.12, z 0.92 about its
# centre), a different geometry under the same painted layout.
broaden() {
  python3 - "$1" "$2" <<'PY'
import struct, sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
header = data[:end].decode().split("\n")
assert "format binary_little_endian 1.0" in header, "a binary little-endian PLY"
n, props, in_vertex = 0, [], False
for line in header:
    w = line.split()
    if w[:2] == ["element", "vertex"]:
        n, in_vertex = int(w[2]), True
    elif w[:1] == ["element"]:
        in_vertex = False
    elif in_vertex and w[:1] == ["property"]:
        props.append((w[1], w[2]))
codes = {"float": "f", "double": "d", "uchar": "B", "uint8": "B", "float32": "f", "int": "i"}
fmt = "<" + "".join(codes[t] for t, _ in props)
names = [p for _, p in props]
size = struct.calcsize(fmt)
rows = [list(struct.unpack_from(fmt, data, end + i * size)) for i in range(n)]
ix, iz = names.index("x"), names.index("z")
cx = sum(r[ix] for r in rows) / n
cz = sum(r[iz] for r in rows) / n
out = bytearray(data[:end])
for r in rows:
    r[ix] = cx + 1.12 * (r[ix] - cx)
    r[iz] = cz + 0.92 * (r[iz] - cz)
    out += struct.pack(fmt, *r)
out += data[end + n * size:]
open(sys.argv[2], "wb").write(out)
PY
}

printf '%-13s %-34s %8s %8s %8s %8s\n' head fusion median p90 frames "fused s"
for head in light medium dark broad-medium; do
  palette=${head#broad-}
  "$booth" paint "$root/tests/data/igea-head.ply" "$tmp/$head.ply" --palette "$palette" >/dev/null
  [[ $head != broad-* ]] || broaden "$tmp/$head.ply" "$tmp/$head.ply"
  "$booth" synth "$tmp/$head.ply" "$tmp/$head.oni" --resolution "$resolution" \
    --frames "$frames" --degrees-per-frame "$(python3 -c "print(360 / $frames)")" \
    --ground-truth "$tmp/$head-gt.ply" >/dev/null
  for fusion in weighted plain; do
    start=$(date +%s.%N)
    "$booth" reconstruct "$tmp/$head.oni" "$tmp/$head-$fusion.ply" --colour-fusion "$fusion" \
      --ground-truth-mesh "$tmp/$head-gt.ply" --report "$tmp/$head-$fusion.json" >/dev/null
    end=$(date +%s.%N)
    read -r median p90 fused <<<"$(summary "$tmp/$head-$fusion.json")"
    label=$([[ $fusion == weighted ]] && echo "booth (weighted, exposure matched)" ||
      echo "plain per-voxel averaging")
    printf '%-13s %-34s %8s %8s %8s %8.1f\n' "$head" "$label" "$median" "$p90" "$fused" \
      "$(python3 -c "print($end - $start)")"
  done
  # The peer, where the build has it (Open3D): its own line of bench_colour_open3d's two (the
  # other is the booth again, which it runs for the poses it feeds Open3D).
  if [[ -x $peer ]]; then
    read -r median p90 vertices seconds <<<"$("$peer" "$tmp/$head.oni" "$tmp/$head-gt.ply" |
      sed -n 's/^Open3D VBG colour, booth poses *//p')"
    printf '%-13s %-34s %8s %8s %8s %8s\n' "$head" "Open3D VBG colour, booth poses" "$median" \
      "$p90" "$frames" "$seconds"
  fi
done
[[ -x $peer ]] || echo "(no Open3D peer: $peer was not built; libopen3d-dev)"
echo "targets: median <= 6, p90 <= 15 (CIELAB dE76); $resolution, $frames frames a turn"
