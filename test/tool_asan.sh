#!/bin/sh
# The host tool built with AddressSanitizer, LeakSanitizer and UBSan (build/asan/lslam): the
# refusals of test/cli.sh again, then the main paths with every output option (JSON, TUM, SVG,
# the smoothers). A leak or a memory error makes the tool exit non-zero and prints a report, so
# each command must exit 0 with no sanitizer report.
ABIN=${BUILD:-build}/asan/lslam
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0
n=0
clean() { # description command...: exit 0 and no sanitizer report
    d=$1; shift
    n=$((n + 1))
    if "$@" >"$T/out" 2>&1 && ! grep -q -E 'ERROR: (Address|Leak)Sanitizer|runtime error' "$T/out"; then
        echo "ok $n - asan: $d"
    else
        echo "not ok $n - asan: $d"; grep -E -A 12 'Sanitizer|runtime error' "$T/out" | head -n 30
    fi
}
if [ ! -x "$ABIN" ]; then
    echo "not ok 1 - $ABIN is not built (make test builds it)"
    exit 1
fi
# every refusal of cli.sh, now with the sanitized tool (exit status and message as there)
LSLAM_BIN=$ABIN sh test/cli.sh | sed 's/^\(not \)\{0,1\}ok [0-9]* - /&asan cli: /' >"$T/cli"
cat "$T/cli"
n=$(grep -c -E '^(not )?ok ' "$T/cli")
clean "demo" "$ABIN" demo --out "$T/demo"
clean "sim + run, every output" sh -c "'$ABIN' sim --scenario planar-paper --seed 2 --out '$T/d' &&
    '$ABIN' run '$T/d' --particles 4 --json '$T/r.json' --trajectory '$T/r.tum' --plot '$T/r.svg' \
        --landmarks '$T/r.lm' --smooth --smoothed-trajectory '$T/s.tum' --batch-trajectory '$T/b.tum'"
clean "bench, two filters, smoothers, JSON" "$ABIN" bench --scenario planar-paper --runs 2 --particles 4 \
    --filters lslam,fastslam2 --smooth --quiet --json "$T/b.json"
if [ -d "${LSLAM_DATA:-data}/car_park" ]; then
    clean "car-park run, every output" "$ABIN" run --dataset car-park --particles 4 --json "$T/c.json" \
        --plot "$T/c.svg" --smooth --batch-trajectory "$T/cb.tum"
    clean "car-park bench, JSON" "$ABIN" bench --scenario car-park --runs 2 --particles 4 \
        --filters lslam,lslam-paper --smooth --quiet --json "$T/cb.json"
else
    n=$((n + 1)); echo "ok $n - asan: car-park # SKIP no data root at ${LSLAM_DATA:-data}"
fi
