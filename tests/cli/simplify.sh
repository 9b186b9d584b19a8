#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth simplify and booth clean from the command line: help, reports, determinism, bad input.
# usage: simplify.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
root=$(cd "$data/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# Every subcommand has a --help that names its flags.
help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q simplify <<<"$help" || fail "booth --help does not list simplify"
for cmd in clean simplify; do
  "$booth" "$cmd" --help > "$tmp/help.txt" || fail "booth $cmd --help failed"
  grep -q -- "--report" "$tmp/help.txt" || fail "booth $cmd --help does not document --report"
done

# The head scan at the paper's 90% rate with the bundled face mask: the report says what happened.
"$booth" simplify "$data/igea-head.ply" "$tmp/a.ply" --rate 0.9 \
  --mask "$root/config/masks/igea-face.toml" --seed 7 --report "$tmp/a.json" > "$tmp/out.txt"
for key in input_faces output_faces simplify_ms total_ms peak_rss_mb stopped_early; do
  grep -q "\"$key\"" "$tmp/a.json" || fail "report lacks $key"
done
grep -q '"input_faces": 268686' "$tmp/a.json" || fail "input_faces is not 268686"
grep -q '"stopped_early": false' "$tmp/a.json" || fail "stopped early at 90%"
grep -q '"order": "batched"' "$tmp/a.json" || fail "the default order is not batched"

# The greedy order: another valid result from the same input, said in the report.
"$booth" simplify "$data/igea-head.ply" "$tmp/g.ply" --rate 0.9 --order greedy \
  --report "$tmp/g.json" > /dev/null
grep -q '"order": "greedy"' "$tmp/g.json" || fail "--order greedy is not in the report"
grep -q '"output_faces": 2686[89]' "$tmp/g.json" || fail "--order greedy missed the target"
"$booth" simplify "$data/igea-head.ply" "$tmp/g.ply" --rate 0.9 --order sideways > /dev/null 2>&1 &&
  fail "--order sideways was accepted"

# Same seed, same bytes; another seed, another file.
"$booth" simplify "$data/igea-head.ply" "$tmp/b.ply" --rate 0.9 \
  --mask "$root/config/masks/igea-face.toml" --seed 7 > /dev/null
cmp -s "$tmp/a.ply" "$tmp/b.ply" || fail "the same seed gave different files"
"$booth" simplify "$data/igea-head.ply" "$tmp/c.ply" --rate 0.9 \
  --mask "$root/config/masks/igea-face.toml" --seed 8 > /dev/null
cmp -s "$tmp/a.ply" "$tmp/c.ply" && fail "another seed gave the same file"

# clean then simplify, through OBJ.
"$booth" clean "$data/makehuman-body.obj" "$tmp/body.obj" --report "$tmp/clean.json" > /dev/null
grep -q '"output_faces"' "$tmp/clean.json" || fail "clean report lacks output_faces"
"$booth" simplify "$tmp/body.obj" "$tmp/body-lod.obj" --faces 2000 > /dev/null

# Bad input: a clear message that names the file, exit code 3; no output file left behind.
set +e
"$booth" simplify "$tmp/missing.ply" "$tmp/x.ply" --rate 0.5 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 3 ] || fail "missing file: exit $rc, expected 3"
grep -q "missing.ply" "$tmp/err.txt" || fail "missing file: message does not name it"
[ ! -e "$tmp/x.ply" ] || fail "an output was written for a missing input"

head -c 1000 "$data/igea-head.ply" > "$tmp/truncated.ply"
set +e
"$booth" simplify "$tmp/truncated.ply" "$tmp/x.ply" --rate 0.5 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 3 ] || fail "truncated file: exit $rc, expected 3"
grep -q "truncated" "$tmp/err.txt" || fail "truncated file: message does not say so: $(cat "$tmp/err.txt")"

printf '[[region]]\nname = "x"\nshape = "sphere"\ncenter = [0, 0, 0]\nradius = -1\n' > "$tmp/bad.toml"
set +e
"$booth" simplify "$data/igea-head.ply" "$tmp/x.ply" --rate 0.5 --mask "$tmp/bad.toml" 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 3 ] || fail "bad mask: exit $rc, expected 3"
grep -q "bad.toml:5:10: region\[0\].radius = -1" "$tmp/err.txt" || fail "bad mask message: $(cat "$tmp/err.txt")"

set +e
"$booth" simplify "$data/igea-head.ply" "$tmp/x.ply" --rate 0.5 --memory-budget-mb 1 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 4 ] || fail "budget: exit $rc, expected 4"
grep -q "needs" "$tmp/err.txt" || fail "budget message does not say what it needs"

set +e
"$booth" simplify "$data/igea-head.ply" "$tmp/x.ply" 2> /dev/null; rc=$?
set -e
[ "$rc" -ne 0 ] || fail "no target accepted"
# Stopped early (a tetrahedron cannot lose a face): the mesh is written and the exit is 5, as
# `booth lod`'s for a level that stopped early (it was 0 here, 5 there).
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' > "$tmp/tet.obj"
set +e
"$booth" simplify "$tmp/tet.obj" "$tmp/tet.ply" --rate 0.5 2> "$tmp/err.txt"; rc=$?
set -e
[ "$rc" -eq 5 ] || fail "stopped early: exit $rc, expected 5"
grep -q "stopped early at 4 faces" "$tmp/err.txt" || fail "stopped early: $(cat "$tmp/err.txt")"
[ -s "$tmp/tet.ply" ] || fail "stopped early: the mesh was not written"
echo "cli simplify: ok"
