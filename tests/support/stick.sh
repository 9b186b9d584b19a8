# SPDX-License-Identifier: Apache-2.0
# USB sticks for the shell tests (tests/cli/replay_fat.sh, tests/fault/stick.sh): FAT images made
# with mkfs.vfat and mounted through FUSE with fusefat, and the check of a booth library on one.
# Source it after tests/support/cli.sh. The caller's EXIT trap calls stick_unmount_all.

stick_mounts=()

# Exit 77 (skip) unless a usable /dev/fuse and root are here; the tools are declared packages
# (skip_missing_tool).
stick_require_fat() {
  local tool
  for tool in mkfs.vfat fsck.vfat fusefat fusermount python3; do
    command -v "$tool" >/dev/null || skip_missing_tool "$tool not installed (dosfstools, fusefat, python3)"
  done
  [[ -c /dev/fuse && -w /dev/fuse ]] || { echo "skip: no usable /dev/fuse"; exit 77; }
  [[ $(id -u) == 0 ]] || { echo "skip: fusefat mounts need root here"; exit 77; }
}

# stick_make IMAGE SIZE FAT-BITS LABEL: a fresh FAT image (SIZE as truncate takes it: 96M, 1536K).
stick_make() {
  rm -f "$1"
  truncate -s "$2" "$1"
  mkfs.vfat -F "$3" -n "$4" "$1" >/dev/null
}

# stick_mount IMAGE MOUNT-POINT [rw+|ro]: mounts through fusefat and waits until the kernel's mount
# table shows it (that is what boothd reads). Sets stick_pid to the fusefat process.
stick_mount() {
  local mode=${3:-rw+}
  mkdir -p "$2"
  if [[ $mode == ro ]]; then
    fusefat -o ro "$1" "$2" >/dev/null
  else
    fusefat -o "$mode" "$1" "$2" >/dev/null
  fi
  stick_mounts+=("$2")
  local _
  for _ in $(seq 50); do
    if grep -q " $2 " /proc/self/mountinfo; then
      stick_pid=$(pgrep -n -f "^fusefat .* $1 $2\$" || true)
      return 0
    fi
    sleep 0.1
  done
  fail "fusefat did not mount $1 at $2"
}

# stick_unmount MOUNT-POINT: unmounts (lazily if it is busy or its driver is gone).
stick_unmount() {
  fusermount -u "$1" 2>/dev/null || fusermount -u -z "$1" 2>/dev/null || umount -l "$1" 2>/dev/null || true
  local _
  for _ in $(seq 50); do
    grep -q " $1 " /proc/self/mountinfo || return 0
    sleep 0.1
  done
}

stick_unmount_all() {
  local m
  for m in "${stick_mounts[@]}"; do stick_unmount "$m"; done
}

# check_library STICK N: the library on the stick holds exactly N sets, each listed once in a whole
# index.json and complete against its manifest; no temporary file; no set folder with a manifest
# that does not verify (a file that looks whole but is not). N=0 also accepts no library at all.
check_library() {
  python3 - "$1/booth-avatars" "$2" <<'EOF' || fail "library check failed on $1"
import hashlib, json, os, sys
lib, want = sys.argv[1], int(sys.argv[2])
if want == 0 and not os.path.exists(os.path.join(lib, "index.json")):
    ids = []
else:
    index = json.load(open(os.path.join(lib, "index.json")))
    assert index["format"] == "booth-lod-library/1", index
    ids = [s["set_id"] for s in index["sets"]]
assert len(ids) == want and len(set(ids)) == want, ids
whole = []
for d in sorted(os.listdir(lib)) if os.path.isdir(lib) else []:
    p = os.path.join(lib, d)
    if not os.path.isdir(p) or not os.path.exists(os.path.join(p, "manifest.json")):
        continue
    m = json.load(open(os.path.join(p, "manifest.json")))
    for f in m["files"]:
        q = os.path.join(p, f["path"])
        assert hashlib.sha256(open(q, "rb").read()).hexdigest() == f["sha256"], q
    whole.append(d)
assert sorted(whole) == sorted(ids), ("whole sets", whole, "indexed", ids)
for root, dirs, files in os.walk(lib):
    for n in files + dirs:
        assert not n.endswith(".tmp") and not n.startswith(".incoming"), os.path.join(root, n)
EOF
}

# check_no_half_set STICK: whatever a cut export left is either whole or visibly unfinished: a set
# folder with a manifest verifies, index.json (if any) is JSON and lists only whole sets.
check_no_half_set() {
  python3 - "$1/booth-avatars" <<'EOF' || fail "a half-written set or index on $1"
import hashlib, json, os, sys
lib = sys.argv[1]
if not os.path.isdir(lib):
    sys.exit(0)
whole = set()
for d in os.listdir(lib):
    p = os.path.join(lib, d)
    if os.path.isdir(p) and os.path.exists(os.path.join(p, "manifest.json")):
        m = json.load(open(os.path.join(p, "manifest.json")))
        for f in m["files"]:
            q = os.path.join(p, f["path"])
            assert hashlib.sha256(open(q, "rb").read()).hexdigest() == f["sha256"], q
        whole.add(d)
if os.path.exists(os.path.join(lib, "index.json")):
    index = json.load(open(os.path.join(lib, "index.json")))
    for s in index["sets"]:
        assert s["set_id"] in whole, ("indexed but not whole", s["set_id"])
EOF
}
