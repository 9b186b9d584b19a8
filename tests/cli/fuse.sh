#!/usr/bin/env bash
# booth fuse from the command line: help, the Igea head on the shipped template (closed, one
# component, clean, with a report), and the errors (exit codes, messages that name the input).
# usage: fuse.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
root=$(cd "$data/../.." && pwd)
tpl="$root/config/bodies/makehuman/makehuman.toml"
head="$data/igea-head.ply"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q fuse <<<"$help" || fail "booth --help does not list fuse"
"$booth" fuse --help > "$tmp/help.txt" || fail "booth fuse --help failed"
for flag in --up --front --units --height --neck-fraction --fusion --band-rings --band-width --report; do
  grep -q -- "$flag" "$tmp/help.txt" || fail "booth fuse --help does not document $flag"
done

"$booth" fuse "$head" "$tpl" "$tmp/fused.ply" --report "$tmp/fused.json" > "$tmp/out.txt" 2> "$tmp/err.txt"
[ -s "$tmp/fused.ply" ] || fail "no fused mesh"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "summary: $(cat "$tmp/out.txt")"
grep -q "scale clamped\|clamped" "$tmp/err.txt" || fail "no warning about the clamped scale"
for want in '"boundary_edges": 0' '"components": 1' '"clean": true' '"F1"' '"F2"' '"Fc"' \
    '"vertices_added"' '"fuse_ms"' '"seam_intersections": 0'; do
  grep -q "$want" "$tmp/fused.json" || fail "report lacks $want"
done

grep -q '"fusion": "improved"' "$tmp/fused.json" || fail "the default fusion is not improved"

# Both variants of Table 1: the original (Kanai's overlay) keeps more vertices in Fc.
"$booth" fuse "$head" "$tpl" "$tmp/orig.ply" --fusion original --report "$tmp/orig.json" > "$tmp/out.txt" 2> "$tmp/err.txt"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "--fusion original: $(cat "$tmp/out.txt")"
fc() { sed -n '/"Fc"/,/}/s/.*"vertices": \([0-9]*\).*/\1/p' "$1"; }
fc_o=$(fc "$tmp/orig.json")
fc_i=$(fc "$tmp/fused.json")
[ -n "$fc_o" ] && [ -n "$fc_i" ] || fail "no Fc vertex counts: '$fc_o' '$fc_i'"
[ "$fc_i" -lt "$fc_o" ] || fail "improved Fc has $fc_i vertices, original $fc_o"

# Igea is in its own units (0.099 tall): scaled to an adult head's 0.23 m it fuses cleanly too.
"$booth" fuse "$head" "$tpl" "$tmp/fused-h.ply" --height 0.23 > "$tmp/out.txt" 2> "$tmp/err.txt"
grep -q "1 component, closed; clean" "$tmp/out.txt" || fail "--height: $(cat "$tmp/out.txt")"
cmp -s "$tmp/fused.ply" "$tmp/fused-h.ply" && fail "--height changed nothing"

# expect RC PATTERN ARGS...: booth fuse fails with exit code RC and stderr matching PATTERN.
expect() {
  local want=$1 pattern=$2 rc
  shift 2
  set +e
  "$booth" fuse "$@" > /dev/null 2> "$tmp/err.txt"
  rc=$?
  set -e
  [ "$rc" -eq "$want" ] || fail "booth fuse $*: exit $rc, expected $want: $(cat "$tmp/err.txt")"
  grep -q -- "$pattern" "$tmp/err.txt" || fail "booth fuse $*: message: $(cat "$tmp/err.txt")"
  [ ! -e "$tmp/x.ply" ] || fail "booth fuse $*: left an output"
}
expect 3 "missing.ply" "$tmp/missing.ply" "$tpl" "$tmp/x.ply"
expect 3 "missing.toml" "$head" "$tmp/missing.toml" "$tmp/x.ply"
expect 2 "must be in (0, 1)" "$head" "$tpl" "$tmp/x.ply" --neck-fraction 1.5
expect 2 "must be m, dm, cm or mm" "$head" "$tpl" "$tmp/x.ply" --units inch
expect 2 "must be on another axis than --up" "$head" "$tpl" "$tmp/x.ply" --up y --front -y
expect 2 "zipper not in" "$head" "$tpl" "$tmp/x.ply" --fusion zipper
echo "cli fuse: ok"
