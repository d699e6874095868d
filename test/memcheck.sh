#!/bin/sh
# valgrind memcheck over the tool's main paths: a dataset replayed through CAN + LCM, a dataset
# run, a simulated drive run; any invalid access, uninitialised use or definite leak fails.
BUILD=${BUILD:-build}
BIN=$BUILD/bin/lslam
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
if ! command -v valgrind >/dev/null; then
    echo "ok 1 - memcheck # SKIP no valgrind"
    exit 0
fi
mc() { # name command...
    name=$1; shift
    n=$((n + 1))
    if valgrind -q --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite,indirect "$@" >"$T/out" 2>&1; then
        echo "ok $n - memcheck: $name: no error, no leak"
    else
        echo "not ok $n - memcheck: $name"; grep -E "==[0-9]+==" "$T/out" | head -n 20
    fi
}
"$BIN" sim --laps 1 --seed 4 --out "$T/drive" >/dev/null
mc "lslam run on a simulated drive" "$BIN" run --particles 8 "$T/drive"
"$BIN" convert --log "$T/drive" --can "$T/d.log" --lcm "$T/d.lcmlog" >/dev/null
mc "lslam replay of it (CAN + LCM)" "$BIN" replay --can "$T/d.log" --lcm "$T/d.lcmlog" --config car-park --particles 8
if [ -d "${LSLAM_DATA:-data}/car_park" ]; then
    mc "lslam run --dataset car-park" "$BIN" run --dataset car-park --particles 8
    "$BIN" convert --dataset car-park --can "$T/c.log" --lcm "$T/c.lcmlog" >/dev/null
    mc "lslam replay of Car Park through CAN + LCM" "$BIN" replay --can "$T/c.log" --lcm "$T/c.lcmlog" --particles 8
else
    n=$((n + 1)); echo "ok $n - memcheck on Car Park # SKIP no data root at ${LSLAM_DATA:-data}"
fi
