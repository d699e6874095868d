#!/bin/sh
# Runs inside the VM of test/vm/run.sh (vcan0 up, multicast on lo): the SocketCAN reader on a
# real interface fed by cangen / cansend, then lslam live fed at the recorded pace by canplayer
# (CAN) and lcm-logplayer (LCM) from a converted drive. TAP-like lines.
#   vcan-test.sh BUILD WORK CAN_LOG LCM_LOG LIVE_CONF SECONDS
B=$1; W=$2; CANLOG=$3; LCMLOG=$4; CONF=$5; SECS=$6
"$B/test/vcan_check" vcan0 3 >"$W/check.out" &
sleep 0.5
cangen vcan0 -I 0B4 -L 8 -D i -g 2 -n 100
cangen vcan0 -I 025 -L 8 -D i -g 2 -n 60
cangen vcan0 -I 123 -L 8 -g 2 -n 40     # not the DBC's: the kernel filter keeps it out
wait
read -r _ frames _ wheel _ steer _ other _ stamped _ mono <"$W/check.out"
if [ "$frames" = 160 ] && [ "$wheel" = 100 ] && [ "$steer" = 60 ] && [ "$other" = 0 ] && [ "$stamped" = 160 ] && [ "$mono" = 1 ]; then
    echo "ok 1 - SocketCAN reader on real vcan0: 160 frames of the DBC's ids from cangen, kernel-filtered (40 others kept out), all with kernel receive stamps in order"
else
    echo "not ok 1 - SocketCAN reader on vcan0: $(cat "$W/check.out")"
fi
# live fed at the recorded pace
export LCM_DEFAULT_URL='udpm://239.255.76.67:7667?ttl=0'
lcm-logger -q -f -c 'LSLAM_.*' "$W/live.lcmlog" &
lg=$!
"$B/bin/lslam" live --config "$CONF" --duration "$SECS" >"$W/live.out" 2>&1 &
lv=$!
sleep 1
canplayer -I "$CANLOG" vcan0=can0 &
cp=$!
lcm-logplayer "$LCMLOG" &
lp=$!
wait $lv
echo $? >"$W/live.rc"
kill $cp $lp 2>/dev/null
sleep 0.3
kill -INT $lg; wait $lg
cat "$W/live.out"
