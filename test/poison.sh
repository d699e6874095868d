#!/bin/sh
# The dense filters keep their covariance in its upper triangle (src/densekf.h): the tool built
# with -DLSLAM_DKF_POISON, which writes NaN over the stale lower triangle after every update,
# must replay the golden trajectories of the dense variants bit for bit (a single read of the
# lower triangle anywhere would change them or turn them into NaN).
PBIN=${BUILD:-build}/poison/bin/lslam
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
nok() { n=$((n + 1)); echo "not ok $n - $1"; }
if [ ! -x "$PBIN" ]; then
    echo "not ok 1 - $PBIN is not built (make test builds it)"
    exit 1
fi
"$PBIN" sim --scenario planar-paper --seed 7 --laps 1 --out "$T/drive" >/dev/null || nok "sim planar-paper"
for f in lslam lslam-exact; do
    g=test/golden/planar-paper-s7-$f-n10.tum
    if "$PBIN" run --filter $f --particles 10 --seed 7 --trajectory "$T/$f.tum" "$T/drive" >/dev/null 2>&1 &&
        cmp -s "$g" "$T/$f.tum"; then
        ok "lower triangle poisoned: planar-paper $f equals $g"
    else
        nok "lower triangle poisoned: planar-paper $f differs from $g"
    fi
done
for p in 1 0; do
    g=test/golden/3d-loop32-s1-lslam-p$p-n10.tum
    if "$PBIN" run --scenario 3d-loop32 --sim-seed 1 --filter lslam --proposal $p --particles 10 --seed 1 \
        --trajectory "$T/s3.tum" >/dev/null 2>&1 && cmp -s "$g" "$T/s3.tum"; then
        ok "lower triangle poisoned: 3d-loop32 lslam-p$p equals $g"
    else
        nok "lower triangle poisoned: 3d-loop32 lslam-p$p differs from $g"
    fi
done
