#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth crowd from the command line, small: 60 agents, 2 frames of 160x90 in both modes, the
# frames written as PNG, the JSON report's fields, and bad input. The frame rates themselves are
# the benchmark's (docs/findings.md); here they only have to be there. Without an EGL display (exit 7) the
# test ends with 77 (skipped), or fails under `dev test` (skip_missing_tool).
# usage: crowd.sh BOOTH DATA_DIR
set -euo pipefail
booth=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

help=$("$booth" --help)  # whole: grep -q would close the pipe early (SIGPIPE, pipefail)
grep -q crowd <<<"$help" || fail "booth --help does not list crowd"
"$booth" crowd --help > "$tmp/help.txt"
for flag in --agents --frames --lod --out --report --ssim; do
  grep -q -- "$flag" "$tmp/help.txt" || fail "booth crowd --help does not document $flag"
done

cat > "$tmp/ladder.toml" <<'TOML'
name = "test"
[[level]]
name = "fine"
faces = 4000
switch_distance_m = 0.0
[[level]]
name = "medium"
faces = 1000
switch_distance_m = 40.0
[[level]]
name = "rough"
faces = 300
switch_distance_m = 100.0
TOML
"$booth" lod "$data/makehuman-body.obj" "$tmp/body-1" --ladder "$tmp/ladder.toml" --samples 2000 \
  > /dev/null || [ $? -eq 5 ] || fail "booth lod failed"

rc=0
"$booth" crowd "$tmp/body-1" --agents 60 --frames 2 --width 160 --height 90 --out "$tmp/frames" \
  --report "$tmp/report.json" --ssim 0 > "$tmp/out.txt" 2> "$tmp/err.txt" || rc=$?
# Exit 7 is "no EGL display" alone (Mesa is a declared package: under `dev test` that fails).
[ "$rc" -ne 7 ] || skip_missing_tool "no EGL display: $(cat "$tmp/err.txt")"
cat "$tmp/out.txt"
[ "$rc" -eq 0 ] || fail "booth crowd failed ($rc): $(cat "$tmp/err.txt")"
grep -qE '^  auto +[0-9.]+' "$tmp/out.txt" || fail "no LOD frame rate"
grep -qE '^  fine +[0-9.]+' "$tmp/out.txt" || fail "no all-fine frame rate"
grep -q 'LOD / all fine:' "$tmp/out.txt" || fail "no ratio"
[ "$(grep -c '^  switch body-1 LOD' "$tmp/out.txt")" -eq 2 ] || fail "not 2 switch checks"
for mode in lod fine; do
  for f in frame-0000.png frame-0001.png; do
    [ -s "$tmp/frames/$mode/$f" ] || fail "$mode/$f was not written"
  done
done
for key in '"runs"' '"fps"' '"mean_agents_per_level"' '"switches"' '"ssim"' '"lod_over_fine"'; do
  grep -q "$key" "$tmp/report.json" || fail "the report has no $key"
done

set +e
"$booth" crowd "$tmp/missing" --frames 1 2> "$tmp/err.txt"
[ $? -eq 3 ] && grep -q "missing" "$tmp/err.txt" || fail "a missing set was not refused"
"$booth" crowd "$tmp/body-1" --lod sometimes 2> /dev/null
[ $? -eq 2 ] || fail "--lod sometimes was not refused"
set -e
echo "crowd: ok"
