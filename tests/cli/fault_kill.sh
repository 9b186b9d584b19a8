#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Fault matrix: boothd killed with SIGKILL at 20+ points spread over capture, every processing step
# and the export, each kill followed by a simulated power cut, then started again; at the end every
# job is either on the stick exactly once (index.json lists it once, its folder is whole and
# matches its manifest, the spool no longer holds it) or, for a capture cut short, kept in the
# spool and reported ("given up"), never lost and never half-exported.
#
# What the power cut models: the kill stops the process at once (its writes so far reached the
# page cache); a power cut at that moment also loses what was not yet fsynced. booth writes every
# output to a temporary, fsyncs it, renames it and fsyncs the folder, and state.json (fsynced the
# same way) is written last, after the step's outputs. So after each kill every file of a job
# folder newer than its state.json (the outputs of the step under way and the temporaries) and
# every temporary on the stick is cut to a random length, 0 included (tests/support/boothd.sh
# power_cut). That is harsher than a real cut for outputs that were fsynced but not yet named by
# the state: the restart must not trust what the state does not name. Not modelled: the loss of a
# rename whose folder was not yet fsynced, and a device that lies about its flushes.
#
# The stick is a folder here (tests/cli/replay_fat.sh kills at six points on a real FAT32 image).
# The kill points are log lines (and, in the export, files appearing in the set's folder on the
# stick), polled every 2 ms by tests/support/kill_when.py; the capture points use the live virtual
# Kinect (30 fps in real time), so that the kill lands inside a capture that lasts 3 s.
# Usage: fault_kill.sh BOOTH_BINARY DATA_DIR. Exit 0 = passed, 1 = failed, 77 = skipped.
# Every fifth point only unless BOOTH_REPEATS=full (dev full; repeats_sampled in
# tests/support/cli.sh), spread over capture, processing and export: the same code as them all,
# which is what a sanitizer checks, at 2 to 10 times the time; at least 4 of those 6 must land.
set -euo pipefail
booth=$1
data=$2
boothd="$(dirname "$booth")/boothd"
head_mesh="$data/igea-head.ply"
[[ -f $head_mesh ]] || { echo "skip: no $head_mesh"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here="$(dirname "${BASH_SOURCE[0]}")"
source "$here/../support/cli.sh"
source "$here/../support/boothd.sh"

# A quick scan: one turn in 90 frames at 320x240, a 2 mm volume, the head at 10k faces.
"$booth" synth "$head_mesh" "$tmp/rec.oni" --frames 90 --resolution 320x240 \
  --degrees-per-frame 4 --seed 1 --camera-config "$tmp/vk.cfg" >/dev/null
stick="$tmp/stick"
spool="$tmp/spool"
mkdir -p "$stick"
common=(--media "$stick" --spool "$spool" --set camera.width=320 --set camera.height=240
  --set recon.voxel_mm=2 --set pipeline.head_faces=10000 --set storage.min_spool_free_mb=1
  --set storage.obj=false)
replay=(--replay "$tmp/rec.oni")
live=(--set camera.backend=openni2 --set "camera.uri=booth-virtual-kinect:$tmp/vk.cfg"
  --set camera.capture_seconds=3)

# A "log:pipeline: ..." point kills on the line a step prints when its work is done, a millisecond
# or so before the step's state is saved: on an idle machine the kill often lands after the save
# (it still counts: the job is killed between steps). The resumed job then starts after that step
# and never prints its 'step "..." done', so the point after it also takes the resume's first line
# ('resumes after step "..."': the same moment, between two steps), and the start of the export
# is either "Processing --processed--> Exporting" or, resumed, "Idle --start--> Exporting". On 13
# December, without those alternatives, four points in two runs out of two missed this way and
# the export points after them found no job to export (18 of 25 landed).
# The points, in the order a job passes them (at most four in one step, counting a kill on the
# line that ends the step before it, which lands in this step's first start: a step started five
# times without finishing gives its job up, as a crash loop would). The LOD step has no
# 'step "masked" done' point: with it, "pipeline: masks" landing after the save (the step's first
# start), that point, the LOD set, the thumbnails and their line made five kills in one step, and
# the sixth start gave the job up (the full run of 24 December 2026, on a loaded machine).
# "live:" points capture from the live virtual Kinect; "+N" kills N ms after the condition. JOB
# stands for the job being resumed.
points=(
  'live:log:capturing from'
  'live:log:capturing from+300'
  'live:log:capturing from+700'
  'live:log:capturing from+1100'
  'live:log:capturing from+1500'
  'live:log:capturing from+2200'
  'log:capturing from'
  'log:Capturing --captured--> Processing'
  'log:reconstructing \((2[0-9]|3[0-9])%\)'
  'log:reconstructing \((4[0-9]|5[0-9])%\)'
  'log:pipeline: reconstructed'
  'log:step "reconstructed" done'
  'log:pipeline: cleaned'
  'log:step "cleaned" done|resumes after step "cleaned"'
  'log:holes? filled'
  'log:pipeline: fused'
  'log:step "fused" done|resumes after step "fused"'
  'log:pipeline: masks'
  'log:building the LOD set'
  'log:drawing thumbnails'
  'log:pipeline: thumbnails'
  'log:--(processed|start)--> Exporting'
  'files:STICK/booth-avatars/JOB/*:1'
  'files:STICK/booth-avatars/JOB/*:4'
  'files:STICK/booth-avatars/JOB/manifest.json:1'
  'log:exported to'
  'log:Exporting --exported--> Done'
)

# A run to its end (no kill), logged with the others.
run_boothd() {
  "$@" >"$tmp/log" 2>&1 || fail "'$*' exited $?: $(tail -5 "$tmp/log")"
  cat "$tmp/log" >>"$tmp/all.log"
}

need=20
if repeats_sampled fault_kill; then
  sampled=()
  for ((i = 0; i < ${#points[@]}; i += 5)); do sampled+=("${points[i]}"); done
  echo "fault_kill: ${#sampled[@]} of the ${#points[@]} points"
  points=("${sampled[@]}")
  need=4
fi
# The phase a point kills in: each must have a kill that landed (the count alone let every point
# of one phase miss).
phase_of() {
  case $1 in
    live:* | 'log:capturing from' | 'log:Capturing --captured--> Processing') echo capture ;;
    files:* | *Exporting* | 'log:exported to') echo export ;;
    *) echo processing ;;
  esac
}
declare -A phase_kills=([capture]=0 [processing]=0 [export]=0)
killed=0
missed=()
seed=1
for point in "${points[@]}"; do
  cond=$point
  args=("${replay[@]}")
  if [[ $cond == live:* ]]; then
    cond=${cond#live:}
    args=("${live[@]}")
  fi
  after=()
  if [[ $cond =~ ^(.*)\+([0-9]+)$ ]]; then
    cond=${BASH_REMATCH[1]}
    after=(--after-ms "${BASH_REMATCH[2]}")
  fi
  job=$(resumable_jobs "$spool" | head -1)
  if [[ -n $job && ($point == live:* || $point == 'log:capturing from') ]]; then
    # (a press while a resumed job is processed would cancel it: finish it first)
    run_boothd "$boothd" "${replay[@]}" --gpio-sim "" --set gpio.backend=sim --exit-when-idle "${common[@]}"
    job=""
  fi
  if [[ -z $job ]]; then
    press=(--gpio-sim "start@0.2s")
  else
    press=(--gpio-sim "" --set gpio.backend=sim)
  fi
  if [[ $cond == files:* ]]; then
    [[ -n $job ]] || { missed+=("$point (no job to export)"); continue; }
    cond=${cond//STICK/$stick}
    cond=${cond//JOB/$job}
  fi
  rc=0
  what=$(kill_boothd_at "$tmp/log" "$cond" "${after[@]}" -- "$boothd" "${args[@]}" "${press[@]}" \
    --exit-when-idle "${common[@]}") || rc=$?
  cat "$tmp/log" >>"$tmp/all.log"
  if [[ $rc == 0 ]]; then
    killed=$((killed + 1))
    phase=$(phase_of "$point")
    phase_kills[$phase]=$((phase_kills[$phase] + 1))
    echo "kill $killed: $point: $what"
    power_cut "$spool" "$stick" "$seed"
    seed=$((seed + 1))
  else
    missed+=("$point ($what)")
    echo "missed: $point: $what"
  fi
  # Between kills: every set index.json lists is whole.
  check_stick_consistent "$stick"
done

# Restart until nothing is left to resume (each restart goes on from the last finished step).
for _ in 1 2 3; do
  [[ -n $(resumable_jobs "$spool") ]] || break
  run_boothd "$boothd" "${replay[@]}" --gpio-sim "" --set gpio.backend=sim --exit-when-idle "${common[@]}"
done
[[ -z $(resumable_jobs "$spool") ]] || fail "jobs still unfinished: $(resumable_jobs "$spool")"

# Every job ever made (each run's log names a job when its capture begins) is on the stick
# exactly once, or kept in the spool as a cut capture; nothing else is on the stick or the spool.
created=$(sed -n 's/.*boothd: job \(scan-[0-9-]*\): capturing from.*/\1/p' "$tmp/all.log" | sort -u)
on_stick=$(find "$stick/booth-avatars" -mindepth 1 -maxdepth 1 -type d -name 'scan-*' | wc -l)
ids=$(check_library "$stick" "$on_stick")
kept=$(spool_jobs "$spool")
for j in $kept; do
  grep -qx "$j" <<<"$ids" && fail "job $j is on the stick and still in the spool"
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert s["failed"] and s["done"] == "none", s' \
    "$spool/$j/state.json" || fail "job $j kept in the spool but not as a cut capture: $(cat "$spool/$j/state.json")"
  grep -q "job $j: the capture was interrupted" "$tmp/all.log" || fail "cut capture $j not reported"
done
for j in $created; do
  grep -qx "$j" <<<"$ids" || grep -qx "$j" <<<"$kept" || fail "job $j was lost"
done
for j in $ids; do
  grep -qx "$j" <<<"$created" || fail "set $j on the stick is no job of this test"
done
[[ -z $(find "$spool" -path "$spool/quarantine" -prune -o -name '*.tmp' -print) ]] ||
  fail "temporaries left in the spool"
((killed >= need)) || fail "only $killed kills landed, $need needed (missed: ${missed[*]})"
for phase in capture processing export; do
  ((phase_kills[$phase] > 0)) || fail "no kill landed in the $phase (missed: ${missed[*]})"
done
echo "fault_kill: ok: $killed kills (capture ${phase_kills[capture]}, processing ${phase_kills[processing]}, export ${phase_kills[export]}; missed ${#missed[@]}: ${missed[*]:-none}); $(wc -w <<<"$created") jobs: $on_stick on the stick exactly once, $(wc -w <<<"$kept") cut captures kept and reported"
