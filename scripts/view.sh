#!/bin/sh
# The viewer (tools/viewer/lslam_view.py) with the build's Python environment and message types:
#   make viewer && sh scripts/view.sh --log F.lcmlog --out view.png
# (BUILD=DIR for another build folder; any python3 with the lcm and matplotlib modules: PY=python3)
top=$(cd "$(dirname "$0")/.." && pwd)
B=${BUILD:-$top/build}
PY=${PY:-$B/venv/bin/python}
if [ ! -x "$PY" ] && [ "$PY" = "$B/venv/bin/python" ]; then
    echo "view.sh: no $PY: run 'make viewer' first (it makes the Python environment and the message types)" >&2
    exit 1
fi
LSLAM_LCMGEN_PY=${LSLAM_LCMGEN_PY:-$B/lcmgen-py} exec "$PY" "$top/tools/viewer/lslam_view.py" "$@"
