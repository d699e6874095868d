#!/bin/sh
# Runs a test script inside a small VM with Debian's own kernel, which has SocketCAN (the host's
# kernel may not): QEMU boots it with an initramfs of busybox and the 9p modules, the host's root
# read-only over 9p, and a writable share; inside, the script runs chrooted in the host's root
# with can, can-raw, can-dev and vcan loaded and vcan0 up, and multicast routed on lo. The
# script's output and exit status come back through the share.
#   sh test/vm/run.sh SHARE_DIR SCRIPT [ARGS...]   (SCRIPT: an absolute path on the host)
# Exit status: the script's; 77 when no VM can be booted here (no kernel, QEMU or busybox).
set -u
SHARE=$(cd "$1" && pwd)
shift
SCRIPT=$1
shift
REPO=$(pwd) # mounted again at its own path: the tmpfs on /tmp would hide a checkout under /tmp
KVER=$(ls /lib/modules 2>/dev/null | while read -r v; do [ -f "/boot/vmlinuz-$v" ] && echo "$v"; done | sort | tail -n 1)
if [ -z "$KVER" ] || ! command -v qemu-system-x86_64 >/dev/null || [ ! -x /bin/busybox ]; then
    echo "vm: no kernel in /boot with its modules, no qemu-system-x86_64 or no busybox (apt-get install linux-image-amd64 qemu-system-x86 busybox-static)"
    exit 77
fi
M=/lib/modules/$KVER/kernel
I=$SHARE/initramfs
rm -rf "$I"
mkdir -p "$I/bin" "$I/mods" "$I/proc" "$I/sys" "$I/dev" "$I/newroot" "$I/share"
cp /bin/busybox "$I/bin/"
for a in sh mount insmod chroot echo cat sleep umount mkdir; do ln -s busybox "$I/bin/$a"; done
for m in drivers/virtio/virtio_ring drivers/virtio/virtio drivers/virtio/virtio_pci_modern_dev \
         drivers/virtio/virtio_pci_legacy_dev drivers/virtio/virtio_pci fs/netfs/netfs fs/fscache/fscache \
         net/9p/9pnet net/9p/9pnet_virtio fs/9p/9p; do
    [ -f "$M/$m.ko" ] && cp "$M/$m.ko" "$I/mods/"
done
cat >"$I/init" <<INIT
#!/bin/sh
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in virtio_ring virtio virtio_pci_modern_dev virtio_pci_legacy_dev virtio_pci netfs fscache 9pnet 9pnet_virtio 9p; do
    [ -f /mods/\$m.ko ] && insmod /mods/\$m.ko
done
mount -t 9p -o trans=virtio,version=9p2000.L,ro hostroot /newroot
mount -t proc proc /newroot/proc
mount -t sysfs sys /newroot/sys
mount -t devtmpfs dev /newroot/dev
mount -t tmpfs tmp /newroot/tmp
mkdir -p /newroot$REPO /newroot$SHARE 2>/dev/null
mount -t 9p -o trans=virtio,version=9p2000.L,ro repo /newroot$REPO
mount -t 9p -o trans=virtio,version=9p2000.L share /newroot$SHARE
chroot /newroot /bin/sh -c '
    for m in net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan; do
        insmod $M/\$m.ko 2>/dev/null
    done
    ip link set lo up; ip route add 224.0.0.0/4 dev lo
    ip link add dev vcan0 type vcan && ip link set up vcan0
    cd $(pwd) && sh $SCRIPT $* >$SHARE/vm.out 2>&1; echo \$? >$SHARE/vm.rc'
echo o > /proc/sysrq-trigger
sleep 5
INIT
chmod +x "$I/init"
(cd "$I" && find . | cpio -o -H newc 2>/dev/null | gzip -1 >"$SHARE/initramfs.gz")
rm -f "$SHARE/vm.rc" "$SHARE/vm.out"
ACCEL=""
# KVM is not used by default: nested, it hung on these machines; plain TCG boots in seconds
if [ -w /dev/kvm ] && [ "${LSLAM_VM_KVM:-0}" = 1 ]; then ACCEL="-enable-kvm -cpu host"; fi
timeout "${LSLAM_VM_TIMEOUT:-120}" qemu-system-x86_64 $ACCEL -m 1024 -smp 2 -nographic -no-reboot \
    -kernel "/boot/vmlinuz-$KVER" -initrd "$SHARE/initramfs.gz" -append "console=ttyS0 quiet panic=-1" \
    -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on \
    -virtfs "local,path=$REPO,mount_tag=repo,security_model=none,readonly=on" \
    -virtfs "local,path=$SHARE,mount_tag=share,security_model=none" >"$SHARE/qemu.out" 2>&1 </dev/null
if [ ! -f "$SHARE/vm.rc" ]; then
    echo "vm: the VM did not run the test (qemu: $(tail -n 3 "$SHARE/qemu.out" | tr '\n' ' '))"
    exit 77
fi
cat "$SHARE/vm.out"
exit "$(cat "$SHARE/vm.rc")"
