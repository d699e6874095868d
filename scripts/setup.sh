#!/bin/sh
# Installs what lslam needs from Debian (run as root, or with sudo). The same command runs in CI.
# libglib2.0-dev: lcm.pc needs glib-2.0 but liblcm-dev does not pull it.
set -e
if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { echo 'setup.sh: run as root (sudo is not installed)' >&2; exit 1; }
    exec sudo sh "$0" "$@"
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends \
    build-essential pkg-config libcmocka-dev libeigen3-dev \
    liblcm-dev liblcm-bin libglib2.0-dev libgpiod-dev can-utils \
    gcc-arm-none-eabi libnewlib-arm-none-eabi cppcheck python3-venv iproute2 \
    linux-image-amd64 qemu-system-x86 busybox-static clang libclang-rt-14-dev clang-tidy-14 qemu-system-arm
# linux-image-amd64, qemu-system-x86, busybox-static: a small VM with Debian's kernel, which has
# SocketCAN, for the tests on a real vcan interface (test/vcan.sh; nothing boots it on the host)
# cantools (PyPI; Debian has none): the DBC's C code generator and an independent encoder that the
# CAN tests check the decoder against, in a virtual environment of the build folder
cd "$(dirname "$0")/.."
make -s venv
