#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# booth regress: a folder of recordings replayed against stored expectations (docs/regress.md).
#  1. --update records the expectations (exit codes, faces, errors, topology, time, manifest);
#  2. a run against them passes, with its JUnit report and the closing "N passed, N failed" line;
#  3. changed expectations: a face count changed (exit 5, a JUnit failure naming the recording and
#     the level), an error moved by 1% (within the 2% tolerance: passes), another build's manifest
#     hash (not compared), a recording with no expectation (a failure saying so);
#  4. --shard 1/2 and 2/2 cover the recordings between them exactly once;
#  5. bad flags and inputs refused before any work (exit 2 or 3).
# Usage: regress.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
set -euo pipefail
booth=$1
data=$2
head_mesh="$data/igea-head.ply"
[[ -f $head_mesh ]] || { echo "skip: no $head_mesh"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

recs="$tmp/recs"
mkdir -p "$recs"
for seed in 1 2 3; do
  "$booth" synth "$head_mesh" "$recs/rec$seed.oni" --frames 90 --resolution 320x240 \
    --degrees-per-frame 4 --seed "$seed" >/dev/null
done
small=(--set camera.width=320 --set camera.height=240 --set recon.voxel_mm=2
  --set pipeline.head_faces=10000 --set storage.min_spool_free_mb=1 --set storage.obj=false)

# The testcase names of a JUnit file, one a line, and the failure messages of the failed ones.
junit_names() {
  python3 - "$1" <<'EOF'
import sys, xml.etree.ElementTree as ET
s = ET.parse(sys.argv[1]).getroot()
assert s.tag == "testsuite" and s.get("name") == "booth.regress", s.attrib
cases = s.findall("testcase")
assert int(s.get("tests")) == len(cases), s.attrib
assert int(s.get("failures")) == len([c for c in cases if c.find("failure") is not None])
float(s.get("time"))
for c in cases:
    assert c.get("classname") == "booth.regress" and float(c.get("time")) > 0, c.attrib
    f = c.find("failure")
    print(c.get("name") + ("\t" + f.get("message") if f is not None else ""))
EOF
}

# 1. Record the expectations.
out=$(expect_exit 0 "$booth" regress "$recs" --update "${small[@]}")
grep -q "replay(s) at once" <<<"$out" || fail "1: no parallelism line: $out"
[[ $(tail -1 <<<"$out") == "3 passed, 0 failed" ]] || fail "1: closing line: $out"
python3 - "$recs/expectations.json" <<'EOF' || fail "1: expectations: $(cat "$recs/expectations.json")"
import json, sys
e = json.load(open(sys.argv[1]))
assert e["format"] == "booth-regress-expectations/1"
assert sorted(e["recordings"]) == ["rec1.oni", "rec2.oni", "rec3.oni"], e["recordings"].keys()
for name, r in e["recordings"].items():
    assert r["exit_code"] == 0, (name, r)
    assert len(r["levels"]) >= 2 and r["levels"][0]["faces"] > r["levels"][1]["faces"], r
    assert r["topology"]["clean"] is True, r
    assert r["wall_s"] > 0 and len(r["manifest_sha256"]) == 64, r
    assert r["build"].startswith("booth "), r
EOF

# 1b. Recordings the booth cannot use: their exit code (5) is what is expected. With a memory
# budget of three quarters of the memory available, one replay runs at once, whatever --jobs says.
cut="$tmp/cut"
mkdir -p "$cut"
head -c 100 "$recs/rec1.oni" >"$cut/tiny.oni"
head -c 100000 "$recs/rec1.oni" >"$cut/truncated.oni"
avail_mb=$(awk '/^MemAvailable:/ {print int($2 / 1024)}' /proc/meminfo)
budget=$((avail_mb * 3 / 4))
((budget > 65536)) && budget=65536
out=$(expect_exit 0 "$booth" regress "$cut" --update --jobs 2 --set memory.budget_mb=$budget \
  --set storage.min_spool_free_mb=1)
grep -q "^tiny.oni  *updated  *5 " <<<"$out" || fail "1b: tiny.oni: $out"
if ((avail_mb < 2 * budget)); then
  grep -q "^booth regress: 1 replay(s) at once (--jobs 2; memory: .* / memory.budget_mb $budget = 1)" \
    <<<"$out" || fail "1b: the memory budget did not limit the replays: $out"
fi
python3 - "$cut/expectations.json" <<'EOF'
import json, sys
p = sys.argv[1]
e = json.load(open(p))
assert e["recordings"]["tiny.oni"]["exit_code"] == 5, e
assert e["recordings"]["tiny.oni"]["topology"] is None, e
e["recordings"]["tiny.oni"]["exit_code"] = 0
json.dump(e, open(p, "w"))
EOF
out=$(expect_exit 5 "$booth" regress "$cut" --junit "$tmp/cut.xml" --set storage.min_spool_free_mb=1)
grep -q "^truncated.oni  *pass " <<<"$out" || fail "1b: truncated.oni: $out"
fails=$(junit_names "$tmp/cut.xml")
grep -q $'^tiny.oni\texit code 5, expected 0' <<<"$fails" || fail "1b: JUnit: $fails"
grep -q "ended in Error: recording unusable" "$tmp/cut.xml" || fail "1b: no reason: $(cat "$tmp/cut.xml")"

# 2. The same recordings against them: all pass, the manifests compared (same build).
# (Wall times are compared only where this test asks for it, below: the machine's load between
# the runs is not the build's.)
out=$(expect_exit 0 "$booth" regress "$recs" --jobs 2 --junit "$tmp/all.xml" --wall-factor 0 \
  "${small[@]}")
[[ $(tail -1 <<<"$out") == "3 passed, 0 failed" ]] || fail "2: closing line: $out"
grep -q "not compared" <<<"$out" && fail "2: the manifest was not compared on the same build: $out"
names=$(junit_names "$tmp/all.xml")
[[ $names == $'rec1.oni\nrec2.oni\nrec3.oni' ]] || fail "2: JUnit testcases: $names"

# 3. and 4. Changed expectations, run as two shards; a fourth recording with no expectation.
cp "$recs/rec1.oni" "$recs/rec4.oni"
python3 - "$recs/expectations.json" <<'EOF'
import json, sys
p = sys.argv[1]
e = json.load(open(p))
r = e["recordings"]
r["rec2.oni"]["levels"][0]["faces"] += 1              # must fail
r["rec2.oni"]["levels"][1]["rms_m"] *= 1.01           # within 2%: must not
r["rec1.oni"]["build"] = "booth 0.0.1, another build"  # the manifest is not compared ...
r["rec1.oni"]["manifest_sha256"] = "0" * 64            # ... so this does not fail
r["rec3.oni"]["levels"][1]["max_m"] *= 0.99
r["rec2.oni"]["wall_s"] = 0.001                       # over 3x: must fail on shard 2
json.dump(e, open(p, "w"), indent=2)
EOF
# Sorted: rec1 rec2 rec3 rec4; shard 1/2 takes rec1 and rec3, shard 2/2 rec2 and rec4.
out1=$(expect_exit 0 "$booth" regress "$recs" --shard 1/2 --junit "$tmp/s1.xml" --wall-factor 0 \
  "${small[@]}")
[[ $(tail -1 <<<"$out1") == "2 passed, 0 failed" ]] || fail "3: shard 1/2: $out1"
grep -q "rec1.oni .*not compared (other build)" <<<"$out1" || fail "3: other build: $out1"
out2=$(expect_exit 5 "$booth" regress "$recs" --shard 2/2 --junit "$tmp/s2.xml" "${small[@]}")
[[ $(tail -1 <<<"$out2") == "0 passed, 2 failed" ]] || fail "3: shard 2/2: $out2"
s1=$(junit_names "$tmp/s1.xml")
s2=$(junit_names "$tmp/s2.xml")
[[ $s1 == $'rec1.oni\nrec3.oni' ]] || fail "4: shard 1/2 ran: $s1"
grep -q $'^rec2.oni\t.*fine faces: [0-9]*, expected [0-9]*' <<<"$s2" || fail "3: rec2: $s2"
grep -q $'^rec2.oni\t.*rms_m' <<<"$s2" && fail "3: a 1% error change failed: $s2"
grep -q $'^rec2.oni\t.*wall time [0-9.]* s, over 3x the expected 0.0 s' <<<"$s2" ||
  fail "3: rec2's wall time: $s2"
grep -q $'^rec4.oni\tno expectation for rec4.oni' <<<"$s2" || fail "3: rec4: $s2"
covered=$(printf '%s\n%s\n' "$s1" "$s2" | cut -f1 | sort | tr '\n' ' ')
[[ $covered == "rec1.oni rec2.oni rec3.oni rec4.oni " ]] || fail "4: the shards covered: $covered"
# The expectations are untouched without --update.
grep -q '"booth 0.0.1, another build"' "$recs/expectations.json" || fail "3: expectations changed"

# A shard with nothing in it (more tasks than recordings) passes with an empty report.
out=$(expect_exit 0 "$booth" regress "$recs" --shard 7/9 --junit "$tmp/empty.xml" "${small[@]}")
[[ $(tail -1 <<<"$out") == "0 passed, 0 failed" ]] || fail "empty shard: $out"
[[ -z $(junit_names "$tmp/empty.xml") ]] || fail "empty shard: $(cat "$tmp/empty.xml")"

# 5. Refused before any work: no report written, no replay started.
mkdir -p "$tmp/none"
bad() {  # CODE WHAT-THE-MESSAGE-NAMES ARGS...
  local code=$1 names=$2
  shift 2
  local msg
  msg=$(expect_exit "$code" "$booth" regress "$@")
  grep -q -- "$names" <<<"$msg" || fail "'regress $*': the message does not name $names: $msg"
  grep -q "replay(s) at once" <<<"$msg" && fail "'regress $*' started work: $msg"
  return 0
}
bad 2 --shard "$recs" --shard 0/2
bad 2 --shard "$recs" --shard 3/2
bad 2 --shard "$recs" --shard two
bad 2 --jobs "$recs" --jobs 0
bad 2 --jobs "$recs" --jobs -1
bad 2 --wall-factor "$recs" --wall-factor 0.5
bad 2 --wall-factor "$recs" --wall-factor -1
bad 3 DIR "$tmp/missing"
bad 3 "no \*.oni" "$tmp/none"
bad 3 --junit "$recs" --junit "$tmp/no/such/folder/r.xml"
bad 3 --junit "$recs" --junit "$tmp/none"
bad 3 --junit "$recs" --junit "$tmp/r.txt"
bad 3 --expect "$recs" --expect "$tmp/missing.json"
echo '{"format": "booth-regress-expectations/1", "recordings": {"x.oni": {}}}' >"$tmp/bad.json"
bad 3 x.oni "$recs" --expect "$tmp/bad.json"
bad 3 camera.widht "$recs" --set camera.widht=320
[[ ! -e $tmp/no && ! -e $tmp/r.txt ]] || fail "5: a refused run wrote a report"
echo "regress: passed"
