#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# A job waiting for a stick that is in but refuses it: `boothd --exit-when-idle` (and so `booth
# replay`) ends with the stick's reason and exit 1, also after a long press took Error back to
# Idle (it waited there for ever: the stick was present, so the job still "waited for a stick").
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli.sh"

"$booth" synth "$head_mesh" "$tmp/rec.oni" --frames 90 --resolution 320x240 \
  --degrees-per-frame 4 --seed 1 >/dev/null
small=(--set camera.width=320 --set camera.height=240 --set recon.voxel_mm=2
  --set pipeline.head_faces=10000 --set storage.min_spool_free_mb=1 --set storage.obj=false)

# 1. No stick: the scan is processed and waits in the spool ("plug in a USB stick").
log=$(expect_exit 1 timeout 300 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "start@0.5s" \
  --media "$tmp/stick" --spool "$tmp/spool" --exit-when-idle "${small[@]}")
grep -q "plug in a USB stick to take it home" <<<"$log" || fail "1: no 'plug in a stick': $log"

# 2. A stick whose library folder is a file: the export is refused; a long press at 2 s ejects and
# goes to Idle; boothd ends there with the stick's reason instead of waiting.
mkdir "$tmp/stick"
echo "not a folder" >"$tmp/stick/booth-avatars"
log=$(expect_exit 1 timeout 120 "$boothd" --replay "$tmp/rec.oni" --gpio-sim "long@2s" \
  --media "$tmp/stick" --spool "$tmp/spool" --exit-when-idle "${small[@]}")
grep -q "boothd: Error --long-press--> Idle" <<<"$log" || fail "2: no long press to Idle: $log"
grep -q "stopped with 1 job(s) not exported: the stick refused them: " <<<"$log" ||
  fail "2: no reason at the end: $log"
[[ $(cat "$tmp/stick/booth-avatars") == "not a folder" ]] || fail "2: the stick's file changed"
[[ -n $(ls "$tmp/spool/jobs" 2>/dev/null || ls "$tmp/spool") ]] || fail "2: the job left the spool"
echo "fault_stick_refused: boothd ended with the stick's reason"
