#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Colour from the command line (issue 17): a painted head recorded with the virtual Kinect's colour
# camera (booth synth), reconstructed with its colour (booth reconstruct): the mesh's vertices
# carry red, green and blue, the report the frames fused and the colour error against the painted
# truth; a recording without colour, and --no-colour, give a grey mesh and say why.
# usage: colour.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

expect_exit 0 "$booth" paint "$data/igea-head.ply" "$tmp/painted.ply" --palette medium >/dev/null
out=$(expect_exit 0 "$booth" synth "$tmp/painted.ply" "$tmp/scan.oni" --resolution 320x240 \
  --frames 60 --degrees-per-frame 6 --ground-truth "$tmp/gt.ply")
grep -q "60 frames of 320x240 depth and colour" <<<"$out" || fail "synth: $out"
out=$(expect_exit 0 "$booth" reconstruct "$tmp/scan.oni" "$tmp/recon.ply" \
  --ground-truth-mesh "$tmp/gt.ply" --report "$tmp/recon.json")
grep -q "colour: fused from 60 frames" <<<"$out" || fail "reconstruct: $out"
grep -q "colour error (CIELAB dE76" <<<"$out" || fail "no colour error: $out"
python3 - "$tmp" <<'PY' || fail "the reconstruction's colour"
import json, sys
tmp = sys.argv[1]
r = json.load(open(f"{tmp}/recon.json"))
c, e = r["colour"], r["colour_error"]
assert c["fused"] and c["written"] and c["frames_fused"] == 60, c
assert c["frames_missing"] == 0 and c["frames_corrupt"] == 0 and c["bricks_dropped"] == 0, c
# Issue 17's targets: median <= 6, 90th percentile <= 15.
assert e["median_de76"] <= 6 and e["p90_de76"] <= 15, e
header = open(f"{tmp}/recon.ply", "rb").read(600).split(b"end_header")[0].decode()
assert "property uchar red" in header and "property uchar blue" in header, header
PY
# boothd end to end on the coloured recording: every level of the set on the stick carries its
# baked texture, pipeline.texture_size (512 here) texels a side at the fine level; a size that is
# not one of the choices is refused at start.
boothd="$(dirname "$booth")/boothd"
mkdir -p "$tmp/stick"
expect_exit 0 "$boothd" --replay "$tmp/scan.oni" --gpio-sim "start@0.5s" --media "$tmp/stick" \
  --spool "$tmp/spool" --exit-when-idle --set camera.width=320 --set camera.height=240 \
  --set pipeline.texture_size=512 >/dev/null
set_dir=$(find "$tmp/stick/booth-avatars" -mindepth 1 -maxdepth 1 -type d -name 'scan-*')
python3 - "$set_dir" <<'PY' || fail "the replayed set's textures"
import json, struct, sys
m = json.load(open(sys.argv[1] + "/manifest.json"))
sizes = [level["texture"]["size"] for level in m["levels"]]
assert sizes[0] == 512 and all(256 <= s <= 512 for s in sizes), sizes
data = open(sys.argv[1] + "/lods.glb", "rb").read()
n = struct.unpack_from("<I", data, 12)[0]
g = json.loads(data[20:20 + n])
assert len(g["images"]) == len(m["levels"]), g["images"]
assert all(i["mimeType"] == "image/jpeg" for i in g["images"]), g["images"]
PY
out=$(expect_exit 3 "$boothd" --set pipeline.texture_size=300 --print-config)
grep -q "pipeline.texture_size = 300: must be one of 0, 256, 512, 1024, 2048, 4096" <<<"$out" ||
  fail "texture_size 300: $out"
# --no-colour, and a recording without a colour stream: grey, and the line says why.
out=$(expect_exit 0 "$booth" reconstruct "$tmp/scan.oni" "$tmp/grey.ply" --no-colour)
grep -q "colour: not fused (--no-colour)" <<<"$out" || fail "--no-colour: $out"
expect_exit 0 "$booth" synth "$data/igea-head.ply" "$tmp/depth-only.oni" --resolution 320x240 \
  --frames 40 --degrees-per-frame 9 >/dev/null
out=$(expect_exit 0 "$booth" reconstruct "$tmp/depth-only.oni" "$tmp/grey2.ply")
grep -q "colour: none: the recording has no colour stream" <<<"$out" || fail "depth only: $out"
for f in grey grey2; do
  header=$(head -c 400 "$tmp/$f.ply" | tr -d '\0')
  ! grep -q "property uchar red" <<<"$header" || fail "$f.ply has colours"
done
# --colour on for an uncoloured mesh: the colour camera sees it grey; off: depth only.
out=$(expect_exit 0 "$booth" synth "$data/igea-head.ply" "$tmp/grey-colour.oni" \
  --resolution 320x240 --frames 2 --colour on)
grep -q "and colour (the mesh has none: grey)" <<<"$out" || fail "--colour on: $out"
out=$(expect_exit 0 "$booth" synth "$tmp/painted.ply" "$tmp/off.oni" --resolution 320x240 \
  --frames 2 --colour off)
! grep -q "and colour" <<<"$out" || fail "--colour off: $out"
out=$(expect_exit 2 "$booth" synth "$tmp/painted.ply" "$tmp/x.oni" --colour maybe)
grep -q -- "--colour" <<<"$out" || fail "--colour maybe: $out"
# A textured OBJ (a PNG of two colours, left half red, right half blue, mapped by x): seen in its
# texture, --colour auto records colour, --ground-truth writes its colours per vertex.
python3 - "$tmp" <<'PY' || fail "writing the textured OBJ"
import struct, sys, zlib
d = sys.argv[1]
w, h = 64, 8
rows = b"".join(b"\0" + b"".join(bytes((220, 30, 30)) if x < w // 2 else bytes((30, 30, 220))
                                 for x in range(w)) for _ in range(h))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
       chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
open(f"{d}/two.png", "wb").write(png)
open(f"{d}/box.mtl", "w").write("newmtl paint\nmap_Kd two.png\n")
# A box 0.2 m wide: u from x, so the left half is red and the right half blue.
v = [(x, y, z) for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)]
quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
with open(f"{d}/box.obj", "w") as f:
    f.write("mtllib box.mtl\nusemtl paint\n")
    for p in v:
        f.write("v %g %g %g\n" % p)
    for p in v:
        f.write("vt %g 0.5\n" % (0.25 if p[0] < 0 else 0.75))
    for q in quads:
        f.write("f " + " ".join(f"{i + 1}/{i + 1}" for i in q) + "\n")
PY
out=$(expect_exit 0 "$booth" synth "$tmp/box.obj" "$tmp/box.oni" --resolution 320x240 \
  --frames 2 --height 0.2 --ground-truth "$tmp/box-truth.ply")
grep -q "2 frames of 320x240 depth and colour" <<<"$out" || fail "textured synth: $out"
python3 - "$tmp/box-truth.ply" <<'PY' || fail "the textured truth's colours"
import struct, sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
header = data[:end].decode().split("\n")
assert "format binary_little_endian 1.0" in header, header
n = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
props = [l.split()[1:] for l in header if l.startswith("property") and "list" not in l]
props = props[: next(i for i, p in enumerate(props) if p[1] == "blue") + 1]
fmt = "<" + "".join({"float": "f", "uchar": "B", "double": "d"}[p[0]] for p in props)
names = [p[1] for p in props]
size = struct.calcsize(fmt)
rows = [dict(zip(names, struct.unpack_from(fmt, data, end + i * size))) for i in range(n)]
# The box is turned into the booth's frame: its two x-halves are the two colours, whichever way.
red = [r for r in rows if r["red"] > 150 and r["blue"] < 80]
blue = [r for r in rows if r["blue"] > 150 and r["red"] < 80]
assert len(red) == len(blue) == n // 2, (len(red), len(blue), n)
PY
echo "cli colour: ok"
