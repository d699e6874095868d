#!/bin/sh
# The benchmarks behind docs/RESULTS.md. Writes build/results/: tables (.txt), JSON, pictures,
# and instruction counts per scan step (callgrind: repeatable whatever the machine load).
# Usage: sh scripts/bench-all.sh [runs]   (default 20 runs per cell; about 25 min for 20 runs on 2 cores)
set -e
R=${1:-20}
B=build/bin/lslam
O=build/results
mkdir -p "$O"
make -s
{ uname -srm; grep -m1 'model name' /proc/cpuinfo; nproc; date -u; git rev-parse --short HEAD; } >"$O/machine.txt"
$B sizes >"$O/sizes.txt"
# 1. the paper's Table 2 protocol on planar-paper, every filter, side by side in one run
$B bench --scenario planar-paper --runs "$R" --seed 1 --json "$O/planar-paper.json" >"$O/planar-paper.txt"
# 1b. the same drives, L-SLAM drawing its heading from the motion model (the paper's proposal)
$B bench --scenario planar-paper --runs "$R" --seed 1 --filters lslam,lslam-exact --proposal 0 \
    --json "$O/planar-paper-prior.json" >"$O/planar-paper-prior.txt"
# 2. where the advantage comes from: speed noise x steering noise, L-SLAM / FastSLAM 1.0
$B bench --scenario planar-paper --sweep --runs "$R" --seed 1 --json "$O/sweep.json" --plot "$O/sweep" >"$O/sweep.txt"
# 3. the public Bailey map with its own settings (360 deg view)
$B bench --scenario planar-webmap --runs "$R" --seed 1 --filters lslam,lslam-exact,fastslam1,fastslam2 \
    --json "$O/planar-webmap.json" >"$O/planar-webmap.txt"
# 3b. the same map as Bailey's simulator and FasterSLAM run it (180 deg laser, 9 odometry samples
#     per scan), known association, 40 and 100 particles: the speed comparison
$B bench --scenario planar-webmap --fov-deg 180 --odometry-per-scan 9 --known-assoc --runs "$R" --seed 1 \
    --filters lslam,fastslam1,fastslam2 --particles 40,100 --json "$O/planar-webmap-180.json" >"$O/planar-webmap-180.txt"
# 3c. unknown association as the real drives meet it: planar-indoor (false and missed detections,
# outliers, correlated errors, stops), every filter, unknown and known association
$B bench --scenario planar-indoor --runs "$R" --seed 1 --filters lslam,fastslam1,fastslam2 --particles 40 \
    --json "$O/planar-indoor.json" >"$O/planar-indoor.txt"
$B bench --scenario planar-indoor --runs "$R" --seed 1 --filters lslam,fastslam1,fastslam2 --particles 40 --known-assoc \
    --json "$O/planar-indoor-known.json" >"$O/planar-indoor-known.txt"
# 4. instructions per scan step (callgrind, counting only inside lslam_control and lslam_observe:
#    the filter's own work, not the tool's parsing): planar-paper at 4 and 40 particles, the
#    webmap 180 deg drive at 40 and 100
$B sim --scenario planar-paper --seed 1 --out "$O/drive" >/dev/null
$B sim --scenario planar-webmap --fov-deg 180 --odometry-per-scan 9 --seed 1 --out "$O/drive-webmap-180" >/dev/null
: >"$O/instructions.txt"
if command -v valgrind >/dev/null; then
    count() { # drive filter particles [options]
        d=$1; f=$2; n=$3; shift 3
        scans=$(grep -c '^O' "$d/log.txt")
        ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null \
             --toggle-collect=lslam_control --toggle-collect=lslam_observe $B run --filter $f --particles $n "$@" "$d" 2>&1 \
             | sed -n 's/.*Collected : \([0-9]*\).*/\1/p')
        echo "$f $n $ir $scans $(basename "$d")" | awk '{ printf "%-12s N=%-3d %12.0f instructions per scan step (lslam_control + lslam_observe / %d scans, %s)\n", $1, $2, $3 / $4, $4, $5 }' \
            >>"$O/instructions.txt"
    }
    for f in lslam lslam-exact lslam-paper fastslam1 fastslam2; do
        for n in 4 40; do count "$O/drive" $f $n; done
    done
    for f in lslam fastslam1 fastslam2; do
        for n in 40 100; do count "$O/drive-webmap-180" $f $n --known-assoc; done
    done
fi
# 5. real data (issue 3): the tree detector against the reference detections, both datasets with
#    every filter (20 filter seeds per cell, the same data), and the pictures of the paper's Figs. 5-6
$B detect >"$O/detect.txt"
$B bench --scenario car-park --runs "$R" --seed 1 --json "$O/car-park.json" >"$O/car-park.txt"
$B bench --scenario victoria-park --runs "$R" --seed 1 --json "$O/victoria-park.json" >"$O/victoria-park.txt"
$B run --dataset car-park --particles 40 --plot "$O/car-park.svg" >"$O/car-park-run.txt"
$B run --dataset victoria-park --particles 40 --plot "$O/victoria-park.svg" >"$O/victoria-park-run.txt"
$B demo --out "$O/demo" >"$O/demo.txt"
echo "results in $O"
