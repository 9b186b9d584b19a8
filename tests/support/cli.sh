# SPDX-License-Identifier: Apache-2.0
# Shared by the command-line tests (tests/cli/*.sh): source it after `set -euo pipefail`.

# The tests' library and manifest checks are Python `assert`s: PYTHONOPTIMIZE (or -O) would make
# them pass unchecked, so it never reaches the Python these tests run.
unset PYTHONOPTIMIZE

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# Runs a command that must exit with code $1; prints its output (stdout and stderr).
expect_exit() {
  local code=$1
  shift
  local out rc
  set +e
  out=$("$@" 2>&1)
  rc=$?
  set -e
  [[ $rc == "$code" ]] || fail "'$*' exited $rc, expected $code: $out"
  printf '%s\n' "$out"
}

# The fault matrix's long repeats (fault.stick's pulls, cli.fault_kill's and cli.replay_fat's kill
# points: the same code again and again) run whole only when BOOTH_REPEATS=full, which
# `firmware/scripts/dev full` sets, and never under a sanitizer (BOOTH_SANITIZER, set by
# firmware/scripts/sanitize); otherwise, in `dev test` and CI, a sample spread over the phases
# (docs/ci.md). Returns 0 when the caller should run its sample, after saying so and why.
repeats_sampled() {
  local what=$1
  if [[ -n ${BOOTH_SANITIZER:-} ]]; then
    echo "$what: a sample of the repeats, under $BOOTH_SANITIZER"
  elif [[ ${BOOTH_REPEATS:-sample} != full ]]; then
    echo "$what: a sample of the repeats (BOOTH_REPEATS=full runs them all, as dev full does)"
  else
    return 1
  fi
}

# A declared tool (firmware/scripts/debian-packages.txt, the validator from `dev deps`) is missing:
# a skip (exit 77, ctest's skip code) for a hand-run ctest, a failure under BOOTH_REQUIRE_TOOLS=1,
# which `firmware/scripts/dev test` (and so CI) sets, so that its run checks what CI checks.
skip_missing_tool() {
  if [[ ${BOOTH_REQUIRE_TOOLS:-} == 1 ]]; then
    fail "$* (declared in firmware/scripts/debian-packages.txt: run firmware/scripts/dev deps)"
  fi
  echo "SKIP: $*" >&2
  exit 77
}

# The Khronos glTF-Validator (tests/support/gltf_validate.js, from $npm_dir) over FILES, which
# must number COUNT, each with 0 errors. Without node or the validator: skip_missing_tool (call it
# last).
gltf_validate_or_skip() {
  local npm_dir=$1 count=$2 rc
  shift 2
  command -v node > /dev/null ||
    skip_missing_tool "node is not installed: the glTF-Validator check did not run"
  local report
  report=$(mktemp)
  set +e
  node "$(dirname "${BASH_SOURCE[0]}")/gltf_validate.js" "$npm_dir" "$@" > "$report" 2>&1
  rc=$?
  set -e
  cat "$report"
  if [ "$rc" -eq 77 ]; then
    rm -f "$report"
    skip_missing_tool "the glTF-Validator is not installed: its check did not run"
  fi
  local valid
  valid=$(grep -c ': 0 errors, ' "$report" || true)
  rm -f "$report"
  [ "$rc" -eq 0 ] || fail "the glTF-Validator found errors"
  [ "$valid" -eq "$count" ] || fail "$valid of $count files validated"
}

# three.js (tests/support/three_play.mjs, from $npm_dir) loads FILES as SkinnedMeshes of BONES
# bones with the clips CLIPS (comma-separated) and plays the walk. Without node or three:
# skip_missing_tool (call it last).
three_play_or_skip() {
  local npm_dir=$1 bones=$2 clips=$3 rc
  shift 3
  command -v node > /dev/null ||
    skip_missing_tool "node is not installed: the three.js check did not run"
  set +e
  node "$(dirname "${BASH_SOURCE[0]}")/three_play.mjs" "$npm_dir" "$bones" "$clips" "$@"
  rc=$?
  set -e
  [ "$rc" -ne 77 ] || skip_missing_tool "three.js is not installed: its check did not run"
  [ "$rc" -eq 0 ] || fail "three.js did not play every file"
}
