#!/bin/sh
# make install into a scratch prefix; the README's firmware-style example built against it with
# pkg-config and run; the installed tool finds its data. TAP-like output.
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
if make -s install PREFIX="$T/usr" BUILD="${BUILD:-build}" >"$T/install.out" 2>&1; then
    echo "ok 1 - make install PREFIX=...: $(cd "$T/usr" && find . -type f | wc -l) files"
else
    echo "not ok 1 - make install"; cat "$T/install.out"; exit 0
fi
export PKG_CONFIG_PATH="$T/usr/lib/pkgconfig"
if cc docs/example_firmware.c $(pkg-config --cflags --libs lslam) -o "$T/example" 2>"$T/cc.out" && "$T/example" >"$T/ex.out"; then
    echo "ok 2 - the README's example builds with pkg-config and runs: $(cat "$T/ex.out")"
else
    echo "not ok 2 - the README's example: $(cat "$T/cc.out" "$T/ex.out" 2>/dev/null)"
fi
grep -q "landmarks, 11 scans" "$T/ex.out" && echo "ok 3 - the example maps its landmark from its 11 scans" \
    || echo "not ok 3 - the example's output: $(cat "$T/ex.out")"
# the installed tool, moved away from the source tree's data/, finds PREFIX/share/lslam
if LSLAM_CONFIG_DIR= "$T/usr/bin/lslam" live --config "$T/usr/share/lslam/live.conf" --duration 0.1 2>&1 | grep -q "CAN\|live:"; then
    echo "ok 4 - the installed tool reads its installed configuration"
else
    echo "not ok 4 - the installed tool and its configuration"
fi
