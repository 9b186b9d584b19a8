# SPDX-License-Identifier: Apache-2.0
# Shared by the end-to-end boothd tests (tests/cli/replay_fat.sh, tests/cli/fault_*.sh,
# tests/soak/run): source it after `set -euo pipefail` and tests/support/cli.sh.
booth_support_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

# check_library STICK N: the stick's library holds exactly N sets, each listed once in index.json,
# one folder per listed set and no other, every file matching its manifest's SHA-256 and size, and
# nothing half-written (no temporary or hidden incoming name). Prints the set ids, one a line.
check_library() {
  python3 - "$1/booth-avatars" "$2" <<'EOF' || fail "library check failed on $1 (want $2 sets)"
import hashlib, json, os, sys
lib, want = sys.argv[1], int(sys.argv[2])
if want == 0 and not os.path.exists(os.path.join(lib, "index.json")):
    sys.exit(0)
index = json.load(open(os.path.join(lib, "index.json")))
ids = [s["set_id"] for s in index["sets"]]
assert len(ids) == want and len(set(ids)) == want, ("index.json", ids)
folders = [d for d in os.listdir(lib) if os.path.isdir(os.path.join(lib, d))]
assert sorted(folders) == sorted(ids), ("folders", folders, "index", ids)
for d in folders:
    m = json.load(open(os.path.join(lib, d, "manifest.json")))
    for f in m["files"]:
        p = os.path.join(lib, d, f["path"])
        assert os.path.getsize(p) == f["bytes"], p
        assert hashlib.sha256(open(p, "rb").read()).hexdigest() == f["sha256"], p
for root, dirs, files in os.walk(lib):
    for n in files + dirs:
        assert not n.endswith(".tmp") and not n.startswith(".incoming"), os.path.join(root, n)
print("\n".join(sorted(ids)))
EOF
}

# check_stick_consistent STICK: what a reader of the stick may see at any moment, even just after a
# kill mid-export: index.json (when there) lists each set once and every listed set is whole (its
# files match its manifest). A folder not (yet) listed may be partial: the export copies into the
# set's folder, manifest last, and lists it in index.json only after reading it back.
check_stick_consistent() {
  python3 - "$1/booth-avatars" <<'EOF' || fail "the stick $1 is not consistent"
import hashlib, json, os, sys
lib = sys.argv[1]
if not os.path.exists(os.path.join(lib, "index.json")):
    sys.exit(0)
ids = [s["set_id"] for s in json.load(open(os.path.join(lib, "index.json")))["sets"]]
assert len(set(ids)) == len(ids), ids
for d in ids:
    m = json.load(open(os.path.join(lib, d, "manifest.json")))
    for f in m["files"]:
        p = os.path.join(lib, d, f["path"])
        assert hashlib.sha256(open(p, "rb").read()).hexdigest() == f["sha256"], p
EOF
}

# wait_log LOG REGEX SECONDS: waits until a line of LOG matches REGEX (grep -E); status 1 on timeout.
wait_log() {
  local i
  for ((i = 0; i < $3 * 20; i++)); do
    grep -Eq -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

# spool_jobs SPOOL: the job folders in the spool (not the quarantine), one a line.
spool_jobs() {
  find "$1" -mindepth 1 -maxdepth 1 -type d -name 'scan-*' -printf '%f\n' 2>/dev/null | sort
}

# resumable_jobs SPOOL: the spool's jobs a restart would go on with (not given up, not exported).
resumable_jobs() {
  local j
  for j in $(spool_jobs "$1"); do
    python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if not s["failed"] and s["done"] not in ("none", "exported") else 1)' \
      "$1/$j/state.json" 2>/dev/null && echo "$j"
  done
  return 0
}

# power_cut SPOOL STICK SEED: what a power cut at the moment of a SIGKILL can do to the files whose
# pages were not yet on the disk. In a job folder, every file written after the job's state.json
# (mtime newer) is cut to a random length (0 included): the outputs of the step under way, and
# the temporaries of the atomic writes (booth writes each file to a temporary, fsyncs it, renames
# it, fsyncs the folder; only state.json says a step finished). On the stick, the temporaries of
# the export (*.tmp, .incoming-*) are cut the same way: a file is renamed into place only after
# its fsync, so nothing else there can be short. The model is harsher than a real cut for the
# fsynced outputs newer than the state (a real cut keeps them): the restart must not trust them,
# since the state does not name them. Prints what it cut.
power_cut() {
  python3 - "$1" "$2" "$3" <<'EOF'
import os, random, sys
spool, stick, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
rnd = random.Random(seed)
def cut(p):
    size = os.path.getsize(p)
    n = 0 if size == 0 or rnd.random() < 0.3 else rnd.randrange(size)
    os.truncate(p, n)
    print(f"  power cut: {p}: {size} -> {n} bytes")
if os.path.isdir(spool):
    for job in sorted(os.listdir(spool)):
        d = os.path.join(spool, job)
        state = os.path.join(d, "state.json")
        if not job.startswith("scan-") or not os.path.isfile(state):
            continue
        t = os.stat(state).st_mtime_ns
        for root, dirs, files in os.walk(d):
            for f in sorted(files):
                p = os.path.join(root, f)
                if p != state and os.lstat(p).st_mtime_ns > t:
                    cut(p)
if os.path.isdir(stick):
    for root, dirs, files in os.walk(stick):
        for f in sorted(files):
            if f.endswith(".tmp") or f.startswith(".incoming"):
                cut(os.path.join(root, f))
EOF
}

# kill_boothd_at LOG CONDITION [--after-ms N] -- BOOTHD ARGS...: runs boothd with its output in LOG
# and SIGKILLs it when CONDITION holds (tests/support/kill_when.py). Prints kill_when's line; the
# status is kill_when's: 0 killed, 2 boothd ended first, 3 CONDITION not reached in 300 s (1,200 s
# under a sanitizer: a ThreadSanitizer scan on a loaded 2-core machine took over 300 s to its
# fusion).
kill_boothd_at() {
  local timeout=300
  [[ -z ${BOOTH_SANITIZER:-} ]] || timeout=1200
  python3 "$booth_support_dir/kill_when.py" "$1" "$2" --timeout "$timeout" "${@:3}"
}
