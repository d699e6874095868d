#!/bin/sh
# A short libFuzzer run of every decoder's harness (test/fuzz/fuzz_*.c, built with clang and
# ASan + UBSan): the seeds of test/fuzz/corpus, the regression inputs of test/fuzz/regressions
# (every finding becomes one), then FUZZ_SHORT_RUNS new inputs. `make fuzz` runs 10 million.
BUILD=${BUILD:-build}
RUNS=${FUZZ_SHORT_RUNS:-100000}
n=0
for f in can candump lcm ingest ingest3 text; do
    n=$((n + 1))
    b=$BUILD/fuzz/fuzz_$f
    if [ ! -x "$b" ]; then
        echo "ok $n - fuzz_$f # SKIP not built (no clang with libFuzzer: apt-get install clang libclang-rt-14-dev)"
        continue
    fi
    w=$(mktemp -d)
    regs=""
    [ -d "test/fuzz/regressions/$f" ] && regs="test/fuzz/regressions/$f"
    if [ -n "$regs" ] && ! "$b" $regs/* >"$w/reg.out" 2>&1; then
        echo "not ok $n - fuzz_$f: a regression input fails again"; tail -n 20 "$w/reg.out"
    elif "$b" -runs="$RUNS" -artifact_prefix="$w/" "$w" "test/fuzz/corpus/$f" >"$w/out" 2>&1; then
        echo "ok $n - fuzz_$f: $RUNS inputs, $(ls "$w" | grep -vc out) new corpus units, no finding$( [ -n "$regs" ] && echo ", $(ls $regs | wc -l) regression inputs pass")"
    else
        echo "not ok $n - fuzz_$f found something: $(ls "$w" | grep -E 'crash|leak|timeout|oom' | head -n 3)"; tail -n 30 "$w/out"
        mkdir -p "$BUILD/fuzz/findings" && cp "$w"/crash-* "$w"/leak-* "$w"/timeout-* "$BUILD/fuzz/findings/" 2>/dev/null
    fi
    rm -rf "$w"
done
