#!/bin/sh
# make install into a scratch prefix, the prefix then moved away from where it was installed;
# the README's firmware-style example built against it with pkg-config and run; a program built
# with other capacities than the installed library's refused clearly (not a crash); the installed
# tool reads PREFIX/share/lslam, not the source tree's data/. TAP-like output.
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
if make -s install PREFIX="$T/usr" BUILD="${BUILD:-build}" >"$T/install.out" 2>&1; then
    echo "ok 1 - make install PREFIX=...: $(cd "$T/usr" && find . -type f | wc -l) files"
else
    echo "not ok 1 - make install"; cat "$T/install.out"; exit 0
fi
# moved: nothing of the install may depend on where it was put
mv "$T/usr" "$T/moved"
P="$T/moved"
sed -i "s|^prefix=.*|prefix=$P|" "$P/lib/pkgconfig/lslam.pc"
export PKG_CONFIG_PATH="$P/lib/pkgconfig"
if cc docs/example_firmware.c $(pkg-config --cflags --libs lslam) -o "$T/example" 2>"$T/cc.out" && "$T/example" >"$T/ex.out"; then
    echo "ok 2 - the README's example builds with pkg-config and runs: $(cat "$T/ex.out")"
else
    echo "not ok 2 - the README's example: $(cat "$T/cc.out" "$T/ex.out" 2>/dev/null)"
fi
grep -q "landmarks, 11 scans" "$T/ex.out" && echo "ok 3 - the example maps its landmark from its 11 scans" \
    || echo "not ok 3 - the example's output: $(cat "$T/ex.out")"
# the same program compiled with other capacities: lslam_init refuses it by name, no crash
if cc -DLSLAM_MAX_PARTICLES=10 docs/example_firmware.c $(pkg-config --cflags --libs lslam) -o "$T/example10" \
    2>"$T/cc10.out"; then
    "$T/example10" >"$T/ex10.out" 2>&1; rc=$?
    if [ "$rc" -eq 1 ] && grep -q "compiled with other capacities than the library" "$T/ex10.out"; then
        echo "ok 4 - a program of other capacities is refused by lslam_init: $(cat "$T/ex10.out")"
    else
        echo "not ok 4 - a program of other capacities: exit $rc, $(cat "$T/ex10.out")"
    fi
else
    echo "not ok 4 - the example with -DLSLAM_MAX_PARTICLES=10: $(cat "$T/cc10.out")"
fi
# the installed tool reads its installed configuration: a change made there (and only there)
# shows in its error, which names the installed file
printf 'bogus_key = 1\n' >>"$P/share/lslam/live.conf"
out=$(env -u LSLAM_CONFIG_DIR "$P/bin/lslam" replay --can /dev/null --lcm /dev/null --config live 2>&1)
if printf '%s' "$out" | grep -q "$P/share/lslam/live.conf:[0-9]*: unknown key 'bogus_key'"; then
    echo "ok 5 - the installed tool reads PREFIX/share/lslam"
else
    echo "not ok 5 - the installed tool's configuration folder: $out"
fi
if "$P/bin/lslam" sizes 2>&1 | grep -q "build key"; then
    echo "ok 6 - lslam sizes names the installed build's capacities and key"
else
    echo "not ok 6 - lslam sizes: $("$P/bin/lslam" sizes 2>&1 | head -n 3)"
fi
