#!/bin/sh
# The tool refuses bad arguments and bad logs with a clear message and exit status 2 (usage) or
# 1 (input), never a crash.
BIN=${LSLAM_BIN:-${BUILD:-build}/bin/lslam} # test/tool_asan.sh runs these with the sanitized tool
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
expect() { # status needle command...
    st=$1; needle=$2; shift 2
    out=$("$@" 2>&1); rc=$?
    n=$((n + 1))
    if [ "$rc" -eq "$st" ] && printf '%s' "$out" | grep -q -- "$needle"; then
        echo "ok $n - $* -> $rc"
    else
        echo "not ok $n - $* -> $rc: $out"
    fi
}
tail_same() { # FULL TAIL WHAT: TAIL is FULL's last lines (more than 10, fewer than all), bit for bit
    n=$((n + 1))
    L=$(wc -l <"$2")
    if [ "$L" -gt 10 ] && [ "$L" -lt "$(wc -l <"$1")" ] && tail -n "$L" "$1" | cmp -s - "$2"; then
        echo "ok $n - $3 resumed from its checkpoint: the last $L scans of the uninterrupted one, bit for bit"
    else
        echo "not ok $n - the resumed $3's $L scans differ from the uninterrupted one's"
    fi
}
ok() { n=$((n + 1)); echo "ok $n - $1"; }
nok() { n=$((n + 1)); echo "not ok $n - $1"; }
same() { # two files byte for byte
    n=$((n + 1))
    if [ -s "$1" ] && cmp -s "$1" "$2"; then echo "ok $n - $2 equals $1"; else echo "not ok $n - $2 differs from $1"; fi
}
expect 2 "usage" "$BIN"
expect 2 "unknown command" "$BIN" frobnicate
expect 0 "sim " "$BIN" --help
expect 0 "3d-loop32" "$BIN" --help
expect 0 "replay  a candump log" "$BIN" --help
expect 0 "sizeof(lslam3_filter_t)" "$BIN" sizes
expect 0 "sizeof(lslam_detect_scratch_t)" "$BIN" sizes
expect 0 "LSLAM_RUNNER_ODOM" "$BIN" sizes
expect 2 "unknown scenario 'moon' (known: planar-paper, planar-webmap, planar-diffdrive, planar-indoor; 6-DoF: 3d-noloop" "$BIN" bench --scenario moon
for c in sim run bench demo; do expect 0 "usage: lslam $c" "$BIN" $c --help; done
expect 2 "unknown filter" "$BIN" run --filter fastslam3 x
expect 2 "expected an integer in" "$BIN" run --particles 0 x
expect 2 "expected an integer in" "$BIN" run --particles 100000 x
expect 2 "exactly one LOG" "$BIN" run
expect 2 "unknown dataset" "$BIN" run --dataset moon
expect 2 "or --dataset NAME" "$BIN" run --dataset car-park somelog
expect 1 "cannot read /nonexistent/car_park" "$BIN" run --dataset car-park --data /nonexistent
expect 1 "cannot read /nonexistent/utias_aer1513/text/ds3_params.txt" "$BIN" run --dataset starry-night --data /nonexistent
expect 2 "6-DoF filters built so far: lslam (default), lslam-exact, fastslam1, fastslam2" "$BIN" run --dataset starry-night --filter lslam-paper
expect 2 "does not apply to 3d-loop32" "$BIN" run --scenario 3d-loop32 --slip 0.1
# the exact 6-DoF variant with too few dense slots for the drive is no exact reference: refused loudly
expect 1 "lslam-exact is not exact on 3d-noloop: [0-9]* landmarks found no room in its [0-9]* dense slots (LSLAM3_MAX_ACTIVE" "$BIN" run --scenario 3d-noloop --filter lslam-exact --particles 2
# ... in bench too (every run counted, the figures printed, then the refusal), planar and 6-DoF; the
# 6-DoF bench's default list leaves it out where the true map outgrows its slots, and says so
expect 1 "lslam-exact is not exact on 3d-noloop at 2 particles in 2 of the 2 runs (up to [0-9]* landmarks in one) found no room" "$BIN" bench --scenario 3d-noloop --filters lslam,lslam-exact --particles 2 --runs 2 --quiet
expect 0 "lslam-exact left out: 3d-noloop has [0-9]* landmarks and its [0-9]* dense slots" "$BIN" bench --scenario 3d-noloop --particles 2 --runs 1 --quiet
expect 1 "lslam-exact is not exact on planar-indoor at 2 particles: [0-9]* landmarks found no room in its [0-9]* dense slots (LSLAM_MAX_ACTIVE" "$BIN" bench --scenario planar-indoor --filters lslam-exact --particles 2 --runs 1 --quiet
# the 6-DoF rotation oracle: every control with the true rotation (the rotation error nil), the
# position NEES beside it; refused on a drive without truth
expect 0 "rotation error: mean 0.00 deg" "$BIN" run --scenario 3d-noloop --particles 2 --known-assoc --heading-oracle
expect 0 "position NEES mean [0-9.]*, median [0-9.]* (3 expected" "$BIN" run --scenario 3d-noloop --particles 2
# ... and the JSON's NEES is the printed one (mean and median each in its field)
"$BIN" run --scenario 3d-noloop --particles 2 --json "$T/n3.json" >"$T/n3.out" 2>&1
pm=$(sed -n 's/.*position NEES mean \([0-9.]*\), median \([0-9.]*\).*/\1 \2/p' "$T/n3.out")
jm=$(sed -n 's/.*"nees_position": \([0-9.]*\), "nees_position_median": \([0-9.]*\).*/\1 \2/p' "$T/n3.json")
n=$((n + 1))
if [ -n "$pm" ] && awk -v a="$pm" -v b="$jm" 'BEGIN { split(a, x, " "); split(b, y, " "); exit !(x[1] != x[2] && (x[1] - y[1]) ^ 2 < 1e-4 && (x[2] - y[2]) ^ 2 < 1e-4) }'; then
    echo "ok $n - the 6-DoF run's JSON NEES is the printed one ($jm)"
else
    echo "not ok $n - the 6-DoF run's JSON NEES ($jm) is not the printed one ($pm)"
fi
# the 6-DoF run's map and association against the truth: the surplus split into copies and false
# landmarks (the true count plus the copies plus the false ones is the map), and in its JSON
out=$(sed -n 's/.*map: \([0-9]*\) landmarks for \([0-9]*\) true, OSPA [0-9.]* m (c 1 m, p 2); \([0-9]*\) copies of a true landmark mapped before, \([0-9]*\) false.*/\1 \2 \3 \4/p' "$T/n3.out")
ar=$(sed -n 's/.*association of the heaviest particle against the truth: \([0-9.]*\) % right.*/\1/p' "$T/n3.out")
jc=$(sed -n 's/.*"association_right": \([0-9.]*\), "clutter_used": null, "map_copies": \([0-9]*\), "map_false": \([0-9]*\).*/\1 \2 \3/p' "$T/n3.json")
n=$((n + 1))
if [ -n "$out" ] && [ -n "$ar" ] && [ -n "$jc" ] && awk -v m="$out" -v a="$ar" -v j="$jc" 'BEGIN { split(m, x, " "); split(j, y, " ");
    exit !(x[1] <= x[2] + x[3] + x[4] && x[1] >= x[3] + x[4] && a > 50 && (a / 100 - y[1]) ^ 2 < 1e-6 && x[3] == y[2] && x[4] == y[3]) }'; then
    echo "ok $n - the 6-DoF run's map by what its landmarks stand for ($out; $ar % right), its JSON the same ($jc)"
else
    echo "not ok $n - the 6-DoF run's map and association ('$out', '$ar') and its JSON ('$jc')"
fi
# the planar run's map judged on its confirmed landmarks only (a drive with clutter, tentative
# landmarks at its end): the copies and false ones are landmarks of the map printed
"$BIN" sim --scenario planar-indoor --seed 1 --out "$T/pi.log" >/dev/null 2>&1
out=$("$BIN" run "$T/pi.log" --particles 10 --promote 3 2>&1 | sed -n 's/.*map: \([0-9]*\) landmarks for \([0-9]*\) true, OSPA [0-9.]* m (c 1 m, p 2); \([0-9]*\) copies of a true landmark mapped before, \([0-9]*\) false.*/\1 \2 \3 \4/p')
n=$((n + 1))
if [ -n "$out" ] && awk -v m="$out" 'BEGIN { split(m, x, " "); exit !(x[1] <= x[2] + x[3] + x[4] && x[1] >= x[3] + x[4] && x[4] > 0) }'; then
    echo "ok $n - the planar run's map by what its confirmed landmarks stand for ($out)"
else
    echo "not ok $n - the planar run's map split ('$out'): more copies and false landmarks than landmarks"
fi
# the 6-DoF bench's map split is the run's of the same seeds (copies and false ones in their own
# fields: the run above has copies and no false landmark)
"$BIN" bench --scenario 3d-noloop --filters lslam --particles 2 --runs 1 --quiet --json "$T/b3.json" >/dev/null 2>&1
"$BIN" run --scenario 3d-noloop --particles 2 --seed 1 --sim-seed 1 --json "$T/r3.json" >/dev/null 2>&1
bj=$(sed -n 's/.*"map_copies": \([0-9]*\)[.0-9]*, "map_false": \([0-9]*\)[.0-9]*.*/\1 \2/p' "$T/b3.json")
rj=$(sed -n 's/.*"map_copies": \([0-9]*\), "map_false": \([0-9]*\).*/\1 \2/p' "$T/r3.json")
n=$((n + 1))
if [ -n "$bj" ] && [ "$bj" = "$rj" ] && [ "${rj% *}" != "${rj#* }" ]; then
    echo "ok $n - the 6-DoF bench's copies and false landmarks are the run's ($bj)"
else
    echo "not ok $n - the 6-DoF bench's copies and false landmarks ('$bj') against the run's ('$rj')"
fi
# the 6-DoF association thresholds (3 degrees of freedom), the same refusal as the planar ones
expect 2 "run: --new must be >= the gate (14.16)" "$BIN" run --scenario 3d-noloop --particles 2 --new 5
expect 0 "map: [0-9]* landmarks for 161 true" "$BIN" run --scenario 3d-noloop --particles 2 --gate 16 --new 40
# the 6-DoF resampling threshold
expect 0 "resampling in 0 % of the scans" "$BIN" run --scenario 3d-noloop --particles 4 --ess 0
# the 6-DoF filter's own tuning: the bounded variant's slots and window, max_updates
expect 0 "max_updates: " "$BIN" run --scenario 3d-noloop --particles 2 --active 8 --window 10 --max-updates 3
expect 2 "--active: expected an integer in" "$BIN" run --scenario 3d-noloop --active 0
expect 2 "--max-updates: expected an integer in" "$BIN" bench --scenario 3d-noloop --runs 1 --max-updates 100000
# sampled association: on or off in both filters, 0 or 1 only
expect 0 "numeric faults 0" "$BIN" run --scenario 3d-noloop --particles 2 --sampled-assoc 0
expect 2 "--sampled-assoc: expected an integer in" "$BIN" run --scenario 3d-noloop --sampled-assoc 2
expect 0 "lslam " "$BIN" bench --scenario planar-paper --runs 1 --particles 2 --filters lslam --sampled-assoc 1 --quiet
expect 2 "--sampled-assoc: expected a non-negative integer" "$BIN" bench --scenario planar-paper --runs 1 --sampled-assoc -1
# the joint compatibility search: 0, 1 or 2 in both dimensions, its counters in the text and JSON
expect 0 "joint compatibility: [0-9]* searches" "$BIN" run --scenario 3d-noloop --particles 2 --joint 2
expect 2 "--joint: expected an integer in" "$BIN" run --scenario 3d-noloop --joint 3
# the 6-DoF filters' retirement: --retire reaches them; the counter printed and in the JSON alike
"$BIN" run --scenario 3d-noloop --particles 4 --retire 3 --json "$T/r3.json" >"$T/r3.out" 2>&1
pr=$(sed -n 's/.*retirement: \([0-9]*\) landmarks deleted as contradicted.*/\1/p' "$T/r3.out")
jr=$(sed -n 's/.*"retired": \([0-9]*\).*/\1/p' "$T/r3.json")
if [ -n "$pr" ] && [ "$pr" = "$jr" ] && [ "$pr" -gt 0 ]; then ok "6-DoF: --retire 3 retires ($pr), the JSON's counter the printed one"
else nok "6-DoF: --retire 3: printed '$pr', JSON '$jr'"; fi
"$BIN" run --scenario 3d-noloop --particles 4 --json "$T/r0.json" >"$T/r0.out" 2>&1
if ! grep -q "retirement:" "$T/r0.out" && grep -q '"retired": 0,' "$T/r0.json"; then ok "6-DoF: retirement off by default"
else nok "6-DoF: retirement without --retire"; fi
expect 2 "--retire-chi2: expected a number in" "$BIN" run --scenario 3d-noloop --retire-chi2 0
# the revisit registration: a 6-DoF option, its counters printed; refused for a planar run
expect 0 "revisit registration: [0-9]* particle scans registered to the old map, [0-9]* refused as ambiguous" "$BIN" run --scenario 3d-loop32 --particles 2 --revisit 4
expect 2 "--revisit: expected an integer in" "$BIN" run --scenario 3d-noloop --revisit 256
# the 3-D simulator's impairments: written and reported; the planar drive options refused
expect 0 "impairments: [0-9]* detections missed, [1-9][0-9]* false detections" "$BIN" sim --scenario 3d-noloop --clutter 1 --p-detect 0.9 --outliers 0.03,6 --out "$T/i3"
expect 2 "--laps does not apply to the 3-D scenario 3d-noloop (it takes --clutter, --p-detect, --miss-persist, --outliers)" "$BIN" sim --scenario 3d-noloop --laps 2 --out "$T/i3x"
# persistent misses in 3-D: the log's impairments comment says them after the others
"$BIN" sim --scenario 3d-noloop --p-detect 0.9 --miss-persist 0.7 --out "$T/mp3" >/dev/null 2>&1
grep -q "^# impairments clutter 0 p_detect 0.9 outliers 0,0 miss_persist 0.7$" "$T/mp3/log.txt" && ok "a 3-D log says its persistent misses" || nok "the 3-D log's impairments: $(grep '^# impairments' "$T/mp3/log.txt")"
expect 2 "--p-detect: expected a number in" "$BIN" bench --scenario 3d-noloop --runs 1 --p-detect 2
expect 0 "landmarks: in the heaviest" "$BIN" bench --scenario 3d-noloop --filters lslam --particles 2 --runs 1 --clutter 1
# the 6-DoF tentative landmarks: --promote reaches them (at least 1); the counters printed and in the JSON alike
expect 2 "--promote: expected an integer in" "$BIN" run --scenario 3d-noloop --promote 0
"$BIN" run "$T/i3/log.txt" --particles 2 --promote 3 --json "$T/p3.json" >"$T/p3.out" 2>&1
pp=$(sed -n 's/.*tentative landmarks: \([0-9]*\) confirmed, \([0-9]*\) deleted unconfirmed.*/\1 \2/p' "$T/p3.out")
jp=$(sed -n 's/.*"promoted": \([0-9]*\), "deleted": \([0-9]*\).*/\1 \2/p' "$T/p3.json")
if [ -n "$pp" ] && [ "$pp" = "$jp" ] && [ "${pp#* }" -gt 0 ]; then ok "6-DoF: --promote 3 confirms and deletes ($pp), the JSON's counters the printed ones"
else nok "6-DoF: --promote 3: printed '$pp', JSON '$jp'"; fi
# the 6-DoF negative evidence: the simulator's log gives its view (--delete-misses deletes more than
# the window alone), a log without it refuses --delete-misses by name until --view-range gives it;
# the view's options are the 6-DoF filters'
grep -q "^# view 120" "$T/i3/log.txt" && ok "a 3-D simulation's log gives its view" || nok "no '# view' line in the 3-D simulation's log"
"$BIN" run "$T/i3/log.txt" --particles 2 --promote 3 --delete-misses 3 --json "$T/d3.json" >"$T/d3.out" 2>&1
jd=$(sed -n 's/.*"promoted": \([0-9]*\), "deleted": \([0-9]*\).*/\2/p' "$T/d3.json")
if [ -n "$jd" ] && [ "$jd" -gt "${pp#* }" ] && grep -q "or missed in view in a row" "$T/d3.out"; then ok "6-DoF: --delete-misses 3 deletes more ($jd against ${pp#* })"
else nok "6-DoF: --delete-misses 3: deleted '$jd' against the window's '${pp#* }'"; fi
mkdir -p "$T/nv" && grep -v "^# view" "$T/i3/log.txt" >"$T/nv/log.txt"
expect 1 "delete_misses and p_detect need the sensor's view" "$BIN" run "$T/nv" --particles 2 --promote 3 --delete-misses 3
expect 0 "or missed in view in a row" "$BIN" run "$T/nv" --particles 2 --promote 3 --delete-misses 3 --view-range 4 --view-az-deg 120 --view-el-deg 120
expect 2 "--view-az-deg: expected a number in" "$BIN" run "$T/nv" --particles 2 --view-az-deg 400
expect 2 "--view-range does not apply to the planar filters" "$BIN" bench --scenario planar-paper --runs 1 --view-range 4
expect 2 "--view-yaw-deg does not apply to the planar filters" "$BIN" bench --scenario planar-paper --runs 1 --view-yaw-deg 180
# the view's centre direction: looking backwards (where the airplane has been), the sensor's
# tentative landmarks are deleted fewer than looking ahead; the log's '# view AZ EL YAW PITCH'
# as the option
"$BIN" run "$T/nv" --particles 2 --promote 3 --delete-misses 3 --view-range 4 --view-az-deg 120 --view-el-deg 120 --view-yaw-deg 180 --json "$T/vb.json" >/dev/null 2>&1
jb=$(sed -n 's/.*"promoted": \([0-9]*\), "deleted": \([0-9]*\).*/\2/p' "$T/vb.json")
mkdir -p "$T/vy" && sed '/^# view/s/$/ 180 0/' "$T/i3/log.txt" >"$T/vy/log.txt"
"$BIN" run "$T/vy" --particles 2 --promote 3 --delete-misses 3 --json "$T/vy.json" >/dev/null 2>&1
jy=$(sed -n 's/.*"promoted": \([0-9]*\), "deleted": \([0-9]*\).*/\2/p' "$T/vy.json")
if [ -n "$jb" ] && [ -n "$jd" ] && [ "$jb" -lt "$jd" ] && [ "$jy" = "$jb" ] && grep -q "^# view 120.* 180 0$" "$T/vy/log.txt"; then ok "6-DoF: a view looking backwards deletes $jb (ahead: $jd), from the option and from the log alike"
else nok "6-DoF: the view looking backwards: deleted '$jb' (option), '$jy' (log) against '$jd' ahead"; fi
# the misses in the weights: a detection probability below 1, and in 6-DoF only with the view
expect 2 "--weigh-misses: expected a number in" "$BIN" run "$T/nv" --particles 2 --weigh-misses 1
expect 1 "delete_misses and p_detect need the sensor's view" "$BIN" run "$T/nv" --particles 2 --weigh-misses 0.6
expect 0 "landmarks: in the heaviest" "$BIN" bench --scenario 3d-noloop --filters lslam --particles 2 --runs 1 --weigh-misses 0.6
# the misses in the weights say they are on, in the text and the JSON (planar), in the text (6-DoF)
expect 0 "misses in the weights: p_detect 0.9, after a miss 0.25" "$BIN" run "$T/pi.log" --particles 2 --weigh-misses 0.9 --redetect 0.25 --json "$T/wm.json"
expect 0 '"p_detect": 0.9, "p_redetect": 0.25' cat "$T/wm.json"
expect 0 "misses in the weights: p_detect 0.6, after a miss 0.6" "$BIN" run --scenario 3d-noloop --particles 2 --weigh-misses 0.6 --json "$T/wm3.json"
expect 0 '"p_detect": 0.6, "p_redetect": 0}' cat "$T/wm3.json"
expect 2 "--redetect: expected a number in" "$BIN" run --scenario 3d-noloop --particles 2 --weigh-misses 0.6 --redetect 1
expect 0 "lslam " "$BIN" bench --scenario planar-paper --filters lslam --particles 2 --runs 1 --weigh-misses 0.6
expect 2 "--joint: expected an integer in" "$BIN" bench --scenario planar-paper --runs 1 --joint 3
"$BIN" sim --scenario planar-indoor --seed 2 --out "$T/jc" >/dev/null 2>&1
expect 0 "joint compatibility: [1-9][0-9]* searches, [0-9]* observations left" "$BIN" run "$T/jc/log.txt" --particles 4 --joint 1 --json "$T/jc.json"
"$BIN" run "$T/jc/log.txt" --particles 4 --joint 1 --json "$T/jc.json" >"$T/jc.out" 2>&1
pt=$(sed -n 's/.*joint compatibility: \([0-9]*\) searches, \([0-9]*\) observations left without their candidates, \([0-9]*\) cut short.*/\1 \2 \3/p' "$T/jc.out")
jt=$(sed -n 's/.*"joint_runs": \([0-9]*\), "joint_unpaired": \([0-9]*\), "joint_cut": \([0-9]*\).*/\1 \2 \3/p' "$T/jc.json")
n=$((n + 1))
if [ -n "$pt" ] && [ "$pt" = "$jt" ] && [ "${pt#* }" != "0 0" ]; then
    echo "ok $n - the joint search's counters in the JSON are the printed ones ($jt)"
else
    echo "not ok $n - the joint search's JSON counters ($jt) are not the printed ones ($pt)"
fi
# retirement: the simulated log recommends it (# retire 5); its counter printed and in the JSON
# alike; --retire 0 turns it off (nothing retired, no line)
grep -q '^# retire 5$' "$T/jc/log.txt" && ok "a simulated log recommends retirement (# retire 5)" || nok "no '# retire 5' in the simulated log"
pr=$(sed -n 's/.*retirement: \([0-9]*\) confirmed landmarks deleted as contradicted.*/\1/p' "$T/jc.out")
jr=$(sed -n 's/.*"retired": \([0-9]*\).*/\1/p' "$T/jc.json")
if [ -n "$pr" ] && [ "$pr" = "$jr" ] && [ "$pr" -gt 0 ]; then ok "retirement's counter in the JSON is the printed one ($jr)"
else nok "retirement's JSON counter ($jr) is not the printed one ($pr)"; fi
"$BIN" run "$T/jc/log.txt" --particles 4 --joint 1 --retire 0 --json "$T/jc0.json" >"$T/jc0.out" 2>&1
if ! grep -q "retirement:" "$T/jc0.out" && grep -q '"retired": 0,' "$T/jc0.json"; then ok "--retire 0: nothing retired"
else nok "--retire 0 still retires"; fi
expect 2 "--retire: expected an integer in" "$BIN" run "$T/jc/log.txt" --retire 256
expect 2 "--revisit does not apply to the planar filters" "$BIN" run "$T/jc/log.txt" --particles 2 --revisit 4
expect 2 "--retire-chi2: expected a number in" "$BIN" run "$T/jc/log.txt" --retire-chi2 0
"$BIN" run "$T/jc/log.txt" --particles 4 >"$T/jc0.out" 2>&1
n=$((n + 1))
if grep -q "joint compatibility" "$T/jc0.out"; then echo "not ok $n - the joint search ran while off"; else echo "ok $n - off by default: no joint search"; fi
expect 2 "a 3-D scenario simulated in memory" "$BIN" run --scenario planar-paper
expect 2 "--sim-seed applies to a simulated scenario only" "$BIN" run --dataset starry-night --sim-seed 2
expect 2 "does not apply to the 3-D scenario 3d-loop32" "$BIN" sim --scenario 3d-loop32 --laps 2 --out /tmp/lslam-cli-never
expect 2 "the 6-DoF filters built so far" "$BIN" bench --scenario 3d-noloop --filters lslam-paper
expect 2 "does not apply to 3d-noloop (a planar option)" "$BIN" bench --scenario 3d-noloop --sweep
mkdir -p "$T/bad3" && printf '# lslam-log3 1\n# vehicle boat\n' >"$T/bad3/log.txt"
expect 1 "log.txt:2: expected one '# vehicle airplane|rigid'" "$BIN" run "$T/bad3"
expect 1 "log.txt:2: expected one '# vehicle airplane|rigid'" "$BIN" convert --log "$T/bad3" --events "$T/x3.bin"
"$BIN" sim --scenario 3d-noloop --out "$T/ok3" >/dev/null
expect 2 "is a 6-DoF drive: give --lcm F.lcmlog and/or --events F (its controls travel over LCM, not CAN: no --can)" "$BIN" convert --log "$T/ok3" --can "$T/x.log" --lcm "$T/x.lcmlog"
expect 2 "is a 6-DoF drive: give --lcm F.lcmlog and/or --events F" "$BIN" convert --log "$T/ok3"
expect 1 "cannot write /proc/nope/x3.lcmlog" "$BIN" convert --log "$T/ok3" --lcm /proc/nope/x3.lcmlog
expect 0 "wrote $T/x3.bin (the 6-DoF drive for the firmware test image: 201 steps" "$BIN" convert --log "$T/ok3" --events "$T/x3.bin"
expect 1 "cannot write /proc/nope" "$BIN" convert --log "$T/ok3" --events /proc/nope/x3.bin
expect 2 "expected an integer in" "$BIN" run --dataset starry-night --particles 0
expect 2 "does not apply to starry-night" "$BIN" run --dataset starry-night --slip 0.1
expect 2 "is not auto, reference or raw" "$BIN" run --dataset victoria-park --detections guess
expect 2 "needs a simulated scenario" "$BIN" bench --scenario car-park --sweep
expect 2 "give 'RANGE_M,BEARING_DEG'" "$BIN" run --batch-noise 0.3 x
expect 2 "give 'RANGE_M,BEARING_DEG'" "$BIN" run --batch-noise -1,3 x
expect 2 "give 'RANGE_M,BEARING_DEG'" "$BIN" bench --batch-noise 0.3,0
if [ -d "${LSLAM_DATA:-data}/victoria_park" ]; then
    expect 0 "found" "$BIN" detect --scans 50
else
    n=$((n + 1)); echo "ok $n - detect # SKIP no data root at ${LSLAM_DATA:-data}"
fi
expect 1 "No such file" "$BIN" run /nonexistent
expect 2 "unknown option" "$BIN" sim --out "$T/x" --colour red
expect 2 "unknown scenario" "$BIN" sim --out "$T/x" --scenario moon
expect 2 "needs a value" "$BIN" bench --runs
expect 2 "expected a non-negative integer" "$BIN" bench --runs -3
expect 2 "unknown or too many filters" "$BIN" bench --filters lslam,kalman
"$BIN" sim --laps 1 --out "$T/ok" >/dev/null
expect 2 "must be >= the gate" "$BIN" run --gate 20 --new 10 "$T/ok"
# the simulated drive's laser and odometry options: refused out of range or where they cannot apply,
# and in effect when given (the header's sensor line, 9 odometry samples before every scan, every
# observation inside the range and the field of view, up to 5 sigma of the noise (0.1 m, 1 deg),
# and some beyond the default 120 deg one)
expect 2 "expected a number in \[1, 360\]" "$BIN" sim --out "$T/x" --fov-deg 400
expect 2 "expected an integer in \[1, 1000\]" "$BIN" sim --out "$T/x" --odometry-per-scan 0
expect 2 "expected a number in \[1, 1000\]" "$BIN" bench --laser-range 0.5
expect 2 "applies to a simulated drive, not to the dataset car-park" "$BIN" bench --scenario car-park --fov-deg 180
expect 2 "does not apply to the 3-D scenario 3d-noloop" "$BIN" bench --scenario 3d-noloop --odometry-per-scan 9
expect 2 "does not apply to the 3-D scenario 3d-loop32" "$BIN" sim --scenario 3d-loop32 --fov-deg 90 --out "$T/x"
"$BIN" sim --laps 1 --fov-deg 180 --laser-range 20 --odometry-per-scan 9 --out "$T/fov" >/dev/null
n=$((n + 1))
if grep -q '^# sensor 20 3.14159265$' "$T/fov/log.txt" &&
    awk '$1 == "C" { c++ } $1 == "O" { if (c != 9) bad = 1; c = 0; scans++
             for (i = 4; i + 2 <= NF; i += 3) { b = $(i + 1) < 0 ? -$(i + 1) : $(i + 1)
                 if ($i > 20.5 || b > 1.6581) bad = 1; if (b > 1.2) wide = 1 } }
         END { exit bad || !wide || scans < 100 }' "$T/fov/log.txt"; then
    echo "ok $n - sim --fov-deg 180 --laser-range 20 --odometry-per-scan 9 takes effect"
else
    echo "not ok $n - sim --fov-deg 180 --laser-range 20 --odometry-per-scan 9: $(sed -n 6p "$T/fov/log.txt")"
fi
mkdir -p "$T/bad"
printf '# lslam-log 1\nC 0 1 0\nC 10 1\n' >"$T/bad/log.txt"
expect 1 "log.txt:3: a control line" "$BIN" run "$T/bad"
printf '# lslam-log 1\nC 0 1 0\nO 5 1 nan 0 -\n' >"$T/bad/log.txt"
expect 1 "log.txt:3: observation: expected finite range" "$BIN" run "$T/bad"
printf '# lslam-log 1\nC 5 1 0\nC 4 1 0\n' >"$T/bad/log.txt"
expect 1 "log.txt:3: time goes backwards" "$BIN" run "$T/bad"
expect 1 "cannot create" "$BIN" sim --out /proc/nope/x
sed 's/^# car .*/# car 0.05 0 0 0/' "$T/ok/log.txt" >"$T/bad/log.txt"
expect 1 "parameter vehicle.L_m = 0.05: must be > 0.1" "$BIN" run "$T/bad"
mkdir -p "$T/notruth"
cp "$T/ok/log.txt" "$T/notruth/"
expect 0 "not measured - the log has no ground truth" "$BIN" run "$T/notruth"
out=$("$BIN" run "$T/notruth" 2>&1)
n=$((n + 1))
if printf '%s' "$out" | grep -qi "nan"; then echo "not ok $n - a log without truth prints no nan: $out"; else echo "ok $n - a log without truth prints no nan"; fi
expect 2 "unexpected argument 'foo'" "$BIN" sizes foo
expect 0 "usage: lslam sizes" "$BIN" sizes --help
expect 2 "unexpected argument 'foo'" "$BIN" detect foo
expect 2 "unexpected argument 'foo'" "$BIN" demo foo
expect 2 "unexpected argument 'foo'" "$BIN" bench foo
# convert / replay: bad logs are refused with FILE:LINE, refused inputs make the run fail
printf '(1.000000) can0 025#0000000010000000\nthis is not a frame\n' >"$T/bad.log"
"$BIN" convert --can "$T/ok.log" --lcm "$T/ok.lcmlog" "$T/ok" >/dev/null 2>&1
expect 1 "bad.log:2: expected '(seconds.microseconds)' first" "$BIN" replay --can "$T/bad.log" --lcm "$T/ok.lcmlog" --config car-park
printf '(1.000000) can0 7AB#00\n' >"$T/unknown.log"
expect 1 "unknown.log: no odometry sample in its 1 CAN frames (1 of other units' ids" "$BIN" replay --can "$T/unknown.log" --lcm "$T/ok.lcmlog" --config car-park
expect 1 "cannot read /nonexistent.log" "$BIN" replay --can /nonexistent.log --lcm "$T/ok.lcmlog"
expect 2 "give --can F.log and --lcm F.lcmlog" "$BIN" replay --can "$T/ok.log"
# an LCM log alone: a 6-DoF drive's, or said what it is
expect 2 "ok.lcmlog does not begin with a 6-DoF drive's settings: a planar drive's LCM log needs its CAN log too" "$BIN" replay --lcm "$T/ok.lcmlog"
: >"$T/empty.lcmlog"
expect 1 "empty.lcmlog: empty: no LCM event in it" "$BIN" replay --lcm "$T/empty.lcmlog"
printf 'not an event log at all, just some bytes\n' >"$T/junk.lcmlog"
expect 1 "junk.lcmlog: not an LCM event log (no whole event in its" "$BIN" replay --lcm "$T/junk.lcmlog"
expect 1 "cannot read $T/nope.lcmlog" "$BIN" replay --lcm "$T/nope.lcmlog"
expect 1 "data/nope.conf" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.lcmlog" --config nope
expect 0 "replayed\|filter lslam" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.lcmlog" --config car-park
# the logs as a user meets them: nothing is replayed silently from input it could not use
# (a CAN log whose first line is no frame, the two files swapped, empty files, bytes that are no
# LCM log, an LCM log cut short - replayed up to the cut, and the run fails)
{ echo "# a note"; cat "$T/ok.log"; } >"$T/note.log"
expect 1 "note.log:1: expected '(seconds.microseconds)' first" "$BIN" replay --can "$T/note.log" --lcm "$T/ok.lcmlog"
expect 1 "ok.lcmlog:1: expected '(seconds.microseconds)' first" "$BIN" replay --can "$T/ok.lcmlog" --lcm "$T/ok.lcmlog"
expect 1 "ok.log: not an LCM event log (no whole event in its" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.log"
expect 1 "ok.log: not an LCM event log" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.log" --config car-park
: >"$T/empty"
expect 1 "empty: no CAN frame in it" "$BIN" replay --can "$T/empty" --lcm "$T/ok.lcmlog"
expect 1 "empty: empty: no LCM event in it" "$BIN" replay --can "$T/ok.log" --lcm "$T/empty" --config car-park
head -c 5000 /dev/urandom >"$T/random.lcmlog"
expect 1 "random.lcmlog: not an LCM event log" "$BIN" replay --can "$T/ok.log" --lcm "$T/random.lcmlog" --config car-park
sz=$(wc -c <"$T/ok.lcmlog")
head -c $((sz / 3 + 37)) "$T/ok.lcmlog" >"$T/cut.lcmlog"
expect 1 "cut.lcmlog: offset [0-9]*: the log is cut short or damaged there" "$BIN" replay --can "$T/ok.log" --lcm "$T/cut.lcmlog"
expect 1 "filter lslam, 20 particles, 1[0-9][0-9] scans" "$BIN" replay --can "$T/ok.log" --lcm "$T/cut.lcmlog"
# a candump log cut inside its last line (candump killed): replayed up to it, said, exit 1
head -c $(( $(wc -c <"$T/ok.log") / 2 + 7 )) "$T/ok.log" >"$T/cutcan.log"
expect 1 "cutcan.log:[0-9]*: the log ends inside this line (cut short): replayed up to it" "$BIN" replay --can "$T/cutcan.log" --lcm "$T/ok.lcmlog"
expect 1 "^filter lslam, 20 particles, [0-9]* scans" "$BIN" replay --can "$T/cutcan.log" --lcm "$T/ok.lcmlog"
# both logs cut: both cuts said
expect 1 "cutcan.log:[0-9]*: the log ends inside this line (cut short): replayed up to it" "$BIN" replay --can "$T/cutcan.log" --lcm "$T/cut.lcmlog"
expect 1 "cut.lcmlog: offset [0-9]*: the log is cut short" "$BIN" replay --can "$T/cutcan.log" --lcm "$T/cut.lcmlog"
# a replay has no truth: no map or association figures printed against it
n=$((n + 1))
if "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.lcmlog" 2>&1 | grep -q "landmarks for 0 true\|OSPA"; then
    echo "not ok $n - a replay prints truth figures it has no truth for"
else
    echo "ok $n - a replay prints no truth figures"
fi
# --trace: one line a scan after its header, the particle set's figures within their bounds
# (survivors all N where nothing was resampled, fewer somewhere it was), its NEES column the
# one the run's JSON averages; the same for a 6-DoF run
trace_ok() { # TRACE SCANS PARTICLES WHAT
    n=$((n + 1))
    if [ "$(head -n 1 "$1")" = "# t_s n_obs matched new ignored ess resampled survivors spread_deg nees" ] &&
        [ "$(($(wc -l <"$1") - 1))" -eq "$2" ] &&
        awk -v N="$3" 'NR > 1 { if (NF != 10 || $8 < 1 || $8 > N || $6 < 0.999 || $6 > N + 0.001 || $9 < 0 ||
                               ($7 == 0 && $8 != N)) bad = 1; if ($7 == 1 && $8 < N) cut = 1 }
                       END { exit !(bad == 0 && cut == 1) }' "$1"; then
        echo "ok $n - $4: the trace's lines and bounds"
    else
        echo "not ok $n - $4: the trace $1 has the wrong lines or figures out of bounds"
    fi
}
"$BIN" run --particles 12 --trajectory "$T/tr.tum" --trace "$T/tr.txt" --json "$T/tr.json" "$T/ok" >/dev/null 2>&1
trace_ok "$T/tr.txt" "$(wc -l <"$T/tr.tum")" 12 "a planar run" # a planar TUM line per scan
n=$((n + 1))
m=$(awk 'NR > 1 && $10 != "nan" { s += $10; k++ } END { if (k) printf "%.4g", s / k }' "$T/tr.txt")
j=$(sed -n 's/.*"nees_position": *\([0-9.eE+-]*\).*/\1/p' "$T/tr.json" | head -n 1)
if [ -n "$m" ] && awk -v a="$m" -v b="$j" 'BEGIN { exit !(b > 0 && (a - b) / b < 1e-3 && (b - a) / b < 1e-3) }'; then
    echo "ok $n - the trace's NEES averages to the run's ($m, $j)"
else
    echo "not ok $n - the trace's NEES mean $m is not the run's $j"
fi
n=$((n + 1)) # the observations' columns add up to the run's counters
c=$(awk 'NR > 1 { m += $3; w += $4; g += $5 } END { printf "%d %d %d", m, w, g }' "$T/tr.txt")
j=$(for k in matched new_landmarks ignored; do grep -o "\"$k\": *[0-9]*" "$T/tr.json" | sed 's/.*: *//'; done | paste -sd ' ' -)
if [ -n "$c" ] && [ "$c" = "$j" ]; then echo "ok $n - the trace's matched, new, ignored add up to the run's ($c)"; else echo "not ok $n - the trace's columns sum to $c, the run's counters $j"; fi
"$BIN" run --trace "$T/trn.txt" "$T/notruth" >/dev/null 2>&1
n=$((n + 1))
if [ "$(wc -l <"$T/trn.txt")" -gt 10 ] && awk 'NR > 1 && $10 != "nan" { bad = 1 } END { exit bad }' "$T/trn.txt"; then
    echo "ok $n - a log without truth: the trace's NEES is nan at every scan"
else
    echo "not ok $n - a log without truth: the trace $T/trn.txt has a NEES"
fi
# where one particle took the set (survivors 1) every particle is its copy: no spread about the
# estimate (6-DoF: up to the rounding of the angle between equal rotations)
one_ok() { # TRACE WHAT
    n=$((n + 1))
    if awk 'NR > 1 && $8 == 1 { k++; if ($9 > 0.05) bad = 1 } END { exit !(k > 5 && bad == 0) }' "$1"; then
        echo "ok $n - $2: no spread where one particle took the set"
    else
        echo "not ok $n - $2: a spread where one particle took the set, or no such scan ($1)"
    fi
}
"$BIN" run --particles 2 --ess 1 --trace "$T/tr1.txt" "$T/ok" >/dev/null 2>&1
one_ok "$T/tr1.txt" "a planar run"
"$BIN" run --scenario 3d-noloop --particles 2 --ess 1 --trace "$T/tr31.txt" >/dev/null 2>&1
one_ok "$T/tr31.txt" "a 6-DoF run"
"$BIN" run --scenario 3d-noloop --particles 10 --trajectory "$T/tr3.tum" --trace "$T/tr3.txt" >/dev/null 2>&1
# a 6-DoF TUM line per step: the drive's first step has no scan
trace_ok "$T/tr3.txt" "$(($(wc -l <"$T/tr3.tum") - 1))" 10 "a 6-DoF run"
expect 1 "cannot write" "$BIN" run --trace "$T/nodir/x.txt" "$T/ok"
expect 1 "cannot write" "$BIN" run --scenario 3d-noloop --trace "$T/nodir/x.txt"
# the band's new landmarks: off by default; --band-new starts some, counted in the text and the
# JSON alike (and no longer among the ignored); a log that recommends it ('# band K SEP') runs
# with it as with the options, and its converted drive replays with it: the run's trajectory bit
# for bit
if ! grep -q "the band's new landmarks" "$T/jc0.out"; then ok "the band's new landmarks off by default"
else nok "the band's new landmarks on without --band-new"; fi
"$BIN" run "$T/ok" --particles 4 --gate 9.21 --new 30 --band-new 5 --band-sep 0.2 --json "$T/bn.json" >"$T/bn.out" 2>&1
"$BIN" run "$T/ok" --particles 4 --gate 9.21 --new 30 --json "$T/bn0.json" >/dev/null 2>&1
pb=$(sed -n "s/.*the band's new landmarks (fresh within 5 scans, 0.2 m apart): \([0-9]*\) started$/\1/p" "$T/bn.out")
jb=$(sed -n 's/.*"band_started": \([0-9]*\).*/\1/p' "$T/bn.json")
ib=$(sed -n 's/.*"ignored": \([0-9]*\).*/\1/p' "$T/bn.json")
i0=$(sed -n 's/.*"ignored": \([0-9]*\).*/\1/p' "$T/bn0.json")
if [ -n "$pb" ] && [ "$pb" = "$jb" ] && [ "$pb" -gt 0 ] && [ "$ib" -lt "$i0" ] && grep -q '"band_started": 0}' "$T/bn0.json"; then
    ok "--band-new 5: $pb band observations started landmarks, the JSON's counter the printed one, ignored $i0 -> $ib"
else nok "--band-new 5: printed '$pb', JSON '$jb', ignored '$i0' -> '$ib'"; fi
expect 2 "--band-new: expected an integer in" "$BIN" run "$T/ok" --band-new 256
# a separation alone turns nothing on: refused, as in a file; on and nothing started is said so
expect 2 "--band-sep is for the band's new landmarks: give --band-new K too" "$BIN" run "$T/ok" --band-sep 0.3
expect 2 "--band-sep with --band-new 0: the band's new landmarks are off" "$BIN" run "$T/ok" --band-new 0 --band-sep 0.3
expect 2 "--band-sep is for the band's new landmarks" "$BIN" run --scenario 3d-noloop --band-sep 0.3
expect 0 "the band's new landmarks (fresh within 5 scans, 0.5 m apart): 0 started" "$BIN" run "$T/ok" --particles 2 --band-new 5
# ... in 6-DoF too: the printed and the JSON counter, nothing started while off
"$BIN" run --scenario 3d-noloop --particles 4 --new 30 --band-new 5 --band-sep 0 --json "$T/bn3.json" >"$T/bn3.out" 2>&1
"$BIN" run --scenario 3d-noloop --particles 4 --new 30 --json "$T/bn30.json" >"$T/bn30.out" 2>&1
p3=$(sed -n "s/.*the band's new landmarks (fresh within 5 scans, 0 m apart): \([0-9]*\) started$/\1/p" "$T/bn3.out")
j3=$(sed -n 's/.*"band_started": \([0-9]*\).*/\1/p' "$T/bn3.json")
if [ -n "$p3" ] && [ "$p3" = "$j3" ] && [ "$p3" -gt 0 ] && grep -q '"band_started": 0,' "$T/bn30.json" && ! grep -q "band's new" "$T/bn30.out"; then
    ok "6-DoF --band-new 5: $p3 band points started landmarks, the JSON's counter the printed one; none while off"
else nok "6-DoF --band-new 5: printed '$p3', JSON '$j3'"; fi
expect 2 "--band-sep: expected a number in" "$BIN" run "$T/ok" --band-sep -1
mkdir -p "$T/bl"
sed 's/^# association .*$/# association 9.21 30\n# band 5 0.2/' "$T/ok/log.txt" >"$T/bl/log.txt"
"$BIN" run "$T/bl" --particles 4 --trajectory "$T/bl.tum" --json "$T/bl.json" >/dev/null 2>&1
jl=$(sed -n 's/.*"band_started": \([0-9]*\).*/\1/p' "$T/bl.json")
if grep -q '^# band 5 0.2$' "$T/bl/log.txt" && [ "$jl" = "$jb" ]; then ok "a log's '# band 5 0.2' runs as --band-new 5 --band-sep 0.2 ($jl)"
else nok "a log's '# band 5 0.2': $jl band observations started against $jb with the options"; fi
"$BIN" convert --can "$T/bl.log" --lcm "$T/bl.lcmlog" "$T/bl" >/dev/null 2>&1
expect 0 "config: the log's own" "$BIN" replay --can "$T/bl.log" --lcm "$T/bl.lcmlog" --particles 4 --trajectory "$T/blr.tum"
expect 0 "the band's new landmarks (fresh within 5 scans, 0.2 m apart): $jb started" "$BIN" replay --can "$T/bl.log" --lcm "$T/bl.lcmlog" --particles 4
same "$T/bl.tum" "$T/blr.tum"
# the drive's own settings travel in its LCM log: the replay without --config is lslam run's
# trajectory bit for bit, and says which settings it used
"$BIN" run --trajectory "$T/run.tum" --trace "$T/run.tr" "$T/ok" >/dev/null 2>&1
expect 0 "config: the log's own (drive_t from $T/ok)" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.lcmlog" --trajectory "$T/rep.tum" --trace "$T/rep.tr"
same "$T/run.tum" "$T/rep.tum"
# ... and its trace the run's particle set at every scan, but the NEES (no truth in the logs)
n=$((n + 1))
if [ "$(wc -l <"$T/run.tr")" -gt 100 ] && [ "$(cut -d' ' -f1-9 "$T/run.tr" | md5sum)" = "$(cut -d' ' -f1-9 "$T/rep.tr" | md5sum)" ] &&
    awk 'NR > 1 && $10 != "nan" { bad = 1 } END { exit bad }' "$T/rep.tr"; then
    echo "ok $n - a planar replay's trace: the direct run's particle set at every scan, no NEES"
else
    echo "not ok $n - the planar replay's trace differs from the direct run's"
fi
expect 1 "cannot write" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.lcmlog" --trace "$T/nodir/x.txt"
# another unit's frame on the bus is counted and passed by: the same run, exit 0
{ head -n 100 "$T/ok.log"; echo "(1.000000) can0 7AB#0011"; sed -n '101,$p' "$T/ok.log"; } >"$T/foreign.log"
expect 0 "1 of other units (ids not in data/vehicle.dbc: 1 standard" "$BIN" replay --can "$T/foreign.log" --lcm "$T/ok.lcmlog" --trajectory "$T/foreign.tum"
same "$T/run.tum" "$T/foreign.tum"
# a log without drive settings (its first event cut off) is refused with what to give
first=$(od -An -tu1 -j20 -N8 "$T/ok.lcmlog" | awk '{ print 28 + (($1*256+$2)*256+$3)*256+$4 + (($5*256+$6)*256+$7)*256+$8 }')
tail -c +$((first + 1)) "$T/ok.lcmlog" >"$T/nodrive.lcmlog"
expect 1 "nodrive.lcmlog carries no drive settings.*give --config NAME|FILE" "$BIN" replay --can "$T/ok.log" --lcm "$T/nodrive.lcmlog"
expect 0 "config: .*data/planar-paper.conf (--config; a dataset's settings)" "$BIN" replay --can "$T/ok.log" --lcm "$T/nodrive.lcmlog" --config planar-paper --trajectory "$T/pp.tum"
same "$T/run.tum" "$T/pp.tum"
# --config: a name or a file, in replay as in live; the live process's own file too
cp data/planar-paper.conf "$T/mine.conf"
expect 0 "config: $T/mine.conf (--config; a dataset's settings)" "$BIN" replay --can "$T/ok.log" --lcm "$T/nodrive.lcmlog" --config "$T/mine.conf"
expect 0 "config: .*data/live.conf (--config; a live configuration)" "$BIN" replay --can "$T/ok.log" --lcm "$T/nodrive.lcmlog" --config live
expect 0 "trees, lslam, 20 particles, seed 1, start 0,0,0, window 50 ms, max_updates 10" "$BIN" replay --can "$T/ok.log" --lcm "$T/nodrive.lcmlog" --config live
expect 1 "cannot read $T/nope.conf" "$BIN" replay --can "$T/ok.log" --lcm "$T/nodrive.lcmlog" --config "$T/nope.conf"
# --json without truth (a replay has none): the errors are null, the run's figures are there
expect 0 "filter lslam" "$BIN" replay --can "$T/ok.log" --lcm "$T/ok.lcmlog" --config planar-paper --json "$T/r.json"
expect 0 '"std": null.*"steps": [1-9]' cat "$T/r.json"
expect 2 "give --can F.log and --lcm F.lcmlog, and --dataset NAME or --log DIR" "$BIN" convert --can "$T/x.log"
expect 0 "wrote" "$BIN" convert --log "$T/ok" --can "$T/ok2.log" --lcm "$T/ok2.lcmlog"
# a convert that fails half-way leaves no half-written file behind
sed '0,/^C \([0-9]*\) [^ ]* /s//C \1 60 /' "$T/ok/log.txt" >"$T/bad/log.txt"
expect 1 "outside data/vehicle.dbc's ranges" "$BIN" convert --log "$T/bad" --can "$T/half.log" --lcm "$T/half.lcmlog"
n=$((n + 1))
if [ -e "$T/half.log" ] || [ -e "$T/half.lcmlog" ]; then echo "not ok $n - a failed convert left its outputs"; else echo "ok $n - a failed convert leaves no output"; fi
# a speed no car drives: refused by the core's limit, named, the run fails
sed '0,/^C \([0-9]*\) [^ ]* /s//C \1 1e30 /' "$T/ok/log.txt" >"$T/bad/log.txt"
expect 1 "value beyond its physical limit (speed 1e+30 m/s" "$BIN" run "$T/bad"
# a repeated odometry record (the same sample twice): counted, the run goes on (it stopped it)
awk '/^C / && !d && NR > 20 { print; d = 1 } { print }' "$T/ok/log.txt" >"$T/bad/log.txt"
expect 0 "1 repeated records (the same sample again) skipped" "$BIN" run "$T/bad"
# a log with truth: the heading error and the aligned error beside the raw one; the JSON's std over
# the scans that have a true pose only (a truth file for the first scans: it took the others as
# (0, 0))
cp "$T/ok/log.txt" "$T/bad/log.txt"
head -n 600 "$T/ok/truth.txt" >"$T/bad/truth.txt"
expect 0 "heading error: mean [0-9.]* deg, max [0-9.]* deg; position error with the path aligned to the truth: mean" "$BIN" run --json "$T/bad.json" "$T/bad"
cp "$T/ok/landmarks.txt" "$T/bad/"
expect 0 "feature error: mean [0-9.]* m over [0-9]* observed landmarks (0 not mapped within 5 m); with the path's alignment to the truth applied to the map: [0-9.]* m" "$BIN" run "$T/bad"
rm -f "$T/bad/landmarks.txt"
n=$((n + 1))
sd=$(sed -n 's/.*"position_error_m": {"mean": [-0-9.e+]*, "std": \([-0-9.e+]*\), "max": \([-0-9.e+]*\).*/\1 \2/p' "$T/bad.json")
if [ -n "$sd" ] && awk -v s="${sd% *}" -v m="${sd#* }" 'BEGIN { exit !(s < m) }'; then
    echo "ok $n - the JSON's std ($sd: std, max) is over the scans with truth"
else
    echo "not ok $n - the JSON's std and max: '$sd'"
fi
rm -f "$T/bad/truth.txt"
# a clock that jumps by an hour: the run goes on, says so, exits 1
awk '/^[CO] / { k++; if (k > 300) $2 = sprintf("%d", $2 + 3600000000) } { print }' "$T/ok/log.txt" >"$T/bad/log.txt"
expect 1 "1 gaps longer than 1000 ms" "$BIN" run "$T/bad"
# maps on disk: a run's best map saved, shown, imported back from its text to the same bytes; a
# run started on it localises (no new landmark); a bad map file or --localise alone refused
expect 0 "landmarks in the best map" "$BIN" run --save-map "$T/ok.map" "$T/ok"
expect 0 "planar, [0-9]* landmarks" "$BIN" map show "$T/ok.map"
"$BIN" map show "$T/ok.map" | tail -n +3 >"$T/ok.map.txt"
expect 0 "wrote $T/again.map: [0-9]* planar landmarks" "$BIN" map import "$T/ok.map.txt" "$T/again.map"
same "$T/ok.map" "$T/again.map"
expect 0 '"dimension": 2, "landmarks": [0-9]*, "tentative": 0' "$BIN" map show --json "$T/ok.map"
expect 0 "counters: matched [0-9]*, new 0," "$BIN" run --map "$T/ok.map" --localise "$T/ok"
expect 2 "--localise needs --map F or --resume F" "$BIN" run --localise "$T/ok"
head -c 100 "$T/ok.map" >"$T/cut.map"
expect 1 "cut.map: not a map this build reads: " "$BIN" run --map "$T/cut.map" "$T/ok"
expect 1 "cut.map: not a map this build reads: " "$BIN" map show "$T/cut.map"
expect 1 "the filter cannot start on the map: lslam-paper keeps no map to start from" "$BIN" run --filter lslam-paper --map "$T/ok.map" "$T/ok"
printf '1 2\n3 4 5 6\n' >"$T/bad.txt"
expect 1 "bad.txt:2: expected 'x y', 'id x y Pxx Pxy Pyy confirmed sightings' (planar), 'x y z'" "$BIN" map import "$T/bad.txt" "$T/bad.map"
printf '1 2\n3 4 5\n' >"$T/bad.txt"
expect 1 "bad.txt:2: a line of the other dimension than the lines before it" "$BIN" map import "$T/bad.txt" "$T/bad.map"
printf '1 1 2 0.1 0 0.1 1 -3\n' >"$T/bad.txt"
expect 1 "bad.txt:1: an id and the sightings are whole numbers" "$BIN" map import "$T/bad.txt" "$T/bad.map"
expect 1 "the filter cannot start on the map: .*dimension" "$BIN" run --scenario 3d-noloop --particles 2 --map "$T/ok.map"
# a run stopped and resumed: the checkpoint after every 100th scan, the run resumed from the last
# one gives the uninterrupted run's trajectory from there to the bit; a file that is no run's
# checkpoint, another filter, half an option refused
expect 0 "landmarks in the best map" "$BIN" run --trajectory "$T/full.tum" --checkpoint-every 100 --checkpoint "$T/run.ck" "$T/ok"
expect 0 "landmarks in the best map" "$BIN" run --resume "$T/run.ck" --trajectory "$T/tail.tum" "$T/ok"
tail_same "$T/full.tum" "$T/tail.tum" "a run"
expect 1 "--resume: $T/ok.map: not a run's checkpoint" "$BIN" run --resume "$T/ok.map" "$T/ok"
expect 1 "the checkpoint is of lslam with 20 particles, not the run asked for" "$BIN" run --resume "$T/run.ck" --filter fastslam2 "$T/ok"
expect 2 "--checkpoint-every N and --checkpoint F go together" "$BIN" run --checkpoint-every 10 "$T/ok"
expect 2 "--resume takes the filter as it was" "$BIN" run --resume "$T/run.ck" --map "$T/ok.map" "$T/ok"
expect 2 "--resume takes the filter as it was" "$BIN" run --resume "$T/run.ck" --spread 1 "$T/ok"
# a cut checkpoint, an empty or binary text to import: refused, exit 1
head -c 5000 "$T/run.ck" >"$T/cut.ck"
expect 1 "the checkpoint cannot go on here: cut short" "$BIN" run --resume "$T/cut.ck" "$T/ok"
: >"$T/empty.txt"
expect 1 "empty.txt: no landmark in it" "$BIN" map import "$T/empty.txt" "$T/e.map"
# a line of words is not a blank one: refused at its line, not skipped
printf '# a map\n\n1 2\nthree four\n' >"$T/words.txt"
expect 1 "words.txt:4: expected 'x y'" "$BIN" map import "$T/words.txt" "$T/e.map"
expect 1 "expected 'x y', 'id x y Pxx Pxy Pyy confirmed sightings'" "$BIN" map import "$T/ok.map" "$T/e.map"
# a drive replayed on a map: the run's trajectory on it to the bit; localising without the map
# refused
"$BIN" convert --log "$T/ok" --can "$T/okm.log" --lcm "$T/okm.lcmlog" >/dev/null 2>&1
"$BIN" run --map "$T/ok.map" --localise --trajectory "$T/runm.tum" "$T/ok" >/dev/null 2>&1
expect 0 "config: the log's own" "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --map "$T/ok.map" --localise --trajectory "$T/repm.tum"
same "$T/runm.tum" "$T/repm.tum"
expect 2 "--localise needs --map F or --resume F (the map to localise on)" "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --localise
# a replay stopped and resumed: the onboard path's checkpoint (the filter, the runner with what it
# holds, the pipeline, the logs' places) after every 60th scan; resumed from the last, the
# uninterrupted replay's trajectory from there to the bit; a run's checkpoint, another dimension's
# refused
expect 0 "runner: " "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --trajectory "$T/repf.tum" --checkpoint-every 60 --checkpoint "$T/rep.ck"
expect 0 "runner: " "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --trajectory "$T/rept.tum" --resume "$T/rep.ck"
tail_same "$T/repf.tum" "$T/rept.tum" "a replay"
expect 1 "not a replay's checkpoint" "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --resume "$T/run.ck"
# a resumed replay's later checkpoint is the uninterrupted replay's, byte for byte
# (451 scans: the first checkpoint after scan 400, the resumed replay's at 420 as the uninterrupted one's)
"$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --checkpoint-every 200 --checkpoint "$T/rep200.ck" >/dev/null 2>&1
"$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --resume "$T/rep200.ck" --checkpoint-every 70 --checkpoint "$T/rep70b.ck" >/dev/null 2>&1
"$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --checkpoint-every 70 --checkpoint "$T/rep70.ck" >/dev/null 2>&1
same "$T/rep70.ck" "$T/rep70b.ck"
expect 1 "the checkpoint is of lslam with 20 particles, not the replay asked for" "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --particles 5 --resume "$T/rep.ck"
head -c 3000 "$T/rep.ck" >"$T/repcut.ck"
expect 1 "cut short" "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --resume "$T/repcut.ck"
expect 2 "--resume takes the filter as it was" "$BIN" replay --can "$T/okm.log" --lcm "$T/okm.lcmlog" --resume "$T/rep.ck" --map "$T/ok.map"
# the 6-DoF run keeps its state the same way: its map saved and started on (localising: no new
# landmark, what the map lacks counted), a global start, a checkpoint resumed to the bit
expect 0 "landmarks mapped" "$BIN" run --scenario 3d-noloop --particles 3 --save-map "$T/n3.map" --trajectory "$T/n3.tum" --checkpoint-every 75 --checkpoint "$T/n3.ck"
expect 0 "6-DoF, [0-9]* landmarks (0 tentative)" "$BIN" map show "$T/n3.map"
expect 0 "picture: $T/n3.svg" "$BIN" map show "$T/n3.map" --plot "$T/n3.svg"
n=$((n + 1))
if [ "$(grep -c '<polyline' "$T/n3.svg")" -ge 10 ] && grep -q "6-DoF (top view) landmarks" "$T/n3.svg"; then
    echo "ok $n - map show --plot draws the landmarks and their ellipses"
else
    echo "not ok $n - map show --plot: $(head -c 300 "$T/n3.svg")"
fi
"$BIN" map show "$T/n3.map" | tail -n +3 >"$T/n3.map.txt"
expect 0 "wrote $T/n3again.map: [0-9]* 6-DoF landmarks" "$BIN" map import "$T/n3.map.txt" "$T/n3again.map"
same "$T/n3.map" "$T/n3again.map"
n=$((n + 1))
if awk '$NF > 1 { m++ } END { exit !(m > 10) }' "$T/n3.map.txt"; then echo "ok $n - a 6-DoF map keeps its landmarks' sightings"; else echo "not ok $n - no sightings in the 6-DoF map"; fi
expect 0 "localising: [0-9]* observations no landmark of the map explained" "$BIN" run --scenario 3d-noloop --particles 3 --sim-seed 2 --map "$T/n3.map" --localise --save-map "$T/n3b.map"
n3=$("$BIN" map show "$T/n3.map" | sed -n 's/.*6-DoF, \([0-9]*\) landmarks.*/\1/p')
expect 0 "6-DoF, $n3 landmarks" "$BIN" map show "$T/n3b.map"
expect 0 "landmarks mapped" "$BIN" run --scenario 3d-noloop --particles 3 --resume "$T/n3.ck" --trajectory "$T/n3t.tum" --save-map "$T/n3t.map"
tail_same "$T/n3.tum" "$T/n3t.tum" "a 6-DoF run"
same "$T/n3.map" "$T/n3t.map"
expect 1 "the checkpoint is of lslam with 3 particles, not the run asked for" "$BIN" run --scenario 3d-noloop --particles 4 --resume "$T/n3.ck"
expect 0 "landmarks mapped" "$BIN" run --scenario 3d-noloop --particles 3 --checkpoint-every 200 --checkpoint "$T/n3end.ck"
expect 1 "the checkpoint cannot go on here: it is at this drive's end or past it" "$BIN" run --scenario 3d-noloop --particles 3 --resume "$T/n3end.ck"
expect 1 "the checkpoint cannot go on here: another dimension" "$BIN" run --resume "$T/n3.ck" "$T/ok"
expect 1 "the checkpoint cannot go on here: another dimension" "$BIN" run --scenario 3d-noloop --particles 20 --resume "$T/run.ck"
expect 0 "landmarks mapped" "$BIN" run --scenario 3d-noloop --particles 3 --map "$T/n3.map" --localise --spread 0.2 --spread-heading 5
# a map over LCM and back: as one map_t event of an LCM log, imported back to the same bytes (both
# dimensions); a log without a map_t on the channel refused
expect 0 "as one map_t on LSLAM_MAP" "$BIN" map lcm "$T/ok.map" "$T/ok.map.lcmlog"
expect 0 "the last of 1 map_t on LSLAM_MAP, planar" "$BIN" map import "$T/ok.map.lcmlog" "$T/ok.back.map"
same "$T/ok.map" "$T/ok.back.map"
expect 0 "as one map_t on MAP_IN" "$BIN" map lcm "$T/n3.map" "$T/n3.lcmlog" --channel MAP_IN
expect 0 "the last of 1 map_t on MAP_IN, 6-DoF" "$BIN" map import "$T/n3.lcmlog" "$T/n3.back.map" --dof 6 --channel MAP_IN
same "$T/n3.map" "$T/n3.back.map"
expect 1 "0 map_t on LSLAM_MAP that decode" "$BIN" map import "$T/n3.lcmlog" "$T/n3.none.map" --dof 6
head -c 3000 "$T/n3.lcmlog" >"$T/n3cut.lcmlog"
expect 1 "n3cut.lcmlog: not an LCM event log\|n3cut.lcmlog: offset [0-9]*: the log is cut short" "$BIN" map import "$T/n3cut.lcmlog" "$T/n3cut.map" --dof 6 --channel MAP_IN
"$BIN" map lcm "$T/ok.map" "$T/okl.lcmlog" --channel FEATURES >/dev/null
cat "$T/okl.lcmlog" "$T/okm.lcmlog" >"$T/mixed.lcmlog" # a map_t, then feature scans on the same channel
expect 1 "1 map_t on FEATURES that decode, [0-9]* that do not" "$BIN" map import "$T/mixed.lcmlog" "$T/mixed.map" --channel FEATURES
expect 2 "--dof: 2 or 6" "$BIN" map import "$T/n3.lcmlog" "$T/n3.none.map" --dof 3
expect 2 "--spread-heading goes with --spread S" "$BIN" run --scenario 3d-noloop --spread-heading 5
expect 2 "--spread-heading: expected a number in" "$BIN" run --spread 1 --spread-heading 200 "$T/ok"
