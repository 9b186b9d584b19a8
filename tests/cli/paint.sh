#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth paint from the command line: the bundled head painted with each palette, written as a PLY
# whose vertices carry red, green and blue, the report's regions; booth clean and booth simplify
# keep the colours; bad input refused before any work.
# usage: paint.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
npm_dir=${BOOTH_NPM_DIR:-$(dirname "$(dirname "$booth")")/npm}
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

head_mesh="$data/igea-head.ply"
for palette in light medium dark; do
  out=$(expect_exit 0 "$booth" paint "$head_mesh" "$tmp/$palette.ply" --palette "$palette" \
    --report "$tmp/$palette.json")
  grep -q "palette $palette, 134345 vertices" <<<"$out" || fail "$palette: $out"
done
python3 - "$tmp" <<'PY' || fail "the painted heads"
import json, struct, sys
tmp = sys.argv[1]
colours = {}
for palette in ("light", "medium", "dark"):
    data = open(f"{tmp}/{palette}.ply", "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    props = [l.split()[-1] for l in header if l.startswith("property") and "list" not in l]
    assert props == ["x", "y", "z", "red", "green", "blue"], props
    assert "property uchar red" in header, header
    n = int(next(l for l in header if l.startswith("element vertex")).split()[-1])
    rec = struct.Struct("<fffBBB")
    colours[palette] = [rec.unpack_from(data, end + i * rec.size)[3:] for i in range(0, n, 997)]
    r = json.load(open(f"{tmp}/{palette}.json"))
    assert r["palette"] == palette and r["vertices"] == n, r
    regions = r["regions"]
    assert set(regions) == {"skin", "hair", "brows", "lips", "sclera", "iris", "pupil"}, regions
    assert all(v > 0 for v in regions.values()), regions
    assert sum(regions.values()) == n, regions
    assert regions["skin"] + regions["hair"] > 0.95 * n, regions
# The same vertices, other colours: the skin darkens from light to dark.
mean = {p: sum(sum(c) for c in cs) / len(cs) for p, cs in colours.items()}
assert mean["light"] > mean["medium"] > mean["dark"], mean
PY
# The tools that change a mesh keep its colours: booth clean and booth simplify (whose halfedge
# collapse keeps its survivors where they were, so each keeps its own colour exactly); an .obj
# cannot hold them, and the tool says so.
expect_exit 0 "$booth" clean "$tmp/light.ply" "$tmp/clean.ply" >/dev/null
expect_exit 0 "$booth" simplify "$tmp/light.ply" "$tmp/simple.ply" --faces 20000 >/dev/null
out=$(expect_exit 0 "$booth" simplify "$tmp/light.ply" "$tmp/simple.obj" --faces 20000)
grep -q "simple.obj holds no colours: write a .ply to keep them" <<<"$out" || fail "obj: $out"
python3 - "$tmp" <<'PY' || fail "the colours did not survive clean and simplify"
import struct, sys
tmp = sys.argv[1]
def vertices(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    props = [l.split()[-1] for l in header if l.startswith("property") and "list" not in l]
    assert props == ["x", "y", "z", "red", "green", "blue"], (path, props)
    n = int(next(l for l in header if l.startswith("element vertex")).split()[-1])
    rec = struct.Struct("<fffBBB")
    return [rec.unpack_from(data, end + i * rec.size) for i in range(n)]
source = vertices(f"{tmp}/light.ply")
# simplify: every survivor where it was, with its own colour.
painted = {v[:3]: v[3:] for v in source}
out = vertices(f"{tmp}/simple.ply")
assert len(out) < 12000, len(out)
assert all(v[:3] in painted for v in out)
wrong = [v for v in out if painted[v[:3]] != v[3:]]
assert not wrong, wrong[:3]
# clean: the same vertices in the same order, each smoothed by well under a millimetre and
# coloured from the closest point of the painted head: its own colour but at a region's edge.
out = vertices(f"{tmp}/clean.ply")
assert len(out) == len(source), (len(out), len(source))
diff = sorted(sum(abs(p - q) for p, q in zip(a[3:], b[3:])) for a, b in zip(source, out))
assert diff[len(diff) // 2] == 0 and diff[int(0.99 * len(diff))] <= 16, diff[-10:]
PY

# Refused before any work: no file written.
out=$(expect_exit 2 "$booth" paint "$head_mesh" "$tmp/x.ply" --palette green)
grep -q "green not in {light,medium,dark}" <<<"$out" || fail "palette: $out"
out=$(expect_exit 3 "$booth" paint "$head_mesh" "$tmp/x.obj")
grep -q "x.obj" <<<"$out" || fail "OUT .obj: $out"
out=$(expect_exit 3 "$booth" paint "$tmp/light.ply" "$tmp/light.ply")
grep -q "light.ply" <<<"$out" || fail "OUT = HEAD: $out"
out=$(expect_exit 2 "$booth" paint "$head_mesh" "$tmp/x.ply" --up 0,one,0)
grep -q -- "--up" <<<"$out" || fail "--up: $out"
out=$(expect_exit 3 "$booth" paint "$data/no-such-head.ply" "$tmp/x.ply")
grep -q "no-such-head.ply" <<<"$out" || fail "missing HEAD: $out"
[[ ! -e $tmp/x.ply && ! -e $tmp/x.obj ]] || fail "a refused run wrote its output"
# A LOD set of the painted head: every level's .glb (and the chain) carries a baked JPEG
# baseColorTexture over TEXCOORD_0 (no COLOR_0: glTF would multiply the two), the manifest its
# size, the .ply levels their red, green and blue; with --texture-size 0, COLOR_0 instead. The
# Khronos validator finds no error in any of them.
expect_exit 0 "$booth" lod "$tmp/simple.ply" "$tmp/set" --formats ply --samples 2000 >/dev/null
expect_exit 0 "$booth" lod "$tmp/simple.ply" "$tmp/set0" --samples 2000 --texture-size 0 >/dev/null
out=$(expect_exit 2 "$booth" lod "$tmp/simple.ply" "$tmp/set1" --texture-size 300)
grep -q -- "--texture-size" <<<"$out" || fail "--texture-size 300: $out"
python3 - "$tmp/set" "$tmp/set0" <<'PY' || fail "the LOD set lost its colours"
import glob, json, struct, sys
def gltf(f):
    data = open(f, "rb").read()
    n = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + n]), data[20 + n + 8:]
files = sorted(glob.glob(sys.argv[1] + "/*.glb"))
assert len(files) == 4, files
for f in files:
    g, binary = gltf(f)
    for mesh in g["meshes"]:
        for prim in mesh["primitives"]:
            assert "COLOR_0" not in prim["attributes"], (f, prim)
            uv = g["accessors"][prim["attributes"]["TEXCOORD_0"]]
            assert uv["type"] == "VEC2" and uv["componentType"] == 5126, uv
            assert g["accessors"][prim["attributes"]["_BOOTH_VERTEX"]]["count"] == uv["count"]
            tex = g["materials"][prim["material"]]["pbrMetallicRoughness"]["baseColorTexture"]
            image = g["images"][g["textures"][tex["index"]]["source"]]
            view = g["bufferViews"][image["bufferView"]]
            assert image["mimeType"] == "image/jpeg", image
            start = view.get("byteOffset", 0)
            assert binary[start:start + 2] == b"\xff\xd8", "not a JPEG image"
manifest = json.load(open(sys.argv[1] + "/manifest.json"))
sizes = [level["texture"]["size"] for level in manifest["levels"]]
assert sizes[0] == 1024 and all(128 <= s <= 1024 for s in sizes), sizes
for f in sorted(glob.glob(sys.argv[2] + "/*.glb")):
    g, _ = gltf(f)
    for mesh in g["meshes"]:
        for prim in mesh["primitives"]:
            a = g["accessors"][prim["attributes"]["COLOR_0"]]
            assert a["type"] == "VEC4" and a["componentType"] == 5121 and a["normalized"], a
            assert "TEXCOORD_0" not in prim["attributes"] and "material" not in prim
for f in sorted(glob.glob(sys.argv[1] + "/lod*.ply")):
    header = open(f, "rb").read(400).split(b"end_header")[0].decode()
    assert "property uchar red" in header and "property uchar blue" in header, (f, header)
PY
gltf_validate_or_skip "$npm_dir" 8 "$tmp/set"/*.glb "$tmp/set0"/*.glb
echo "cli paint: ok"
