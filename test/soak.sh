#!/bin/sh
# Soak: a simulated drive ten times as long as Victoria Park (161 laps of the planar-paper route:
# 72 871 scans over 4 h; Victoria Park has 7 249 over 26 min) replayed through the onboard path
# (candump + LCM event log, the decoders, the pipeline, the runner, the core), and run directly
# against its truth. At the end: every estimate finite, nothing refused, no numeric fault, no full
# pool, the map the true map's size (it does not grow with the drive), the position error no worse
# than over the first eighth of the drive, and the replay's peak RSS the same for an eighth of the
# drive and for all of it.
BIN=${BUILD:-build}/bin/lslam
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $*"; }
nok() { n=$((n + 1)); echo "not ok $n - $*"; }
# peak RSS (KB) of a command, from the kernel's accounting of a child: no GNU time needed
rss() {
    python3 -c 'import resource, subprocess, sys
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode
print(r, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)' "$@"
}
num() { sed -n "s/.*\"$1\": \([0-9.eE+-]*\).*/\1/p" "$2"; }
# the new-landmark threshold above the gate: with the paper's equal thresholds (the simulated log's
# recommendation) every observation beyond the gate, 0.3 % of them, starts a landmark, and on a
# drive this long those duplicates add up (docs/RESULTS.md, the soak)
TUNE="--config planar-paper --new 30 --particles 10"
for laps in 20 161; do
    "$BIN" sim --laps $laps --out "$T/d$laps" >/dev/null || { nok "sim --laps $laps"; exit 0; }
    "$BIN" convert --log "$T/d$laps" --can "$T/d$laps.log" --lcm "$T/d$laps.lcmlog" >/dev/null ||
        { nok "convert $laps laps"; exit 0; }
    set -- $(rss "$BIN" replay --can "$T/d$laps.log" --lcm "$T/d$laps.lcmlog" $TUNE --json "$T/r$laps.json" \
        --trajectory "$T/r$laps.tum")
    eval "rc$laps=$1 rss$laps=$2"
    "$BIN" run "$T/d$laps" --new 30 --particles 10 --json "$T/run$laps.json" >/dev/null 2>&1
done
scans=$(grep -c '^O ' "$T/d161/log.txt")
true_lm=$(grep -vc '^#' "$T/d161/landmarks.txt")
[ "$rc161" = 0 ] && ok "replay of a $scans-scan drive ($(tail -n 1 "$T/r161.tum" | cut -d' ' -f1) s): nothing refused" ||
    nok "the long replay exited $rc161"
bad=$(awk 'NF != 8 { b++; next } { for (i = 1; i <= 8; i++) if ($i + 0 != $i + 0 || $i ~ /nan|inf/) { b++; break } }
    END { print b + 0 }' "$T/r161.tum")
lines=$(wc -l <"$T/r161.tum")
[ "$bad" = 0 ] && [ "$lines" = "$scans" ] && ok "an estimate after each of the $scans scans, every one finite" ||
    nok "$bad bad estimates, $lines of $scans"
steps=$(num steps "$T/r161.json"); faults=$(num numeric_faults "$T/r161.json"); full=$(num pool_full "$T/r161.json")
[ "$steps" = "$scans" ] && [ "$faults" = 0 ] && [ "$full" = 0 ] && ok "counters: $steps steps, 0 numeric faults, 0 pool full" ||
    nok "counters: steps $steps of $scans, numeric_faults $faults, pool_full $full"
lm20=$(num landmarks "$T/r20.json"); lm161=$(num landmarks "$T/r161.json")
[ "$lm161" = "$lm20" ] && [ "$lm161" -ge $((true_lm * 9 / 10)) ] && [ "$lm161" -le $((true_lm * 11 / 10)) ] &&
    ok "the map does not grow: $lm20 landmarks after 20 laps, $lm161 after 161 ($true_lm true)" ||
    nok "map: $lm20 landmarks after 20 laps, $lm161 after 161 ($true_lm true)"
e20=$(sed -n 's/.*"position_error_m": {"mean": \([0-9.]*\).*/\1/p' "$T/run20.json")
e161=$(sed -n 's/.*"position_error_m": {"mean": \([0-9.]*\).*/\1/p' "$T/run161.json")
awk -v a="$e20" -v b="$e161" 'BEGIN { exit !(a > 0 && b > 0 && b < 0.5 && b < 1.25 * a) }' &&
    ok "position error against the truth: mean $e161 m over 161 laps, $e20 m over 20" ||
    nok "position error: mean $e161 m over 161 laps, $e20 m over 20"
# a leak of 16 bytes a scan would add 1 MB over the 64 000 scans between the two runs (the
# allocator and the kernel move the figure by some 300 KB from run to run)
[ "$rc20" = 0 ] && [ $((rss161 - rss20)) -lt 1024 ] &&
    ok "replay peak RSS: $rss20 KB for 20 laps, $rss161 KB for 161" ||
    nok "replay peak RSS grows: $rss20 KB for 20 laps, $rss161 KB for 161"
