#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth paint from the command line: the bundled head painted with each palette, written as a PLY
# whose vertices carry red, green and blue (read back by the booth's own reader: booth clean keeps
# the mesh), the report's regions, and bad input refused before any work.
# usage: paint.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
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
# The booth's own mesh reader takes the coloured file.
expect_exit 0 "$booth" clean "$tmp/light.ply" "$tmp/clean.ply" >/dev/null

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
echo "cli paint: ok"
