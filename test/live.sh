#!/bin/sh
# lslam live end to end, with the real components the host has: the sensor channels of a converted drive played by
# lcm-logplayer over UDP multicast inside a private network namespace this test makes (TTL 0: no
# packet leaves it), lcm-logger recording what live publishes, SIGTERM stopping it. (The host has
# no SocketCAN: the CAN path is tested through socketpair in test_socketcan; this run is the
# laser's.) TAP-like output.
BUILD=${BUILD:-build}
BIN=${LSLAM_BIN:-$BUILD/bin/lslam}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $*"; }
nok() { n=$((n + 1)); echo "not ok $n - $*"; }
if ! unshare -n true 2>/dev/null || ! command -v ip >/dev/null || ! command -v lcm-logplayer >/dev/null; then
    echo "ok 1 - live over LCM # SKIP no network namespace (unshare -n), ip or lcm-logplayer here"
    exit 0
fi
"$BIN" sim --laps 1 --seed 2 --out "$T/drive" >/dev/null
"$BIN" convert --can "$T/d.log" --lcm "$T/d.lcmlog" "$T/drive" >/dev/null
sed -e 's/^can_interface = .*/can_interface =/' -e 's/^scan_period_ms = .*/scan_period_ms = 20/' \
    -e 's/^map_every = .*/map_every = 5/' data/live.conf >"$T/live.conf"
URL='udpm://239.255.76.67:7667?ttl=0'
# play LOG's channels PLAY into `live --config CONF` in a private network namespace, lcm-logger
# recording RECORD into REC: live's output in OUT, its exit status in OUT.rc
play_into_live() { # CONF LOG PLAY RECORD REC OUT
    unshare -n sh -c "
        ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
        export LCM_DEFAULT_URL='$URL'
        lcm-logger -q -f -c '$4' '$5' & lg=\$!
        sleep 0.5
        '$BIN' live --config '$1' >'$6' 2>&1 & lv=\$!
        sleep 1
        lcm-logplayer -s 10 -e '$3' '$2'
        sleep 1
        kill -TERM \$lv; wait \$lv; echo \$? >'$6.rc'
        sleep 0.3; kill -INT \$lg; wait \$lg
    "
}
play_into_live "$T/live.conf" "$T/d.lcmlog" 'LIDAR|FEATURES' 'LSLAM_.*' "$T/out.lcmlog" "$T/live.out" >"$T/ns.out" 2>&1
rc=$(cat "$T/live.out.rc" 2>/dev/null)
scans=$(sed -n 's/.* \([0-9]*\) scans; published.*/\1/p' "$T/live.out")
poses=$(sed -n 's/.*published \([0-9]*\) poses.*/\1/p' "$T/live.out")
want=$(grep -c '^O' "$T/drive/log.txt")
if [ "$rc" = 0 ] && [ -n "$scans" ] && [ "$scans" -ge $((want * 9 / 10)) ] && [ "$poses" = "$scans" ]; then
    ok "live stopped by SIGTERM (status 0): $scans of $want scans over UDP multicast, $poses poses published"
else
    nok "live: status '$rc', scans '$scans' of $want, poses '$poses'"; cat "$T/live.out" "$T/ns.out"
fi
grep -q " 0 malformed" "$T/live.out" && grep -q "0 late, 0 duplicates, 0 full" "$T/live.out" \
    && ok "live: no malformed packet, no late, duplicate or refused sample" || { nok "live counters"; cat "$T/live.out"; }
# no CAN here: scans and no odometry, said once (the filter sees the vehicle stand still)
[ "$(grep -c 'scans and no odometry sample yet (no CAN interface configured)' "$T/live.out")" = 1 ] \
    && ok "live says once that scans come and no odometry does" || { nok "live without odometry"; cat "$T/live.out"; }
if "$BUILD/test/lcmlog_count" "$T/out.lcmlog" >"$T/count.out"; then
    p=$(sed -n 's/^LSLAM_POSE //p' "$T/count.out"); s=$(sed -n 's/^LSLAM_STATUS //p' "$T/count.out")
    m=$(sed -n 's/^LSLAM_MAP //p' "$T/count.out")
    d=$(sed -n 's/^LSLAM_DRIVE //p' "$T/count.out")
    if [ -n "$p" ] && [ "$p" -ge $((poses * 9 / 10)) ] && [ "${s:-0}" -gt 0 ] && [ "${m:-0}" -gt 0 ] && [ "${d:-0}" -ge "$m" ]; then
        ok "lcm-logger recorded what live published: $p poses, ${m} maps, ${s} status messages, $d drive settings, all decoding"
    else
        nok "lcm-logger recorded: $(tr '\n' ' ' <"$T/count.out")"
    fi
else
    nok "what lcm-logger recorded does not decode: $(tr '\n' ' ' <"$T/count.out")"
fi
# the viewer draws what lcm-logger recorded: the path in its colour, the landmarks' ellipses in
# theirs, the counters; the picture is checked pixel by pixel
PY=$BUILD/venv/bin/python
if [ -x "$PY" ] && "$PY" -c 'import lcm, matplotlib' 2>/dev/null; then
    if BUILD="$BUILD" sh scripts/view.sh --log "$T/out.lcmlog" --out "$T/view.png" >"$T/view.out" 2>&1 \
        && "$PY" - "$T/view.png" >"$T/pix.out" 2>&1 <<'PYEOF'
import sys
import matplotlib.image as im
a = im.imread(sys.argv[1])
def count(rgb):
    r, g, b = [c / 255.0 for c in rgb]
    return int((abs(a[:, :, 0] - r) < 0.06).__and__(abs(a[:, :, 1] - g) < 0.06).__and__(abs(a[:, :, 2] - b) < 0.06).sum())
blue, red = count((31, 119, 180)), count((214, 39, 40))
print("path pixels %d, landmark pixels %d, size %dx%d" % (blue, red, a.shape[1], a.shape[0]))
sys.exit(0 if blue > 100 and red > 200 else 1)
PYEOF
    then
        ok "the viewer draws the recorded drive: $(cat "$T/view.out" | tr '\n' ' ') - $(cat "$T/pix.out")"
    else
        nok "the viewer: $(cat "$T/view.out" "$T/pix.out" | tr '\n' ' ')"
    fi
else
    n=$((n + 1)); echo "ok $n - viewer # SKIP no lcm / matplotlib in $BUILD/venv (make venv)"
fi
# the drive settings live published are what replay reads from a recording (this one has no laser:
# the replay says which settings it took, then that there is no scan)
out=$("$BIN" replay --can "$T/d.log" --lcm "$T/out.lcmlog" 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "config: the log's own (drive_t from $T/live.conf)" \
    && printf '%s' "$out" | grep -q "max_updates 10, channels LIDAR (laser), FEATURES (features)" \
    && printf '%s' "$out" | grep -q "no laser scan on channel LIDAR" \
    && ok "replay reads the drive settings live published" || nok "replay of live's recording: $r $out"
# the 6-DoF process (dof = 6): a simulated 6-DoF drive converted to LCM, its controls3_t and
# features3d_t played by lcm-logplayer into live; lcm-logger records the sensors and what live
# publishes. Live's filter ends where the direct run does, and the recording (live's drive_t
# first) replays to live's own trajectory bit for bit
"$BIN" sim --scenario 3d-loop32 --seed 2 --out "$T/loop3" >/dev/null
"$BIN" convert "$T/loop3" --lcm "$T/loop3.lcmlog" >/dev/null
# the bounded work per step (max_updates 8) in both: live's file and the direct run's option
sed 's/^max_updates = .*/max_updates = 8/' data/live3.conf >"$T/live3.conf"
"$BIN" replay --lcm "$T/loop3.lcmlog" --max-updates 8 --trajectory "$T/direct3.tum" >"$T/direct3.out" 2>&1
play_into_live "$T/live3.conf" "$T/loop3.lcmlog" 'CONTROLS3|FEATURES3D|POINTS3D' 'LSLAM_.*|CONTROLS3|FEATURES3D|POINTS3D' \
    "$T/out3.lcmlog" "$T/live3.out" >"$T/ns3.out" 2>&1
rc=$(cat "$T/live3.out.rc" 2>/dev/null)
fin=$(sed -n 's/^  final position \([-0-9. ]*\);.*/\1/p' "$T/live3.out")
want=$(sed -n 's/.*final position \([-0-9. ]*\);.*/\1/p' "$T/direct3.out")
scans=$(sed -n 's/.* \([0-9]*\) scans; published.*/\1/p' "$T/live3.out")
poses=$(sed -n 's/.*published \([0-9]*\) poses.*/\1/p' "$T/live3.out")
if [ "$rc" = 0 ] && [ -n "$want" ] && [ "$fin" = "$want" ] && [ "$poses" = "$scans" ] && [ "$scans" = 320 ] \
    && grep -q "0 malformed, 0 bad controls" "$T/live3.out" && grep -q "0 late, 0 duplicates, 0 full" "$T/live3.out"; then
    ok "6-DoF live (dof = 6) over UDP multicast: $scans scans, $poses poses, ending at the direct run's position ($fin)"
else
    nok "6-DoF live: status '$rc', final '$fin' (direct: '$want'), scans '$scans', poses '$poses'"; cat "$T/live3.out" "$T/ns3.out"
fi
if "$BIN" replay --lcm "$T/out3.lcmlog" --trajectory "$T/rec3.tum" >"$T/rec3.out" 2>&1 \
    && grep -q "drive_t from $T/live3.conf" "$T/rec3.out" && cmp -s "$T/rec3.tum" "$T/direct3.tum"; then
    ok "6-DoF live's recording replays with the settings live published: the direct run's trajectory ($(wc -l <"$T/rec3.tum") steps)"
else
    nok "6-DoF live's recording: $(cat "$T/rec3.out")"
fi
if "$BUILD/test/lcmlog_count" "$T/out3.lcmlog" >"$T/count3.out"; then
    p=$(sed -n 's/^LSLAM_POSE //p' "$T/count3.out"); m=$(sed -n 's/^LSLAM_MAP //p' "$T/count3.out")
    # what they say: the last pose the final position (x, y, z), the last map as many landmarks as
    # the status of its time says, the status's counters under their names
    lastp=$(awk '$1 == "last" && $2 == "pose" { printf "%.3f %.3f %.3f", $4, $5, $6 }' "$T/count3.out")
    mapn=$(awk '$1 == "last" && $2 == "map" { print $4 }' "$T/count3.out")
    statn=$(awk '$1 == "status" { print $7 }' "$T/count3.out")
    mapsoff=$(sed -n 's/^maps against their status \([0-9]*\), their counts off \([0-9]*\)$/\1 \2/p' "$T/count3.out")
    cm=$(awk '$1 == "counter" && $2 == "matched" { print $3 }' "$T/count3.out")
    cu=$(awk '$1 == "counter" && $2 == "updates" { print $3 }' "$T/count3.out")
    cn=$(awk '$1 == "counter" && $2 == "new_landmarks" { print $3 }' "$T/count3.out")
    want_c=$(sed -n 's/^  filter: \([0-9]*\) matched, \([0-9]*\) updates, \([0-9]*\) new landmarks.*/\1 \2 \3/p' "$T/live3.out")
    if [ "${p:-0}" -ge $((poses * 9 / 10)) ] && [ "${m:-0}" -gt 0 ] && [ "$lastp" = "$fin" ] && [ -n "$mapn" ] \
        && [ "$mapn" = "$statn" ] && [ "${mapsoff#* }" = 0 ] && [ "${mapsoff% *}" -gt 20 ] \
        && [ "$cm $cu $cn" = "$want_c" ] && [ "$cm" -gt "$cu" ]; then
        ok "6-DoF live published poses ($p; the last at $lastp), maps ($m; the last $mapn landmarks; ${mapsoff% *} against the status of their time) and its counters by name"
    else
        nok "6-DoF outputs: last pose '$lastp' (final '$fin'), map '$mapn' / status '$statn', counters '$cm $cu $cn' ('$want_c'): $(tr '\n' ' ' <"$T/count3.out")"
    fi
else
    nok "6-DoF live's recording does not decode: $(tr '\n' ' ' <"$T/count3.out")"
fi
# the map outlives the run: saved at SIGTERM (map_at_exit), the next run starts on it and
# localises (map_at_start, localise = 1: no new landmark)
lastlm=$(awk '$1 == "last" && $2 == "status" { print $4 }' "$T/count3.out")
sed -e "s|^map_file = .*|map_file = $T/m3.map|" -e 's/^map_at_exit = .*/map_at_exit = 1/' "$T/live3.conf" >"$T/live3m.conf"
if play_into_live "$T/live3m.conf" "$T/loop3.lcmlog" 'CONTROLS3|FEATURES3D|POINTS3D' 'LSLAM_X' "$T/outm.lcmlog" \
        "$T/livem.out" >"$T/nsm.out" 2>&1 \
    && "$BIN" map show "$T/m3.map" >"$T/m3.show" 2>&1 && grep -q "saved the map ([0-9]* landmarks) to $T/m3.map" "$T/livem.out"; then
    saved=$(sed -n 's/.*saved the map (\([0-9]*\) landmarks).*/\1/p' "$T/livem.out")
    head -1 "$T/m3.show" | grep -q "6-DoF, $saved landmarks" && [ "$saved" = "$lastlm" ] \
        && ok "6-DoF live saved its map at SIGTERM: $saved landmarks, the last status's ($(head -1 "$T/m3.show" | cut -c1-90))" \
        || nok "the saved map: $saved landmarks (status $lastlm): $(head -1 "$T/m3.show")"
else
    nok "6-DoF live with map_at_exit: $(cat "$T/livem.out" "$T/m3.show" 2>/dev/null | tail -5)"
fi
sed -e 's/^map_at_exit = .*/map_at_exit = 0/' -e 's/^map_at_start = .*/map_at_start = 1/' -e 's/^localise = .*/localise = 1/' \
    "$T/live3m.conf" >"$T/live3l.conf"
play_into_live "$T/live3l.conf" "$T/loop3.lcmlog" 'CONTROLS3|FEATURES3D|POINTS3D' 'LSLAM_X' "$T/outl.lcmlog" \
    "$T/livel.out" >"$T/nsl.out" 2>&1
grep -q "started on the map $T/m3.map ($saved landmarks; localising: no new landmarks)" "$T/livel.out" \
    && grep -q " 0 new landmarks" "$T/livel.out" && [ "$(cat "$T/livel.out.rc")" = 0 ] \
    && ok "6-DoF live started on the saved map and localised on it: no new landmark ($(grep -o 'filter: [0-9]* matched' "$T/livel.out"))" \
    || nok "6-DoF live on the saved map: $(cat "$T/livel.out" | tail -8)"
# the map over LCM in: live waits for a map_t on map_in_channel before it reads a sensor, starts on
# it and localises (the saved map as one map_t, played first)
"$BIN" map lcm "$T/m3.map" "$T/m3.lcmlog" --channel MAP_IN >/dev/null
sed -e 's/^map_at_start = .*/map_at_start = 0/' -e 's/^map_in_channel = .*/map_in_channel = MAP_IN/' "$T/live3l.conf" >"$T/live3i.conf"
unshare -n sh -c "
    ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 3
    export LCM_DEFAULT_URL='$URL'
    '$BIN' live --config '$T/live3i.conf' >'$T/livei.out' 2>&1 & lv=\$!
    sleep 1
    lcm-logplayer -s 10 '$T/m3.lcmlog'
    sleep 0.5
    lcm-logplayer -s 10 -e 'CONTROLS3|FEATURES3D|POINTS3D' '$T/loop3.lcmlog'
    sleep 1
    kill -TERM \$lv; wait \$lv; echo \$? >'$T/livei.rc'
" >"$T/nsi.out" 2>&1
grep -q "waiting up to 10000 ms for a map on MAP_IN" "$T/livei.out" \
    && grep -q "started on the map from MAP_IN ($saved landmarks; localising: no new landmarks)" "$T/livei.out" \
    && grep -q " 0 new landmarks" "$T/livei.out" && grep -q " 320 scans; published" "$T/livei.out" && [ "$(cat "$T/livei.rc")" = 0 ] \
    && ok "6-DoF live started on a map that came over LCM (map_t on map_in_channel) and localised on it" \
    || nok "6-DoF live with map_in_channel: $(tail -8 "$T/livei.out") $(cat "$T/nsi.out")"
# none comes: localising, an error (exit 1); mapping, it goes on without
sed 's/^map_wait_ms = .*/map_wait_ms = 300/' "$T/live3i.conf" >"$T/live3w.conf"
out=$(LCM_DEFAULT_URL=memq:// "$BIN" live --config "$T/live3w.conf" --duration 1 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "no map came on MAP_IN in 300 ms: localising needs one" \
    && ok "live localising refuses to start when no map comes on map_in_channel" || nok "live without the map: $r $out"
sed 's/^localise = .*/localise = 0/' "$T/live3w.conf" >"$T/live3x.conf"
out=$(LCM_DEFAULT_URL=memq:// "$BIN" live --config "$T/live3x.conf" --duration 1 2>&1); r=$?
[ $r = 0 ] && printf '%s' "$out" | grep -q "no map came on MAP_IN in 300 ms: mapping from nothing" \
    && ok "live mapping goes on from nothing when no map comes" || nok "live mapping without the map: $r $out"
sed 's/^map_at_start = .*/map_at_start = 1/' "$T/live3i.conf" >"$T/live3y.conf"
out=$("$BIN" live --config "$T/live3y.conf" 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "map_at_start and map_in_channel both give the start's map" \
    && ok "live refuses two sources of the start's map" || nok "live with two map sources: $r $out"
# a vehicle switched off and on again: the drive cut in two, live's checkpoint written at SIGTERM
# after the first part, the next start resumes from it (resume = 1) and ends the second part at
# the uninterrupted run's final position - the filter saw the same calls
ne=$("$BUILD/test/lcmlog_count" "$T/loop3.lcmlog" | awk '{ s += $NF } END { print s }')
half=$((ne / 2))
"$BUILD/test/lcmlog_cut" "$T/loop3.lcmlog" "$T/part1.lcmlog" 0 "$half" && "$BUILD/test/lcmlog_cut" "$T/loop3.lcmlog" "$T/part2.lcmlog" "$half" 1000000000
sed -e "s|^checkpoint_file = .*|checkpoint_file = $T/l3.ck|" "$T/live3.conf" >"$T/live3c.conf"
sed -e 's/^resume = .*/resume = 1/' "$T/live3c.conf" >"$T/live3r.conf"
play_into_live "$T/live3c.conf" "$T/part1.lcmlog" 'CONTROLS3|FEATURES3D|POINTS3D' 'LSLAM_X' "$T/outc.lcmlog" "$T/livec.out" >"$T/nsc.out" 2>&1
play_into_live "$T/live3r.conf" "$T/part2.lcmlog" 'CONTROLS3|FEATURES3D|POINTS3D' 'LSLAM_X' "$T/outr.lcmlog" "$T/liver.out" >"$T/nsr.out" 2>&1
s1=$(sed -n 's/.* \([0-9]*\) scans; published.*/\1/p' "$T/livec.out")
finr=$(sed -n 's/^  final position \([-0-9. ]*\);.*/\1/p' "$T/liver.out")
if [ "$(cat "$T/livec.out.rc")" = 0 ] && [ "$(cat "$T/liver.out.rc")" = 0 ] && grep -q "checkpoints written: 1 ($T/l3.ck)" "$T/livec.out" \
    && grep -q "resumed from $T/l3.ck ($s1 scans, [0-9]* landmarks in the best map)" "$T/liver.out" \
    && grep -q " 320 scans; published" "$T/liver.out" && [ -n "$want" ] && [ "$finr" = "$want" ]; then
    ok "6-DoF live stopped after $s1 scans and resumed from its checkpoint: 320 scans in all, ending at the uninterrupted run's position ($finr)"
else
    nok "6-DoF live resumed: final '$finr' (uninterrupted '$want'): $(tail -6 "$T/livec.out") // $(tail -8 "$T/liver.out")"
fi
sed -e 's/^resume = .*/resume = 1/' "$T/live3.conf" >"$T/live3n.conf"
out=$("$BIN" live --config "$T/live3n.conf" --duration 1 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "live3n.conf:[0-9]*: a checkpoint is asked for but no checkpoint_file given" \
    && ok "live refuses resume = 1 without a checkpoint_file, at its line" || nok "live resume without a file: $r $out"
printf 'junk' >"$T/junk.ck"
sed -e "s|^checkpoint_file = .*|checkpoint_file = $T/junk.ck|" "$T/live3r.conf" >"$T/live3j.conf"
out=$(LCM_DEFAULT_URL=memq:// "$BIN" live --config "$T/live3j.conf" --duration 1 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "the filter cannot go on from $T/junk.ck: " \
    && ok "live refuses a checkpoint it cannot go on from (exit 1)" || nok "live with a bad checkpoint: $r $out"
sed -e 's/^particles = .*/particles = 7/' "$T/live3r.conf" >"$T/live3p.conf"
out=$(LCM_DEFAULT_URL=memq:// "$BIN" live --config "$T/live3p.conf" --duration 1 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "is a checkpoint of lslam with [0-9]* particles, not the configuration's lslam with 7" \
    && ok "live refuses a checkpoint of another particle count" || nok "live with another particle count: $r $out"
# a 6-DoF configuration with a CAN interface: said at its line
sed 's/^can_interface = .*/can_interface = can0/' data/live3.conf >"$T/can3.conf"
out=$("$BIN" live --config "$T/can3.conf" 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "a 6-DoF drive's controls come over LCM" \
    && ok "6-DoF live refuses a CAN interface (its controls come over LCM)" || nok "6-DoF live with CAN: $r $out"
# a silent sensor is reported when its silence starts, and counted (nothing plays here)
sed -e 's/^can_interface = .*/can_interface =/' -e 's/^sensor_timeout_ms = .*/sensor_timeout_ms = 300/' \
    data/live.conf >"$T/quiet.conf"
out=$(LCM_DEFAULT_URL=memq:// "$BIN" live --config "$T/quiet.conf" --duration 1 2>&1); r=$?
[ $r = 0 ] && printf '%s' "$out" | grep -q "no laser message on LCM for 0.[3-9] s" \
    && printf '%s' "$out" | grep -q "silent sensors (no input for 300 ms): CAN 0 times, laser 1 times" \
    && ok "live reports a silent laser" || nok "live with no laser: $r $out"
# a configuration it cannot run is a clear error at start-up
printf 'vehicle = acfr-ute\n' >"$T/bad.conf"
out=$("$BIN" live --config "$T/bad.conf" 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "detector' is missing" && ok "live refuses an incomplete configuration" \
    || nok "live with a bad configuration: $r $out"
sed 's/^can_interface = .*/can_interface = nosuchcan9/' data/live.conf >"$T/can.conf"
out=$("$BIN" live --config "$T/can.conf" 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "CAN" && ok "live: a missing CAN interface is a clear error ($out)" \
    || nok "live with a missing CAN interface: $r $out"
sed -e 's/^can_interface = .*/can_interface =/' -e 's/^gpio_chip = .*/gpio_chip = gpiochip99/' \
    -e 's/^gpio_step_line = .*/gpio_step_line = 3/' data/live.conf >"$T/gpio.conf"
out=$(LCM_DEFAULT_URL=memq:// "$BIN" live --config "$T/gpio.conf" 2>&1); r=$?
[ $r = 1 ] && printf '%s' "$out" | grep -q "GPIO chip 'gpiochip99'" && ok "live: a missing GPIO chip is a clear error ($out)" \
    || nok "live with a missing GPIO chip: $r $out"
