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

"$BIN" sim --scenario planar-paper --seed 7 --laps 1 --out "$T/drive" >/dev/null && ok "sim planar-paper" || nok "sim planar-paper"
# bounds: the dead reckoning of this one-lap drive errs 1.76 m on average; every filter must use
# every scan, stay below 0.6 x dead reckoning and below its own bound (measured on this seed with
# 10 particles: lslam 0.43, lslam-exact 0.38, lslam-paper 0.71, fastslam1 0.91, fastslam2 0.47 m;
# each bound leaves about 30 % for a change of the random stream, the golden catches the rest)
bound() { case $1 in lslam) echo 0.6;; lslam-exact) echo 0.55;; lslam-paper) echo 1.0;; fastslam1) echo 1.2;; *) echo 0.65;; esac; }
for f in lslam lslam-exact lslam-paper fastslam1 fastslam2; do
    if "$BIN" run --filter $f --particles 10 --seed 7 --json "$T/$f.json" --trajectory "$T/$f.tum" "$T/drive" >"$T/$f.out" 2>&1; then
        e=$(json_get "$T/$f.json" position_error_m)
        dr=$(json_get "$T/$f.json" dead_reckoning_error_m)
        steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' "$T/$f.json")
        b=$(bound $f)
        if awk -v e="$e" -v d="$dr" -v s="$steps" -v b="$b" 'BEGIN { exit !(e < b && e < 0.6 * d && s == 451) }'; then
            ok "$f: mean error $e m (bound $b m, dead reckoning $dr m) over $steps scans"
        else
            nok "$f: mean error $e m, dead reckoning $dr m, $steps scans (bound $b m, 451 scans)"
        fi
        g=test/golden/planar-paper-s7-$f-n10.tum
        if [ -f "$g" ] && cmp -s "$g" "$T/$f.tum"; then
            ok "$f: trajectory equals $g"
        else
            nok "$f: trajectory differs from $g"
            [ -f "$g" ] && diff "$g" "$T/$f.tum" | head -n 4
        fi
    else
        nok "$f: lslam run failed"
        cat "$T/$f.out"
    fi
done
# the picture and the demo
"$BIN" run --filter lslam --particles 4 --plot "$T/p.svg" "$T/drive" >/dev/null && grep -q '<svg' "$T/p.svg" \
    && ok "run --plot writes an SVG" || nok "run --plot"
"$BIN" demo --out "$T/demo" >"$T/demo.out" 2>&1 && grep -q "position error" "$T/demo.out" && [ -s "$T/demo/demo.svg" ] \
    && ok "demo prints the errors and writes a picture" || nok "demo"
# bench: JSON of the documented schema
"$BIN" bench --runs 2 --particles 4 --filters lslam,fastslam1,fastslam2 --quiet --json "$T/b.json" >"$T/b.out" 2>&1 \
    && grep -q '"dead_reckoning_error_m": {"mean": ' "$T/b.json" && grep -q '"time_per_step_ms": {"median": ' "$T/b.json" \
    && grep -q '"nees_position": ' "$T/b.json" && grep -q 'iso-accuracy' "$T/b.out" \
    && ok "bench writes the table, ratios, iso-accuracy and JSON" || { nok "bench"; cat "$T/b.out"; }
