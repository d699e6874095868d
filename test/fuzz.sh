#!/bin/sh
# A short libFuzzer run of every decoder's harness (test/fuzz/fuzz_*.c, built with clang and
# ASan + UBSan): the seeds of test/fuzz/corpus, the regression inputs of test/fuzz/regressions
# (every finding becomes one), then FUZZ_SHORT_RUNS new inputs. `make fuzz` runs 10 million.
# FUZZ_JOBS harnesses run at once (default: one per core), the slowest first; the verdicts print
# in the list's order.
BUILD=${BUILD:-build}
RUNS=${FUZZ_SHORT_RUNS:-100000}
JOBS=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}
NAMES="can candump lcm lcm3 map ingest ingest3 text"
SLOWEST_FIRST="ingest ingest3 text lcm3 lcm map candump can"

# sh test/fuzz.sh --one DIR NAME: one harness's verdict (and on failure its log) into DIR/NAME.res
if [ "${1:-}" = --one ]; then
    top=$2 f=$3
    n=$(echo $NAMES | tr ' ' '\n' | grep -nx "$f" | cut -d: -f1)
    b=$BUILD/fuzz/fuzz_$f
    res=$top/$f.res
    if [ ! -x "$b" ]; then
        echo "ok $n - fuzz_$f # SKIP not built (no clang with libFuzzer: apt-get install clang libclang-rt-14-dev)" >"$res"
        exit 0
    fi
    w=$top/$f
    mkdir -p "$w"
    regs=""
    [ -d "test/fuzz/regressions/$f" ] && regs="test/fuzz/regressions/$f"
    rc=0
    if [ -n "$regs" ]; then
        "$b" $regs/* >"$w/reg.out" 2>&1 & pid=$!
        wait $pid || rc=$?
    fi
    if [ "$rc" -ne 0 ]; then
        { echo "not ok $n - fuzz_$f: a regression input fails again"; tail -n 20 "$w/reg.out"; } >"$res"
    elif [ "$f" = text ] && [ -e "/tmp/lslam-fuzz-text-$pid" ]; then
        echo "not ok $n - fuzz_text left its scratch folder /tmp/lslam-fuzz-text-$pid behind" >"$res"
    elif "$b" -runs="$RUNS" -artifact_prefix="$w/" "$w" "test/fuzz/corpus/$f" >"$w/out" 2>&1; then
        echo "ok $n - fuzz_$f: $RUNS inputs, $(ls "$w" | grep -vc out) new corpus units, no finding$( [ -n "$regs" ] && echo ", $(ls $regs | wc -l) regression inputs pass")" >"$res"
    else
        { echo "not ok $n - fuzz_$f found something: $(ls "$w" | grep -E 'crash|leak|timeout|oom' | head -n 3)"; tail -n 30 "$w/out"; } >"$res"
        mkdir -p "$BUILD/fuzz/findings" && cp "$w"/crash-* "$w"/leak-* "$w"/timeout-* "$BUILD/fuzz/findings/" 2>/dev/null
    fi
    exit 0
fi

top=$(mktemp -d)
trap 'rm -rf "$top"' EXIT
echo $SLOWEST_FIRST | tr ' ' '\n' | xargs -P "$JOBS" -I{} sh "$0" --one "$top" {}
n=0
for f in $NAMES; do
    n=$((n + 1))
    if [ -f "$top/$f.res" ]; then
        cat "$top/$f.res"
    else
        echo "not ok $n - fuzz_$f: its job wrote no verdict"
    fi
done
