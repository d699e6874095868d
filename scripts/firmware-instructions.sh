#!/bin/sh
# Instructions per scan step on the emulated Cortex-M4F beside the host's: the test image
# (ports/cortex-m4/qemu, the firmware configuration) replays a drive under
# qemu-system-arm -icount shift=0 (one instruction = 1 ns of virtual time) and writes each scan
# step's SysTick ticks (40 instructions each; the image's calibration loop of 2e6 instructions
# checks the scale); the same program built for the host runs under callgrind, collected inside
# lslam_runner_next only (the runner and the core). The 6-DoF image (replay3) likewise, each step
# a control and its scan, collected inside lslam3_control and lslam3_observe[_points].
#   sh scripts/firmware-instructions.sh DRIVE
#   DRIVE: victoria-park, car-park or sim (planar); 3d-loop32, 3d-noloop or starry-night (6-DoF)
# Needs make arm-test, qemu-system-arm, valgrind, and the dataset for the real drives ($LSLAM_DATA).
set -e
B=$(cd "${BUILD:-build}" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
img=replay; bin=drive.bin; steps=steps.txt; fns=lslam_runner_next
case "$1" in
    sim) "$B/bin/lslam" sim --laps 1 --seed 3 --out "$T/sim" >/dev/null
         "$B/bin/lslam" convert --log "$T/sim" --can "$T/x.log" --lcm "$T/x.lcmlog" --events "$T/drive.bin" >/dev/null ;;
    victoria-park|car-park)
         "$B/bin/lslam" convert --dataset "$1" --can "$T/x.log" --lcm "$T/x.lcmlog" --events "$T/drive.bin" >/dev/null ;;
    3d-*) img=replay3; bin=drive3.bin; steps=steps3.txt; fns="lslam3_control lslam3_observe lslam3_observe_points"
         "$B/bin/lslam" sim --scenario "$1" --out "$T/sim" >/dev/null
         "$B/bin/lslam" convert --log "$T/sim" --events "$T/drive3.bin" >/dev/null ;;
    starry-night) img=replay3; bin=drive3.bin; steps=steps3.txt; fns="lslam3_control lslam3_observe lslam3_observe_points"
         "$B/bin/lslam" convert --dataset starry-night --events "$T/drive3.bin" >/dev/null ;;
    *) echo "usage: sh scripts/firmware-instructions.sh victoria-park|car-park|sim|3d-loop32|3d-noloop|starry-night" >&2
       exit 2 ;;
esac
(cd "$T" && qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -icount shift=0 \
    -semihosting-config enable=on,target=native -kernel "$B/arm/$img.elf" >"$T/arm.out" 2>&1)
sed -n 's/^# calibration: \([0-9]*\) ticks.*/\1/p' "$T/$steps" | awk '{ if ($1 != 50000) { print "calibration off: " $1 " ticks for 2e6 instructions"; exit 1 } }'
grep -v '^#' "$T/$steps" | awk '{ print $1 * 40 }' | sort -n >"$T/target"
toggles=""
for f in $fns; do toggles="$toggles --toggle-collect=$f"; done
(cd "$T" && valgrind --tool=callgrind $toggles --callgrind-out-file="$T/cg" \
    "$B/arm/$img-host" >"$T/host.out" 2>"$T/vg.err")
host=$(sed -n 's/^summary: //p' "$T/cg")
awk -v host="$host" -v drive="$1" '{ v[NR] = $1; s += $1 } END {
    printf "%s, firmware configuration: %d scan steps; Cortex-M4F (qemu -icount): median %d, p99 %d, max %d, mean %.0f instructions per step; host x86-64 (callgrind) mean %.0f (target / host %.2f)\n",
        drive, NR, v[int((NR + 1) / 2)], v[int(0.99 * (NR - 1)) + 1], v[NR], s / NR, host / NR, (s / NR) / (host / NR) }' "$T/target"
