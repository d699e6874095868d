#!/bin/sh
# docs/datasets.md's recipe, run as written: a data root laid out only by scripts/datasets.py from
# the publishers' MAT files, then lslam on it. Every number the conversion writes equals the text
# files the tests read elsewhere to their printed precision; the runs on the new root give the
# runs on those files; the files the docs call optional are: Car Park without its beacons, Victoria
# Park with the whole raw laser and no reference detections. TAP-like output.
BUILD=${BUILD:-build}
BIN=${LSLAM_BIN:-$BUILD/bin/lslam}
PY=$BUILD/venv/bin/python
S=${LSLAM_DATA:-data}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $*"; }
nok() { n=$((n + 1)); echo "not ok $n - $*"; }
if [ ! -f "$S/car_park/original_mat/data_set.mat" ] || [ ! -f "$S/victoria_park/original_mat/aa3_dr.mat" ] ||
    [ ! -f "$S/utias_aer1513/original_mat/dataset3_starry_night.mat" ]; then
    echo "ok 1 - the dataset recipe # SKIP no original MAT files under ${S} (LSLAM_DATA)"
    exit 0
fi
if ! "$PY" -c 'import scipy.io' 2>/dev/null; then
    echo "ok 1 - the dataset recipe # SKIP no scipy in $BUILD/venv (make venv)"
    exit 0
fi
R=$T/root
# the numbers written against the text files of the data root, to the digits those were printed with
cmp_num() { # converted shipped
    "$PY" - "$1" "$2" <<'PYEOF'
import sys
a = [l.split() for l in open(sys.argv[1]) if l.strip()]
b = [l.split() for l in open(sys.argv[2]) if l.strip()]
if len(a) != len(b):
    sys.exit(f"{len(a)} lines against {len(b)}")
worst = 0.0
for x, y in zip(a, b):
    if len(x) != len(y):
        sys.exit(f"a line of {len(x)} fields against {len(y)}")
    for u, v in zip(x, y):
        try:
            fu, fv = float(u), float(v)
        except ValueError:
            if u != v:
                sys.exit(f"'{u}' against '{v}'")
            continue
        # the shipped files print 6 decimals or 10 significant digits
        tol = max(5.0001e-7, 5e-10 * abs(fv))
        if abs(fu - fv) > tol:
            sys.exit(f"{u} against {v}")
        worst = max(worst, abs(fu - fv))
print(f"{len(a)} lines, largest difference {worst:.1e}")
PYEOF
}
# Car Park and Starry Night from their MAT files
if "$PY" scripts/datasets.py car-park "$S/car_park/original_mat" "$R" >"$T/cp.out" 2>&1 &&
    "$PY" scripts/datasets.py starry-night "$S/utias_aer1513/original_mat" "$R" >"$T/sn.out" 2>&1; then
    ok "scripts/datasets.py car-park and starry-night: $(grep -c '^wrote' "$T/cp.out") + $(grep -c '^wrote' "$T/sn.out") files"
else
    nok "scripts/datasets.py: $(cat "$T/cp.out" "$T/sn.out")"
fi
for f in car_park/text/carpark_dr.txt car_park/text/carpark_gps.txt car_park/text/carpark_laser_range_m.txt \
    car_park/text/carpark_laser_intensity.txt car_park/text/carpark_beacons.txt utias_aer1513/text/ds3_groundtruth.txt \
    utias_aer1513/text/ds3_imu_speeds.txt utias_aer1513/text/ds3_landmarks.txt utias_aer1513/text/ds3_stereo_obs.txt \
    utias_aer1513/text/ds3_params.txt; do
    if out=$(cmp_num "$R/$f" "$S/$f" 2>&1); then ok "$f converted: $out"; else nok "$f converted: $out"; fi
done
# Victoria Park: ACFR distributes aa3_dr.mat, aa3_gpsx.mat and aa3_lsr2.mat (LASER, TLsr). The last
# is not at hand here: one of its layout is made from its parts that are (every scan time, the raw
# scans 1..2000, the others without a return), so that the script's whole path runs
mkdir -p "$T/vp"
cp "$S/victoria_park/original_mat/aa3_dr.mat" "$S/victoria_park/original_mat/aa3_gpsx.mat" "$T/vp/"
"$PY" - "$S" "$T/vp/aa3_lsr2.mat" <<'PYEOF'
import sys
import numpy as np
import scipy.io
s = sys.argv[1]
t = np.loadtxt(s + "/victoria_park/text_from_mat/aa3_lsr2_scan_times.txt")
raw = np.loadtxt(s + "/victoria_park/zaragoza_first2000_scans/sick_first2000_raw_uint16.txt")
laser = np.full((len(t), 361), 8191, dtype=np.uint16)
laser[raw[:, 0].astype(int) - 1] = raw[:, 2:].astype(np.uint16)
scipy.io.savemat(sys.argv[2], {"LASER": laser, "TLsr": t[:, 1].astype(np.uint32).reshape(-1, 1)})
PYEOF
if "$PY" scripts/datasets.py victoria-park "$T/vp" "$R" >"$T/vp.out" 2>&1; then
    ok "scripts/datasets.py victoria-park: $(grep -c '^wrote' "$T/vp.out") files"
else
    nok "scripts/datasets.py victoria-park: $(cat "$T/vp.out")"
fi
for f in victoria_park/text_from_mat/aa3_dr.txt victoria_park/text_from_mat/aa3_gpsx.txt \
    victoria_park/text_from_mat/aa3_lsr2_scan_times.txt; do
    if out=$(cmp_num "$R/$f" "$S/$f" 2>&1); then ok "$f converted: $out"; else nok "$f converted: $out"; fi
done
head -n 2000 "$R/victoria_park/text_from_mat/aa3_lsr2_raw.txt" >"$T/first2000.txt"
if out=$(cmp_num "$T/first2000.txt" "$S/victoria_park/zaragoza_first2000_scans/sick_first2000_raw_uint16.txt" 2>&1); then
    ok "the raw laser converted: its first 2000 scans are the first-2000 export ($out)"
else
    nok "the raw laser converted: $out"
fi
# without aa3_lsr2.mat the script writes what it can, says what is missing, exits 1; the tool on
# that root names the scan times and where they come from
mkdir -p "$T/vp-part"
cp "$S/victoria_park/original_mat/aa3_dr.mat" "$S/victoria_park/original_mat/aa3_gpsx.mat" "$T/vp-part/"
if ! "$PY" scripts/datasets.py victoria-park "$T/vp-part" "$T/part" >"$T/part.out" 2>&1 &&
    grep -q "aa3_lsr2.mat: not found: the scan times and the raw laser come from it" "$T/part.out" &&
    ! "$BIN" run --dataset victoria-park --data "$T/part" >"$T/part.run" 2>&1 &&
    grep -q "aa3_lsr2_scan_times.txt: No such file or directory (the scan times: scripts/datasets.py victoria-park writes them from ACFR's aa3_lsr2.mat)" "$T/part.run"; then
    ok "victoria-park without aa3_lsr2.mat: the script and the tool say what is missing and where it comes from"
else
    nok "victoria-park without aa3_lsr2.mat: $(cat "$T/part.out" "$T/part.run")"
fi
# the runs: the new root gives the runs of the data root's text files (to 1 mm: the GPS there
# has 10 digits, the start pose is fitted to it)
close() { # a.tum b.tum
    awk 'NR == FNR { x[FNR] = $2; y[FNR] = $3; n = FNR; next }
         { d = ($2 - x[FNR]) ^ 2 + ($3 - y[FNR]) ^ 2; if (d > m) m = d; k = FNR }
         END { if (k != n || n == 0) { print "scans " n " against " k; exit 1 } printf "%d scans, largest gap %.1e m", n, sqrt(m); exit !(m < 1e-6) }' "$1" "$2"
}
# (Starry Night with the filter's own thresholds: its dataset's real-data rule - tentative landmarks,
# deletions - takes discrete decisions that the last printed digit of the shipped text flips)
for ds in car-park starry-night; do
    o=""; [ "$ds" = starry-night ] && o="--new 14.16 --promote 1 --delete-misses 0"
    "$BIN" run --dataset "$ds" --data "$S" --particles 8 --seed 3 $o --trajectory "$T/$ds-a.tum" >/dev/null 2>&1
    if "$BIN" run --dataset "$ds" --data "$R" --particles 8 --seed 3 $o --trajectory "$T/$ds-b.tum" >"$T/$ds.out" 2>&1 &&
        out=$(close "$T/$ds-a.tum" "$T/$ds-b.tum"); then
        ok "$ds on the converted root: the run on the text files ($out)"
    else
        nok "$ds on the converted root: $out $(tail -n 3 "$T/$ds.out")"
    fi
done
# Victoria Park's first 300 s (raw laser there in both roots): the converted root has no reference
# detections and needs none
"$BIN" run --dataset victoria-park --data "$S" --duration 300 --particles 8 --seed 3 --trajectory "$T/vp-a.tum" >/dev/null 2>&1
if [ ! -e "$R/victoria_park/derived_detections/zt_detections.txt" ] &&
    "$BIN" run --dataset victoria-park --data "$R" --duration 300 --particles 8 --seed 3 --trajectory "$T/vp-b.tum" >"$T/vp.run" 2>&1 &&
    grep -q "with reference detections: 0" "$T/vp.run" && out=$(close "$T/vp-a.tum" "$T/vp-b.tum"); then
    ok "victoria-park on the converted root with the whole raw laser, no reference detections: the run on the text files ($out)"
else
    nok "victoria-park on the converted root: $out $(tail -n 3 "$T/vp.run")"
fi
# the root without the raw laser: the reference detections are asked for by name
mv "$R/victoria_park/text_from_mat/aa3_lsr2_raw.txt" "$T/"
if ! "$BIN" run --dataset victoria-park --data "$R" >"$T/vp2.out" 2>&1 &&
    grep -q "all of the 7249 scans have no raw laser here: they need the reference detections $R/victoria_park/derived_detections/zt_detections.txt" "$T/vp2.out"; then
    ok "victoria-park with neither raw laser nor reference detections: refused, naming both"
else
    nok "victoria-park without raw laser: $(cat "$T/vp2.out")"
fi
# the raw laser given by an absolute path (--laser): the same run
if "$BIN" run --dataset victoria-park --data "$R" --laser "$T/aa3_lsr2_raw.txt" --duration 300 --particles 8 --seed 3 \
    --trajectory "$T/vp-c.tum" >"$T/vp3.out" 2>&1 && out=$(close "$T/vp-b.tum" "$T/vp-c.tum"); then
    ok "victoria-park --laser with an absolute path: the same run ($out)"
else
    nok "victoria-park --laser ABSOLUTE: $out $(tail -n 3 "$T/vp3.out")"
fi
# Car Park without its surveyed beacons: the run, no map error
rm "$R/car_park/text/carpark_beacons.txt"
if "$BIN" run --dataset car-park --data "$R" --particles 8 --seed 3 >"$T/cp2.out" 2>&1 &&
    grep -q "position error" "$T/cp2.out"; then
    ok "car-park without carpark_beacons.txt runs (the beacons serve the map error only)"
else
    nok "car-park without beacons: $(cat "$T/cp2.out")"
fi
# a data root reached through a symlink (a download kept elsewhere)
ln -s "$R" "$T/link"
if "$BIN" run --dataset car-park --data "$T/link" --particles 4 >/dev/null 2>&1; then
    ok "a data root through a symlink"
else
    nok "a data root through a symlink"
fi
