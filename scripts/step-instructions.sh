#!/bin/sh
# Instructions of every scan step (the odometry samples since the last scan + the scan, through
# the runner and the filter: callgrind, collected only there by lslam run's client requests, one
# dump per scan), and their median, p99 and max. Repeatable whatever the machine's load.
#   sh scripts/step-instructions.sh ARGS...      (ARGS: what 'lslam run' takes, e.g.
#                                                  --dataset victoria-park --particles 40)
set -e
B=${BIN:-build/bin/lslam}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
LSLAM_STEP_DUMPS=1 valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$T/cg" "$B" run "$@" \
    >/dev/null 2>"$T/vg.err" || true
for f in "$T"/cg.*; do sed -n 's/^summary: //p' "$f"; done | sort -n >"$T/steps"
[ -n "${STEPS_OUT:-}" ] && cp "$T/steps" "$STEPS_OUT"
awk '{ v[NR] = $1 } END {
    if (NR == 0) { print "no steps"; exit 1 }
    med = v[int((NR + 1) / 2)]; p99 = v[int(0.99 * (NR - 1)) + 1]; mx = v[NR]
    printf "%d scan steps: instructions median %d, p99 %d, max %d (max / median %.2f)\n", NR, med, p99, mx, mx / med }' "$T/steps"
