#!/bin/sh
# Runs every test program given; CMocka programs report their own test counts, shell tests
# print "ok N" / "not ok N" lines (TAP-like). Ends with one line: "N passed, N failed".
passed=0
failed=0
skipped=0
for t in "$@"; do
    echo "=== $t"
    start=$(date +%s)
    out=$(mktemp)
    if [ "${t%.sh}" != "$t" ]; then
        sh "$t" >"$out" 2>&1
    else
        "$t" >"$out" 2>&1
    fi
    rc=$?
    cat "$out"
    echo "--- $t: $(($(date +%s) - start)) s"
    p=$(grep -E '^\[  PASSED  \] [0-9]+ test' "$out" | sed -E 's/[^0-9]*([0-9]+).*/\1/' | head -n 1)
    f=$(grep -E '^\[  FAILED  \] [0-9]+ test' "$out" | sed -E 's/[^0-9]*([0-9]+).*/\1/' | head -n 1)
    if [ -z "$p$f" ]; then
        p=$(grep -cE '^ok ' "$out")
        f=$(grep -cE '^not ok ' "$out")
    fi
    p=${p:-0}
    f=${f:-0}
    sk=$(grep -E '^\[  SKIPPED \] [0-9]+ test' "$out" | sed -E 's/[^0-9]*([0-9]+).*/\1/' | head -n 1)
    sk=$((${sk:-0} + $(grep -cE '^ok .*# SKIP' "$out")))
    skipped=$((skipped + sk))
    p=$((p - $(grep -cE '^ok .*# SKIP' "$out")))
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        f=1 # a crash or an unreported failure still counts
        echo "!!! $t exited with status $rc"
    fi
    passed=$((passed + p))
    failed=$((failed + f))
    rm -f "$out"
done
if [ "$skipped" -gt 0 ]; then
    echo "!!! $skipped skipped: each SKIP line above says what it lacks (a dataset: LSLAM_DATA=${LSLAM_DATA:-unset}; a tool or a package)"
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
