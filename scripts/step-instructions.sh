#!/bin/sh
# Instructions of every scan step (the odometry samples since the last scan + the scan, through
# the runner and the filter: callgrind, collected only there by lslam run's client requests, one
# dump per scan), and their median, p99, max and mean. Repeatable whatever the machine's load.
#   sh scripts/step-instructions.sh ARGS...      (ARGS: what 'lslam run' takes, e.g.
#                                                  --dataset victoria-park --particles 40)
# STEPS_OUT=FILE also writes each step's count with what the step did (observations, resampled,
# matched, new, re-entered, frozen summed over the particles).
set -e
B=${BIN:-build/bin/lslam}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
command -v valgrind >/dev/null || { echo "step-instructions: valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
rc=0
LSLAM_STEP_DUMPS=1 LSLAM_STEP_INFO="$T/info" valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$T/cg" "$B" run "$@" \
    >/dev/null 2>"$T/vg.err" || rc=$?
if [ "$rc" -ne 0 ]; then
    echo "step-instructions: '$B run $*' failed (exit $rc):" >&2
    grep -v '^==[0-9]*==' "$T/vg.err" >&2
    exit 1
fi
# the dumps in scan order (cg.1, cg.2, ...), each beside what its step did
n=$(ls "$T" | grep -c '^cg\.[0-9]' || true)
if [ "$n" -eq 0 ]; then
    echo "step-instructions: '$B run $*' dumped no scan step (the planar runs through the runner dump their steps: lslam run LOG | --dataset NAME; for a 6-DoF run count the whole process: valgrind --tool=callgrind $B run ...)" >&2
    exit 1
fi
i=1
while [ "$i" -le "$n" ]; do sed -n 's/^summary: //p' "$T/cg.$i"; i=$((i + 1)); done >"$T/counts"
paste -d ' ' "$T/counts" "$T/info" >"$T/bystep"
# STEPS_OUT: one line per scan step, in order: instructions n_obs resampled matched new reentered frozen
[ -n "${STEPS_OUT:-}" ] && cp "$T/bystep" "$STEPS_OUT"
sort -n "$T/counts" >"$T/steps"
awk '{ v[NR] = $1; sum += $1 } END {
    if (NR == 0) { print "no steps"; exit 1 }
    med = v[int((NR + 1) / 2)]; p99 = v[int(0.99 * (NR - 1)) + 1]; mx = v[NR]
    printf "%d scan steps: instructions median %d, p99 %d, max %d (max / median %.2f), mean %.0f\n", NR, med, p99, mx, mx / med, sum / NR }' "$T/steps"
