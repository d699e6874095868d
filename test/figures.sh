#!/bin/sh
# The sizes README.md quotes, against the build: the host build's state (`lslam sizes`) and the
# firmware configuration's (ports/cortex-m4/lslam_user_config.h) compiled for the Cortex-M4F -
# each struct's size read from a symbol of that size. A change that moves a size fails here and
# names the figure to update. TAP output.
BUILD=${BUILD:-build}
BIN="$BUILD/bin/lslam"
n=0
fail=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
nok() { n=$((n + 1)); echo "not ok $n - $1"; fail=1; }
# 17598544 -> "17 598 544"
spaced() { echo "$1" | sed -e ':a' -e 's/\([0-9]\)\([0-9]\{3\}\)\($\| \)/\1 \2\3/' -e 'ta'; }
quoted() { # figure, its bytes, what it is
    s=$(spaced "$2")
    if grep -q -- "$s bytes" README.md; then ok "README: $3 is $s bytes"; else nok "README: $3 is $s bytes by the build; README.md does not say so ($1)"; fi
}
host=$("$BIN" sizes | awk '/^sizeof\(lslam_filter_t\)/ { print $3 }')
[ -n "$host" ] && quoted host "$host" "the default host filter state" || nok "lslam sizes printed no filter size"
if ! command -v arm-none-eabi-gcc >/dev/null 2>&1; then
    n=$((n + 1)); echo "ok $n - firmware figures # SKIP no arm-none-eabi-gcc"
else
    T=$(mktemp -d)
    trap 'rm -rf "$T"' EXIT
    cat >"$T/sizes.c" <<'C'
#include "lslam/detect.h"
#include "lslam/filter3.h"
#include "lslam/lslam.h"
#include "lslam/runner.h"
char sz_filter[sizeof(lslam_filter_t)];
char sz_particle[sizeof(lslam_particle_t)];
char sz_landmark[sizeof(lslam_landmark_t)];
char sz_runner[sizeof(lslam_runner_t)];
char sz_scratch[sizeof(lslam_detect_scratch_t)];
char sz_filter3[sizeof(lslam3_filter_t)];
char sz_particle3[sizeof(lslam3_particle_t)];
char sz_landmark3[sizeof(lslam3_landmark_t)];
char sz_stack3[sizeof(((lslam3_filter_t *)0)->W)];
char sz_passes3[sizeof(((lslam3_filter_t *)0)->M) + sizeof(((lslam3_filter_t *)0)->G)];
C
    if arm-none-eabi-gcc -Iinclude -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c11 \
        -DLSLAM_USER_CONFIG='"lslam_user_config.h"' -Iports/cortex-m4 -c "$T/sizes.c" -o "$T/sizes.o"; then
        size() { arm-none-eabi-nm -S -t d "$T/sizes.o" | awk -v s="sz_$1" '$4 == s { print $2 + 0 }'; }
        quoted filter "$(size filter)" "the firmware filter state"
        quoted particle "$(size particle)" "a firmware particle"
        quoted runner "$(size runner)" "the firmware runner"
        quoted scratch "$(size scratch)" "the detectors' scratch"
        quoted filter3 "$(size filter3)" "the firmware 6-DoF filter state"
        quoted particle3 "$(size particle3)" "a firmware 6-DoF particle"
        quoted stack3 "$(size stack3)" "the 6-DoF proposal's stacked innovation"
        quoted passes3 "$(size passes3)" "the 6-DoF dense update's passes"
        l=$(size landmark); grep -q "x $l bytes" README.md && ok "README: a planar landmark is $l bytes" \
            || nok "README: a planar landmark is $l bytes by the build ('landmarks x $l bytes')"
        l=$(size landmark3); grep -q "records of $l bytes" README.md && ok "README: a 6-DoF landmark is $l bytes" \
            || nok "README: a 6-DoF landmark record is $l bytes by the build"
    else
        nok "the firmware configuration does not compile for the Cortex-M4F"
    fi
fi
echo "1..$n"
exit $fail
