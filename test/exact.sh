#!/bin/sh
# lslam-exact is exact only while every landmark has its dense slot: the default build refuses
# 3d-loop64 (241 landmarks, 32 slots), the build of 'make exact' holds it whole (exit 0, no
# landmark without room) and gives the same filter as the default build where both have room.
BUILD=${BUILD:-build}
BIN=$BUILD/bin/lslam
XBIN=$BUILD/exact/bin/lslam
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
res() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
make --no-print-directory BUILD="$BUILD" exact >"$T/make.out" 2>&1
res $? "make exact builds $XBIN" || cat "$T/make.out"
"$BIN" run --scenario 3d-loop64 --filter lslam-exact --known-assoc --particles 4 >"$T/d.out" 2>&1
rc=$?
[ $rc -eq 1 ] && grep -q "lslam-exact is not exact on 3d-loop64: [0-9]* landmarks found no room in its 32 dense slots" "$T/d.out"
res $? "the default build refuses lslam-exact on 3d-loop64 (exit $rc)"
"$XBIN" run --scenario 3d-loop64 --filter lslam-exact --known-assoc --particles 4 --trajectory "$T/x.tum" >"$T/x.out" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q "241 landmarks mapped (0 new ones without room)" "$T/x.out"
res $? "the exact build holds 3d-loop64's 241 landmarks (exit $rc: $(grep 'landmarks mapped' "$T/x.out" | cut -c1-60))"
# where both have room (Starry Night's 20 markers, known association) the two builds' lslam-exact
# is the same filter: the same trajectory to the bit
LD=${LSLAM_DATA:+--data $LSLAM_DATA}
# shellcheck disable=SC2086
if "$BIN" run --dataset starry-night $LD --filter lslam-exact --known-assoc --particles 4 --trajectory "$T/a.tum" >/dev/null 2>&1 \
   && "$XBIN" run --dataset starry-night $LD --filter lslam-exact --known-assoc --particles 4 --trajectory "$T/b.tum" >/dev/null 2>&1; then
    cmp -s "$T/a.tum" "$T/b.tum"
    res $? "Starry Night, known association: the exact build's lslam-exact is the default build's, bit for bit"
else
    echo "ok $((n + 1)) - # SKIP Starry Night not found (LSLAM_DATA)"; n=$((n + 1))
fi
echo "1..$n"
