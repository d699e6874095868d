#!/bin/sh
# End to end: a fixed-seed simulated drive through the lslam tool, with error bounds for every
# filter, and the golden replay: the trajectory of each filter must equal test/golden/ exactly
# (same build, same inputs, same seed: the core is deterministic). Regenerate with `make golden`
# after a change that is meant to move the numbers, and say why in the commit.
BIN=${BUILD:-build}/bin/lslam
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
nok() { n=$((n + 1)); echo "not ok $n - $1"; }
json_get() { # file key -> the number after "key": {"mean":  or "key":
    sed -n "s/.*\"$2\": {\"mean\": \([-0-9.e+]*\).*/\1/p" "$1" | head -n 1
}

# every filter on drive $1 (label $2): its bound (function $3), below 0.6 x dead reckoning, every
# scan used ($4 scans), and its trajectory equal to test/golden/$2-s7-FILTER-n10.tum; $5 (may be
# empty): lslam-exact overflows its dense slots on this drive, so the run writes its outputs and
# refuses loudly (exit 1: it is not the exact filter there); without $5 it must hold every landmark
filters_on() {
    for f in lslam lslam-exact lslam-paper fastslam1 fastslam2; do
        "$BIN" run --filter $f --particles 10 --seed 7 --json "$T/$2-$f.json" --trajectory "$T/$2-$f.tum" "$1" \
            >"$T/$2-$f.out" 2>&1
        rc=$?
        if [ $f = lslam-exact ] && [ -n "$5" ]; then
            if [ $rc -eq 1 ] && grep -q "lslam-exact is not exact on $2: [0-9]* landmarks found no room in its [0-9]* dense slots" "$T/$2-$f.out"; then
                ok "$2 $f: refused as not exact (its slots overflow), the outputs written"
                rc=0
            else
                nok "$2 $f: not refused as not exact (exit $rc)"
                rc=2
            fi
        fi
        if [ $rc -eq 0 ]; then
            e=$(json_get "$T/$2-$f.json" position_error_m)
            dr=$(json_get "$T/$2-$f.json" dead_reckoning_error_m)
            steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' "$T/$2-$f.json")
            b=$($3 $f)
            if awk -v e="$e" -v d="$dr" -v s="$steps" -v b="$b" -v want="$4" \
                'BEGIN { exit !(e < b && e < 0.6 * d && s == want) }'; then
                ok "$2 $f: mean error $e m (bound $b m, dead reckoning $dr m) over $steps scans"
            else
                nok "$2 $f: mean error $e m, dead reckoning $dr m, $steps scans (bound $b m, $4 scans)"
            fi
            g=test/golden/$2-s7-$f-n10.tum
            if [ -f "$g" ] && cmp -s "$g" "$T/$2-$f.tum"; then
                ok "$2 $f: trajectory equals $g"
            else
                nok "$2 $f: trajectory differs from $g"
                [ -f "$g" ] && diff "$g" "$T/$2-$f.tum" | head -n 4
            fi
        else
            nok "$2 $f: lslam run failed"
            cat "$T/$2-$f.out"
        fi
    done
}

"$BIN" sim --scenario planar-paper --seed 7 --laps 1 --out "$T/drive" >/dev/null && ok "sim planar-paper" || nok "sim planar-paper"
# bounds: the dead reckoning of this one-lap drive errs 1.76 m on average; every filter must use
# every scan, stay below 0.6 x dead reckoning and below its own bound (measured on this seed with
# 10 particles, the log's retirement on: lslam 0.41, lslam-exact 0.42, lslam-paper 0.78,
# fastslam1 0.25, fastslam2 0.69 m - FastSLAM 2.0 0.47 without it on this seed, within the spread
# of the 20 seeds, docs/RESULTS.md; each bound leaves about 30 % for a change of the random
# stream, the golden catches the rest)
bound() { case $1 in lslam) echo 0.6;; lslam-exact) echo 0.55;; lslam-paper) echo 1.0;; fastslam1) echo 1.2;; *) echo 0.9;; esac; }
filters_on "$T/drive" planar-paper bound 451
# without retirement the drive's map (96 landmarks and more) overflows the default build's slots:
# lslam-exact says so and exits 1, with its outputs written
"$BIN" run --filter lslam-exact --particles 10 --seed 7 --retire 0 --json "$T/ex0.json" "$T/drive" >"$T/ex0.out" 2>&1
rc=$?
if [ $rc -eq 1 ] && grep -q "lslam-exact is not exact on planar-paper: [0-9]* landmarks found no room in its [0-9]* dense slots" "$T/ex0.out" \
    && [ -s "$T/ex0.json" ]; then
    ok "planar-paper lslam-exact --retire 0: refused as not exact (its slots overflow), the outputs written"
else
    nok "planar-paper lslam-exact --retire 0: not refused as not exact (exit $rc)"; tail -n 2 "$T/ex0.out"
fi
# a robot reporting (v, omega), turning on the spot and reversing (planar-diffdrive, log format
# version 2): dead reckoning errs 1.28 m on average over its two laps; measured on this seed with
# 10 particles (retirement on): lslam 0.206, lslam-exact 0.207, lslam-paper 0.314, fastslam1
# 0.117, fastslam2 0.120 m (bounds about 1.4x; FastSLAM 2.0 0.071 without retirement on this
# seed, the 20 seeds' paired ratio 0.90 with it, docs/RESULTS.md)
"$BIN" sim --scenario planar-diffdrive --seed 7 --out "$T/robot" >/dev/null && ok "sim planar-diffdrive" || nok "sim planar-diffdrive"
rbound() { case $1 in lslam) echo 0.36;; lslam-exact) echo 0.32;; lslam-paper) echo 0.52;; fastslam1) echo 0.17;; *) echo 0.17;; esac; }
filters_on "$T/robot" planar-diffdrive rbound 1416
# bench's heading-error column is the runs' mean heading error: one run of bench on this drive
# (seed 7, the same drive and filter seed) against lslam run's
"$BIN" bench --scenario planar-diffdrive --seed 7 --runs 1 --particles 10 --filters lslam --quiet --json "$T/b7.json" >/dev/null 2>&1
hb=$(sed -n 's/.*"heading_error_deg": \([0-9.]*\).*/\1/p' "$T/b7.json" | head -n 1)
hr=$(sed -n 's/.*"heading_error_deg": {"mean": \([0-9.]*\).*/\1/p' "$T/planar-diffdrive-lslam.json" | head -n 1)
if [ -n "$hb" ] && [ "$hb" = "$hr" ]; then ok "bench's heading error is the run's mean heading error ($hb deg)"
else nok "bench's heading error $hb deg, the run's mean $hr deg"; fi
# the picture and the demo
# (it says where it drew; the legend draws the point series as points: the landmarks' circle and
# crosses, the paths' lines)
"$BIN" run --filter lslam --particles 4 --plot "$T/p.svg" "$T/drive" >"$T/p.out" && grep -q '<svg' "$T/p.svg" \
    && grep -q "^picture: $T/p.svg" "$T/p.out" && grep -q '<circle cx="[0-9]*" cy="[0-9]*" r="3" fill="none" stroke="#d62728"/>' "$T/p.svg" \
    && grep -q '<line x1=[^>]*stroke="#000"' "$T/p.svg" && grep -q '<path d="M[0-9]* [0-9]*l6 6m0 -6l-6 6" stroke="#000"' "$T/p.svg" \
    && ok "run --plot writes an SVG, says so, and its legend draws each series as it is drawn" || nok "run --plot"
"$BIN" demo --out "$T/demo" >"$T/demo.out" 2>&1 && grep -q "position error" "$T/demo.out" && [ -s "$T/demo/demo.svg" ] \
    && ok "demo prints the errors and writes a picture" || nok "demo"
# bench: JSON of the documented schema
"$BIN" bench --runs 2 --particles 4 --filters lslam,fastslam1,fastslam2 --quiet --json "$T/b.json" >"$T/b.out" 2>&1 \
    && grep -q '"dead_reckoning_error_m": {"mean": ' "$T/b.json" && grep -q '"time_per_step_ms": {"median": ' "$T/b.json" \
    && grep -q '"nees_position": ' "$T/b.json" && grep -q 'iso-accuracy' "$T/b.out" \
    && ok "bench writes the table, ratios, iso-accuracy and JSON" || { nok "bench"; cat "$T/b.out"; }

# the 6-DoF filters on the 3-D simulator (3d-loop32, noise seed 1, unknown association, 10
# particles, filter seed 1): golden trajectories (TUM with the full orientation; their error
# bounds: test_sim3, test_nees, the bench)
for f in "lslam --proposal 1" "lslam --proposal 0" fastslam1 fastslam2; do
    nm=$(echo "$f" | sed 's/ --proposal /-p/')
    g=test/golden/3d-loop32-s1-$nm-n10.tum
    # shellcheck disable=SC2086
    if "$BIN" run --scenario 3d-loop32 --sim-seed 1 --filter $f --particles 10 --seed 1 --trajectory "$T/s3.tum" \
        >"$T/s3.out" 2>&1 && [ "$(wc -l <"$T/s3.tum")" -eq 321 ] && cmp -s "$g" "$T/s3.tum"; then
        ok "3d-loop32 $nm: trajectory equals $g"
    else
        nok "3d-loop32 $nm: trajectory differs from $g"; tail -n 3 "$T/s3.out"
    fi
done
"$BIN" bench --scenario 3d-noloop --runs 2 --particles 4 --quiet --json "$T/b3.json" >"$T/b3.out" 2>&1 \
    && grep -q '"dead_reckoning": {"position_error_m": ' "$T/b3.json" && grep -q 'iso-accuracy' "$T/b3.out" \
    && grep -q 'paired per-run ratios' "$T/b3.out" \
    && ok "bench --scenario 3d-noloop writes the table, ratios, iso-accuracy and JSON" || { nok "bench 3-D"; cat "$T/b3.out"; }
"$BIN" run --scenario 3d-loop32 --particles 4 --json "$T/r3.json" --plot "$T/r3.svg" >/dev/null 2>&1 \
    && grep -q '"loop_closure_error_m": ' "$T/r3.json" && grep -q 'top (x-y)' "$T/r3.svg" && grep -q 'z \[m\]' "$T/r3-xz.svg" \
    && grep -q '3d-loop32, top (x-y) view: lslam (6-DoF), 4 particles, mean error [0-9.]* m, [0-9.]* deg' "$T/r3.svg" \
    && ok "run --scenario 3d-loop32 reports the error at the loop's closure and draws the top and side views" \
    || nok "run 3-D json / plot"
"$BIN" run --scenario 3d-loop32 --filter paper >/dev/null 2>&1; [ $? -eq 2 ] && ok "run --scenario: an unknown 6-DoF filter is refused" \
    || nok "run --scenario bad filter"

# the 6-DoF drives on the onboard path: converted to an LCM event log (drive_t, controls3_t, the
# scans as features3d_t or points3d_t), replayed through the port layer's decoders, the 6-DoF
# pipeline and runner: the direct run's trajectory, for several filters and options; a log cut
# short is refused after what came before it
"$BIN" sim --scenario 3d-loop32 --seed 2 --out "$T/loop3" >/dev/null 2>&1
"$BIN" convert "$T/loop3" --lcm "$T/loop3.lcmlog" >"$T/loop3-conv.out" 2>&1
for opt in "--particles 10 --seed 1" "--filter fastslam2 --known-assoc --particles 6" "--filter lslam-exact --proposal 0 --particles 4"; do
    # shellcheck disable=SC2086
    "$BIN" run "$T/loop3" $opt --trajectory "$T/loop3-direct.tum" >/dev/null 2>&1
    # shellcheck disable=SC2086
    "$BIN" replay --lcm "$T/loop3.lcmlog" $opt --trajectory "$T/loop3-replay.tum" >"$T/loop3-replay.out" 2>&1
    rc=$?
    # lslam-exact overflows its 32 slots on this drive: both runs write the trajectory and refuse loudly
    case $opt in *lslam-exact*)
        if [ $rc -eq 1 ] && grep -q "lslam-exact is not exact on" "$T/loop3-replay.out"; then rc=0; else rc=2; fi ;;
    esac
    if [ $rc -eq 0 ] && [ -s "$T/loop3-direct.tum" ] && cmp -s "$T/loop3-direct.tum" "$T/loop3-replay.tum"; then
        ok "a 6-DoF simulated drive converted to LCM and replayed ($opt): the direct run's trajectory ($(wc -l <"$T/loop3-replay.tum") steps)"
    else
        nok "the 6-DoF replay ($opt) differs from the direct run"; cat "$T/loop3-conv.out"; tail -n 4 "$T/loop3-replay.out"
    fi
done
# the particle set on the onboard path: the replay's trace is the direct run's, but the NEES (no
# truth in the LCM log)
"$BIN" run "$T/loop3" --particles 10 --seed 1 --trace "$T/loop3-direct.tr" >/dev/null 2>&1
"$BIN" replay --lcm "$T/loop3.lcmlog" --particles 10 --seed 1 --trace "$T/loop3-replay.tr" >/dev/null 2>&1
if [ "$(wc -l <"$T/loop3-direct.tr")" -gt 100 ] &&
    [ "$(cut -d' ' -f1-9 "$T/loop3-direct.tr" | md5sum)" = "$(cut -d' ' -f1-9 "$T/loop3-replay.tr" | md5sum)" ] &&
    awk 'NR > 1 && $10 != "nan" { bad = 1 } END { exit bad }' "$T/loop3-replay.tr"; then
    ok "a 6-DoF replay's trace: the direct run's particle set at every scan ($(($(wc -l <"$T/loop3-replay.tr") - 1)) scans), no NEES"
else
    nok "the 6-DoF replay's trace differs from the direct run's"
fi
"$BIN" replay --lcm "$T/loop3.lcmlog" --particles 4 --trace "$T/nodir/x.tr" >"$T/trw.out" 2>&1
if [ $? -eq 1 ] && grep -q "cannot write $T/nodir/x.tr" "$T/trw.out"; then ok "a 6-DoF replay's trace it cannot write: refused (exit 1)"; else nok "a 6-DoF replay's unwritable trace not refused"; fi
# replayed on a map: the direct run's trajectory on it and the same map saved at the end
"$BIN" run "$T/loop3" --particles 6 --save-map "$T/loop3.map" >/dev/null 2>&1
"$BIN" run "$T/loop3" --particles 6 --seed 3 --map "$T/loop3.map" --localise --trajectory "$T/loop3-dm.tum" --save-map "$T/loop3-dm.map" >/dev/null 2>&1
if "$BIN" replay --lcm "$T/loop3.lcmlog" --particles 6 --seed 3 --map "$T/loop3.map" --localise --trajectory "$T/loop3-rm.tum" \
       --save-map "$T/loop3-rm.map" >"$T/loop3-rm.out" 2>&1 && grep -q "localising: [0-9]* observations no landmark" "$T/loop3-rm.out" \
    && [ -s "$T/loop3-dm.tum" ] && cmp -s "$T/loop3-dm.tum" "$T/loop3-rm.tum" && cmp -s "$T/loop3-dm.map" "$T/loop3-rm.map"; then
    ok "a 6-DoF drive replayed on a map, localising: the direct run's trajectory and final map, bit for bit"
else
    nok "the 6-DoF replay on a map differs from the direct run"; tail -n 4 "$T/loop3-rm.out"
fi
# a 6-DoF replay stopped and resumed from its checkpoint: the uninterrupted replay's steps from there
"$BIN" replay --lcm "$T/loop3.lcmlog" --particles 6 --trajectory "$T/loop3-cf.tum" --checkpoint-every 100 --checkpoint "$T/loop3.ck" >/dev/null 2>&1
if "$BIN" replay --lcm "$T/loop3.lcmlog" --particles 6 --trajectory "$T/loop3-ct.tum" --resume "$T/loop3.ck" >"$T/loop3-ct.out" 2>&1 \
    && L=$(wc -l <"$T/loop3-ct.tum") && [ "$L" -gt 5 ] && [ "$L" -lt "$(wc -l <"$T/loop3-cf.tum")" ] \
    && tail -n "$L" "$T/loop3-cf.tum" | cmp -s - "$T/loop3-ct.tum" \
    && [ "$(grep -o '[0-9]* events, [0-9]* steps' "$T/loop3-ct.out")" = "642 events, 321 steps" ]; then
    ok "a 6-DoF replay resumed from its checkpoint: the uninterrupted replay's last $L steps, bit for bit"
else
    nok "the resumed 6-DoF replay differs: $(tail -n 3 "$T/loop3-ct.out")"
fi
sz=$(wc -c <"$T/loop3.lcmlog")
head -c $((sz - 20)) "$T/loop3.lcmlog" >"$T/loop3-cut.lcmlog"
"$BIN" replay --lcm "$T/loop3-cut.lcmlog" --particles 4 >"$T/cut3.out" 2>&1
[ $? -eq 1 ] && grep -q "cut short or damaged" "$T/cut3.out" && ok "a cut 6-DoF LCM log: refused with where, exit 1" \
    || { nok "a cut 6-DoF log"; cat "$T/cut3.out"; }
if [ -d "${LSLAM_DATA:-data}/utias_aer1513/text" ]; then
    "$BIN" convert --dataset starry-night --lcm "$T/sn.lcmlog" >"$T/sn-conv.out" 2>&1
    "$BIN" run --dataset starry-night --particles 10 --known-assoc --trajectory "$T/sn-direct.tum" >/dev/null 2>&1
    if "$BIN" replay --lcm "$T/sn.lcmlog" --particles 10 --known-assoc --trajectory "$T/sn-replay.tum" >"$T/sn-replay.out" 2>&1 \
        && [ -s "$T/sn-direct.tum" ] && cmp -s "$T/sn-direct.tum" "$T/sn-replay.tum"; then
        ok "Starry Night converted to LCM (points3d_t) and replayed: the direct run's trajectory ($(wc -l <"$T/sn-replay.tum") steps)"
    else
        nok "the Starry Night replay differs from the direct run"; cat "$T/sn-conv.out"; tail -n 4 "$T/sn-replay.out"
    fi
else
    n=$((n + 1)); echo "ok $n - starry-night over LCM # SKIP no data root at ${LSLAM_DATA:-data}"
fi

# ---- real data (read in place from $LSLAM_DATA) --------------------------------------------
# Starry Night (6-DoF, stereo + IMU): the golden trajectory (TUM with the full orientation) of the
# exact L-SLAM with known association, 10 particles, seed 1 (its error bounds: test_starry)
if [ -d "${LSLAM_DATA:-data}/utias_aer1513/text" ]; then
    g=test/golden/starry-night-lslam-exact-n10-known.tum
    if "$BIN" run --dataset starry-night --filter lslam-exact --particles 10 --seed 1 --known-assoc --trajectory "$T/sn.tum" >"$T/sn.out" 2>&1 \
        && [ "$(wc -l <"$T/sn.tum")" -eq 1900 ] && cmp -s "$g" "$T/sn.tum"; then
        ok "starry-night: trajectory equals $g"
    else
        nok "starry-night: trajectory differs from $g"; tail -n 3 "$T/sn.out"; [ -f "$g" ] && diff "$g" "$T/sn.tum" | head -n 4
    fi
else
    n=$((n + 1)); echo "ok $n - starry-night # SKIP no data root at ${LSLAM_DATA:-data}"
fi
if [ ! -d "${LSLAM_DATA:-data}/car_park" ] || [ ! -d "${LSLAM_DATA:-data}/victoria_park" ]; then
    for t in car-park car-park-smooth victoria-park bench-car-park replay-victoria-park replay-car-park; do
        n=$((n + 1)); echo "ok $n - $t # SKIP no data root at ${LSLAM_DATA:-data}"
    done
    exit 0
fi
# Car Park, fixed seed, lslam with 4 particles. Measured on this seed: 0.139 m against GPS not
# aligned, 0.116 m aligned, beacon map 0.071 m. The bounds are issue 3's targets at 4 particles
# (0.48 / 0.30 m) tightened to about 2x the measured value, so a real regression fails.
jnum() { sed -n "s/.*\"$2\": {\"mean\": \([-0-9.e+]*\).*/\1/p" "$1" | head -n 1; }
if "$BIN" run --dataset car-park --particles 4 --seed 1 --json "$T/cp.json" --plot "$T/cp.svg" >"$T/cp.out" 2>&1; then
    a=$(jnum "$T/cp.json" position_error_m); r=$(jnum "$T/cp.json" position_error_raw_m); m=$(jnum "$T/cp.json" map_error_m)
    if awk -v a="$a" -v r="$r" -v m="$m" 'BEGIN { exit !(a < 0.25 && r < 0.30 && m < 0.15) }' && grep -q '<svg' "$T/cp.svg"; then
        ok "car-park lslam N=4: $r m raw, $a m aligned, map $m m (bounds 0.30 / 0.25 / 0.15 m)"
    else
        nok "car-park lslam N=4: $r m raw, $a m aligned, map $m m (bounds 0.30 / 0.25 / 0.15 m)"; cat "$T/cp.out"
    fi
else
    nok "car-park run failed"; cat "$T/cp.out"
fi
# Car Park with the smoothers (docs/algorithm.md 8): the same run, the JSON's "smoothed" object
# and the batch path in the picture; measured on this seed: smoothed 0.065 m, batch reference
# 0.053 m aligned over the fixes outside the nodes' gaps (0.142 / 0.132 m when the gaps were
# interpolated across) (bound: 2x)
if "$BIN" run --dataset car-park --particles 4 --seed 1 --smooth --json "$T/cps.json" --plot "$T/cps.svg" \
    >"$T/cps.out" 2>&1; then
    s=$(sed -n 's/.*"smoothed": {"position_error_m": {"mean": \([-0-9.e+]*\).*/\1/p' "$T/cps.json")
    b=$(jnum "$T/cps.json" batch_position_error_m)
    gaps=$(sed -n 's/.*"gaps": \([0-9]*\), "gps_fixes": [0-9]*, "gps_fixes_in_gaps": \([0-9]*\).*/\1 \2/p' "$T/cps.json")
    lines=$(grep -c '<polyline[^>]*stroke="#ff7f0e"' "$T/cps.svg")
    # the smoother's nodes (scans with observations) have gaps of up to 3.85 s: not interpolated
    # across (the fixes there left out, said), the batch path drawn broken there
    if awk -v s="$s" -v b="$b" 'BEGIN { exit !(s != "" && b != "" && s < 0.13 && b < 0.11) }' \
        && grep -q 'batch reference' "$T/cps.svg" && [ "${gaps%% *}" -gt 0 ] && [ "${gaps#* }" -gt 0 ] \
        && [ "$lines" -eq $((${gaps%% *} + 1)) ] && grep -q "fell in the ${gaps%% *} gaps of more than 1 s" "$T/cps.out"; then
        ok "car-park --smooth: smoothed $s m, batch $b m aligned (bounds 0.13 / 0.11 m); gaps and fixes left out: $gaps; batch path in $lines pieces"
    else
        nok "car-park --smooth: smoothed '$s' m, batch '$b' m aligned (bounds 0.13 / 0.11 m); gaps '$gaps', $lines pieces"; cat "$T/cps.out"
    fi
else
    nok "car-park --smooth run failed"; cat "$T/cps.out"
fi
# Victoria Park: the golden trajectory of the first 120 s (raw scans through the core detector)
g=test/golden/victoria-park-120s-lslam-n10.tum
if "$BIN" run --dataset victoria-park --duration 120 --particles 10 --seed 1 --trajectory "$T/vp.tum" >"$T/vp.out" 2>&1 \
    && cmp -s "$g" "$T/vp.tum"; then
    ok "victoria-park 120 s: trajectory equals $g"
else
    nok "victoria-park 120 s: trajectory differs from $g"; tail -n 3 "$T/vp.out"; [ -f "$g" ] && diff "$g" "$T/vp.tum" | head -n 4
fi
# bench on a dataset: the JSON fields of issue 3
"$BIN" bench --scenario car-park --runs 2 --particles 4 --filters lslam,fastslam1 --quiet --json "$T/cb.json" >"$T/cb.out" 2>&1 \
    && grep -q '"position_error_raw_m": {"mean": ' "$T/cb.json" && grep -q '"map_error_m": {"mean": ' "$T/cb.json" \
    && grep -q '"total_time_s": ' "$T/cb.json" && grep -q '"scenario": "car-park"' "$T/cb.json" \
    && ok "bench --scenario car-park writes the dataset JSON" || { nok "bench car-park"; cat "$T/cb.out"; }
# a dataset recorded as the vehicle would record it (candump + LCM event log), replayed through
# the live process's decoders, pipeline and runner with the settings and start pose the log
# carries (drive_t): the same trajectory as the direct run
for ds in victoria-park car-park; do
    "$BIN" convert --dataset "$ds" --can "$T/$ds.log" --lcm "$T/$ds.lcmlog" >"$T/$ds-conv.out" 2>&1
    "$BIN" run --dataset "$ds" --particles 10 --seed 4 --trajectory "$T/$ds-direct.tum" >/dev/null 2>&1
    if "$BIN" replay --can "$T/$ds.log" --lcm "$T/$ds.lcmlog" \
        --particles 10 --seed 4 --trajectory "$T/$ds-replay.tum" >"$T/$ds-replay.out" 2>&1 \
        && grep -q "config: the log's own (drive_t from $ds)" "$T/$ds-replay.out" \
        && [ -s "$T/$ds-direct.tum" ] && cmp -s "$T/$ds-direct.tum" "$T/$ds-replay.tum"; then
        ok "$ds converted to candump + LCM and replayed with its own settings: the direct run's trajectory ($(wc -l <"$T/$ds-replay.tum") scans)"
    else
        nok "$ds replay differs from the direct run"; cat "$T/$ds-conv.out"; tail -n 4 "$T/$ds-replay.out"
    fi
done
# a simulated drive the same way: with its own settings, and with data/planar-paper.conf (the
# simulator's vehicle and noise)
"$BIN" convert --log "$T/drive" --can "$T/sim.log" --lcm "$T/sim.lcmlog" >/dev/null 2>&1
"$BIN" run "$T/drive" --particles 10 --seed 4 --trajectory "$T/sim-direct.tum" >/dev/null 2>&1
for cfg in "" "--config planar-paper"; do
    # shellcheck disable=SC2086
    if "$BIN" replay --can "$T/sim.log" --lcm "$T/sim.lcmlog" $cfg --particles 10 --seed 4 \
        --trajectory "$T/sim-replay.tum" >/dev/null 2>&1 && [ -s "$T/sim-direct.tum" ] && cmp -s "$T/sim-direct.tum" "$T/sim-replay.tum"; then
        ok "a simulated drive converted and replayed ${cfg:-with its own settings}: the direct run's trajectory"
    else
        nok "the simulated drive's replay ${cfg:-with its own settings} differs from the direct run"
    fi
done
