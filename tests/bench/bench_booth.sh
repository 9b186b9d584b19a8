#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The appliance's benchmark (issue 5's targets), a program that prints a table, not a timed test:
#   - from the end of a 12-second capture (360 frames) to a verified LOD set on the stick: <= 20 s
#   - boothd's peak resident memory with the default budget: <= 256 MiB
#   - boothd idle: under 1% of a core
# Each scan is the bundled head turning on the virtual Kinect, through boothd with a simulated
# press. --source live (the default) is the booth as it runs: the virtual Kinect as the live
# OpenNI2 camera, 30 frames a second for camera.capture_seconds = 12, recorded into the spool while
# the reconstruction runs beside the capture (firmware/src/daemon/live_recon.hpp). --source replay
# replays the same turn from a recording (booth synth) as fast as it reads, so that all of the
# reconstruction comes after the capture. Times are medians over --runs runs; the CPU time of
# boothd from the capture's end is printed beside them, since the machine is shared.
# The head is painted (booth paint) and seen by the virtual Kinect's colour camera too, so that
# the colour's cost is in the figures, as the booth runs; --colour off measures the grey head.
# Usage: bench_booth.sh BUILD_DIR [--runs N] [--resolution 640x480|320x240] [--idle-seconds S]
#                      [--source live|replay] [--colour on|off] [--set KEY=VALUE ...]
# --set passes settings to every boothd run (for example --set pipeline.body=makehuman against the
# rigged default, to see what the rig adds).
set -euo pipefail
build=${1:?usage: bench_booth.sh BUILD_DIR [--runs N] [--resolution WxH] [--idle-seconds S]}
shift
runs=3
resolution=640x480
idle_s=20
source=live
colour=on
settings=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --set) settings+=(--set "$2"); shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --resolution) resolution=$2; shift 2 ;;
    --idle-seconds) idle_s=$2; shift 2 ;;
    --source) source=$2; shift 2 ;;
    --colour) colour=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
booth="$build/firmware/booth"
boothd="$build/firmware/boothd"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
w=${resolution%x*}
h=${resolution#*x}

head_mesh="$root/tests/data/igea-head.ply"
if [[ $colour == on ]]; then
  "$booth" paint "$head_mesh" "$tmp/painted.ply" >/dev/null
  head_mesh="$tmp/painted.ply"
fi
echo "$source: 360 frames at $resolution (12 s at 30 fps, 1 degree a frame), colour $colour" >&2
"$booth" synth "$head_mesh" "$tmp/scan.oni" --resolution "$resolution" \
  --frames 360 --seed 1 --camera-config "$tmp/vk.cfg" >/dev/null
case $source in
  live) camera=(--set camera.backend=openni2 --set "camera.uri=booth-virtual-kinect:$tmp/vk.cfg"
    --set camera.capture_seconds=12) ;;
  replay) camera=(--replay "$tmp/scan.oni") ;;
  *) echo "--source is live or replay, not $source" >&2; exit 2 ;;
esac

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

for i in $(seq "$runs"); do
  rm -rf "$tmp/spool" "$tmp/stick"
  mkdir -p "$tmp/stick"
  /usr/bin/time -f "%M" -o "$tmp/rss.$i" "$boothd" "${camera[@]}" --gpio-sim "start@0.5s" \
    --media "$tmp/stick" --spool "$tmp/spool" --exit-when-idle --summary \
    --set camera.width="$w" --set camera.height="$h" "${settings[@]}" >"$tmp/out.$i" 2>"$tmp/log.$i" || {
    echo "run $i failed:" >&2
    tail -5 "$tmp/log.$i" >&2
    exit 1
  }
  sed -n 's/.*capture end -> set built \([0-9.]*\) s, -> verified on the stick \([0-9.]*\) s.*/\1 \2/p' \
    "$tmp/out.$i" >"$tmp/t.$i"
  sed -n 's/.*capture end -> verified: \([0-9.]*\) s of CPU.*/\1/p' "$tmp/out.$i" >"$tmp/cpu.$i"
  sed -n 's/.*reconstruction: \([0-9]*\) frames integrated during the capture.*/\1/p' \
    "$tmp/log.$i" >"$tmp/live.$i"
  [[ -s $tmp/live.$i ]] || echo 0 >"$tmp/live.$i"
  # The avatar's skin (a rigged body only): its own time, inside the fused step.
  sed -n 's/.*pipeline: rig: .* (\([0-9.]*\) ms)$/\1/p' "$tmp/log.$i" >"$tmp/skin.$i"
  [[ -s $tmp/skin.$i ]] || echo 0 >"$tmp/skin.$i"
  # Per-step times from the log's timestamps: the step's "done" line minus the previous one.
  python3 - "$tmp/log.$i" >"$tmp/steps.$i" <<'EOF'
import re, sys, datetime
t = []
for line in open(sys.argv[1]):
    m = re.match(r"\[(\S+ \S+)\].*(Capturing --captured--> Processing|step \"(\w+)\" done|exported to)", line)
    if m:
        when = datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S.%f")
        name = m.group(3) or ("export" if "exported" in m.group(2) else "capture end")
        t.append((name, when))
for (a, ta), (b, tb) in zip(t, t[1:]):
    print(b, (tb - ta).total_seconds())
EOF
done

built=$(for i in $(seq "$runs"); do cut -d' ' -f1 "$tmp/t.$i"; done | median)
verified=$(for i in $(seq "$runs"); do cut -d' ' -f2 "$tmp/t.$i"; done | median)
rss_kb=$(cat "$tmp"/rss.* | median)
cpu=$(cat "$tmp"/cpu.* | median)
live=$(cat "$tmp"/live.* | median)
skin_ms=$(cat "$tmp"/skin.* | median)
load=$(cut -d' ' -f1-3 /proc/loadavg)

# Idle: boothd started with nothing to do, CPU time over idle_s seconds of wall time.
rm -rf "$tmp/spool"
"$boothd" --set gpio.backend=sim --media "$tmp/stick" --spool "$tmp/spool" >/dev/null 2>&1 &
pid=$!
sleep 3  # past start-up (EGL, the spool scan)
ticks() { awk '{print $14 + $15}' "/proc/$pid/stat"; }
t0=$(ticks)
sleep "$idle_s"
t1=$(ticks)
kill "$pid"
wait "$pid" 2>/dev/null || true
hz=$(getconf CLK_TCK)
idle_pct=$(awk -v a="$t0" -v b="$t1" -v hz="$hz" -v s="$idle_s" 'BEGIN {printf "%.2f", 100 * (b - a) / hz / s}')

echo
echo "| step (median of $runs, $resolution, $source${settings[*]:+, ${settings[*]}}) | seconds |"
echo "|---|---|"
for step in reconstructed cleaned fused masked built export; do
  v=$(for i in $(seq "$runs"); do awk -v s="$step" '$1 == s {print $2}' "$tmp/steps.$i"; done | median)
  echo "| $step | $v |"
done
echo "| of fused: the avatar's skin (0: a static body) | $(awk -v v="$skin_ms" 'BEGIN {printf "%.2f", v / 1000}') |"
echo
echo "load average at the end: $load on $(nproc) cores (wall times stretch with it; the CPU time does not)"
echo
echo "| measure | value | target | met |"
echo "|---|---|---|---|"
awk -v v="$verified" 'BEGIN {printf "| capture end -> verified LOD set on the stick | %.1f s | <= 20 s | %s |\n", v, (v <= 20 ? "yes" : "no")}'
awk -v v="$built" 'BEGIN {printf "| capture end -> LOD set built (thumbnails included) | %.1f s | | |\n", v}'
awk -v v="$cpu" 'BEGIN {printf "| capture end -> verified, CPU time of boothd (all threads) | %.1f s | | |\n", v}'
echo "| frames reconstructed during the capture (of 360) | $live | | |"
awk -v v="$rss_kb" 'BEGIN {printf "| boothd peak resident memory | %.0f MiB | <= 256 MiB | %s |\n", v / 1024, (v / 1024 <= 256 ? "yes" : "no")}'
awk -v v="$idle_pct" 'BEGIN {printf "| boothd idle CPU | %.2f %% of a core | < 1 %% | %s |\n", v, (v < 1 ? "yes" : "no")}'
