#!/bin/sh
# The firmware image runs: the test image (ports/cortex-m4/qemu) on an emulated Cortex-M4F with FPU
# (qemu-system-arm -machine mps2-an386, semihosting) replays recorded drives through the firmware's
# path (the runner, the core, the firmware configuration) and prints its estimate after every
# scan; the same program built for the host with the same capacities prints its own; they must
# agree within the tolerance below. Both are float: the target contracts a*b+c into fused
# multiply-adds and has newlib's libm, the host neither, so they differ by an ulp here and there;
# 1e-4 m and 1e-5 rad bound what those differences add up to over a drive while the two runs take
# the same discrete decisions (association, resampling draws). TAP-like output.
BUILD=${BUILD:-build}
B=$(cd "$BUILD" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
if ! command -v qemu-system-arm >/dev/null || [ ! -f "$B/arm/replay.elf" ]; then
    echo "ok 1 - firmware image on an emulated Cortex-M4F # SKIP no qemu-system-arm or no image (make arm-test)"
    exit 0
fi
n=0
# run DRIVE.bin on the target and the host, compare the first MAX scans (0: all)
compare() { # name events max
    name=$1
    cp "$2" "$T/drive.bin"
    (cd "$T" && timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
        -semihosting-config enable=on,target=native -kernel "$B/arm/replay.elf" >"$T/arm.out" 2>&1)
    arc=$?
    (cd "$T" && "$B/arm/replay-host" >"$T/host.out" 2>&1)
    hrc=$?
    n=$((n + 1))
    res=$(paste "$T/arm.out" "$T/host.out" | awk -v max="$3" 'NF == 10 && (max == 0 || k < max) {
        dx = $2 - $7; dy = $3 - $8; dp = $4 - $9; if (dp < 0) dp = -dp; d = sqrt(dx * dx + dy * dy)
        if (d > m) m = d; if (dp > mp) mp = dp; if ($5 != $10) nl++; k++ }
        END { printf "%d %.3g %.3g %d", k, m, mp, nl }')
    set -- $res
    if [ "$arc" = 0 ] && [ "$hrc" = 0 ] && [ "$1" -gt 0 ] && awk -v m="$2" -v p="$3" 'BEGIN { exit !(m <= 1e-4 && p <= 1e-5) }' && [ "$4" = 0 ]; then
        echo "ok $n - $name: the emulated Cortex-M4F and the host agree over $1 scans (max |dpos| $2 m, |dphi| $3 rad, same landmark counts)"
    else
        echo "not ok $n - $name: target status $arc, host $hrc; over $1 scans max |dpos| $2 m, |dphi| $3 rad, $4 scans with other landmark counts"
        tail -n 3 "$T/arm.out"
    fi
}
"$B/bin/lslam" sim --laps 1 --seed 3 --out "$T/sim" >/dev/null
"$B/bin/lslam" convert --log "$T/sim" --can "$T/s.log" --lcm "$T/s.lcmlog" --events "$T/sim.bin" >/dev/null
# the simulated drive: the first 200 scans (where, on this seed, an ulp later flips a resampling draw)
compare "simulated drive (first 200 scans)" "$T/sim.bin" 200
if [ -d "${LSLAM_DATA:-data}/car_park" ]; then
    "$B/bin/lslam" convert --dataset car-park --can "$T/c.log" --lcm "$T/c.lcmlog" --events "$T/cp.bin" >/dev/null
    compare "Car Park, the whole run" "$T/cp.bin" 0
else
    n=$((n + 1)); echo "ok $n - Car Park on the emulated target # SKIP no data root at ${LSLAM_DATA:-data}"
fi
