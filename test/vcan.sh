#!/bin/sh
# Real SocketCAN: the host's kernel may have none, so a small VM with Debian's kernel (vcan, can,
# can-raw) runs test/vm/vcan-test.sh - the reader on vcan0 fed by cangen, and lslam live fed at the
# recorded pace by canplayer and lcm-logplayer. Where no VM can boot, says it is skipped and why.
# The live run's figures (step time, margin, latency, overruns) are printed. TAP-like output.
BUILD=${BUILD:-build}
B=$(cd "$BUILD" && pwd)
W=$B/vmshare
rm -rf "$W"
mkdir -p "$W"
SECS=${LSLAM_VCAN_SECONDS:-30}
if [ -d "${LSLAM_DATA:-data}/victoria_park" ]; then
    "$B/bin/lslam" convert --dataset victoria-park --duration "$SECS" --can "$W/d.log" --lcm "$W/d.lcmlog" >"$W/conv.out" 2>&1
    src="the first $SECS s of Victoria Park"
else
    "$B/bin/lslam" sim --laps 1 --out "$W/drive" >/dev/null && "$B/bin/lslam" convert --can "$W/d.log" --lcm "$W/d.lcmlog" "$W/drive" >"$W/conv.out" 2>&1
    src="a simulated drive"
fi
start=$(sed -n 's/.*start pose \([^ ]*\) are in the LCM log.*/\1/p' "$W/conv.out")
x=${start%%,*}; rest=${start#*,}; y=${rest%%,*}; phi=${rest#*,}
sed -e 's/^can_interface = .*/can_interface = vcan0/' -e "s/^start_x_m = .*/start_x_m = $x/" \
    -e "s/^start_y_m = .*/start_y_m = $y/" \
    -e "s/^start_heading_deg = .*/start_heading_deg = $(awk -v p="$phi" 'BEGIN { printf "%.12g", p * 180 / 3.14159265358979 }')/" \
    data/live.conf >"$W/live.conf"
sh test/vm/run.sh "$W" "$(pwd)/test/vm/vcan-test.sh" "$B" "$W" "$W/d.log" "$W/d.lcmlog" "$W/live.conf" "$((SECS + 2))" >"$W/out.txt" 2>&1
rc=$?
if [ $rc = 77 ]; then
    echo "ok 1 - real vcan in a VM # SKIP $(head -n 1 "$W/out.txt")"
    exit 0
fi
grep -E '^(not )?ok ' "$W/out.txt"
lrc=$(cat "$W/live.rc" 2>/dev/null)
scans=$(sed -n 's/.* \([0-9]*\) scans; published.*/\1/p' "$W/out.txt")
odo=$(sed -n 's/.*s; \([0-9]*\) odometry samples.*/\1/p' "$W/out.txt")
over=$(sed -n 's/.*; \([0-9]*\) overruns.*/\1/p' "$W/out.txt")
if [ "$lrc" = 0 ] && [ "${scans:-0}" -gt 0 ] && [ "${odo:-0}" -gt 0 ] && [ "$over" = 0 ]; then
    echo "ok 2 - live on vcan0 fed by canplayer + lcm-logplayer at the recorded pace ($src): $odo odometry samples, $scans scans, no overrun"
else
    echo "not ok 2 - live on vcan0: status '$lrc', $odo odometry samples, $scans scans, overruns '$over'"
fi
grep -E '^live:|^  (step|latency|CAN)' "$W/out.txt" | sed 's/^/# /'
# what live published, recorded inside the VM, drawn by the viewer: a path that moves
PY=$B/venv/bin/python
if [ ! -x "$PY" ] || ! "$PY" -c 'import lcm, matplotlib' 2>/dev/null; then
    echo "ok 3 - the viewer on live's output # SKIP no lcm / matplotlib in $B/venv (make venv)"
elif [ -s "$W/live.lcmlog" ] && LSLAM_LCMGEN_PY="$B/lcmgen-py" "$PY" tools/viewer/lslam_view.py \
    --log "$W/live.lcmlog" --out "$B/vcan-live-view.png" >"$W/view.out" 2>&1; then
    echo "ok 3 - the viewer draws live's output: $(cat "$W/view.out") -> $B/vcan-live-view.png"
else
    echo "not ok 3 - the viewer on live's output: $(cat "$W/view.out" 2>/dev/null)"
fi
