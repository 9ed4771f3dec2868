#!/usr/bin/env bash
# run-socketcan-vm.sh BUILD_DIR — the real SocketCAN test (SPEC §9, docs/protocols.md).
#
# This machine's kernel has no AF_CAN, so Debian's own kernel is booted in qemu-system-x86_64
# under TCG (software emulation; -enable-kvm does not work here) with a small initramfs:
# busybox-static, the CAN/vcan/9p/virtio modules `modprobe --show-depends` names, and an /init
# that mounts the host's / read-only over virtio-9p and chroots into it — so the normal,
# dynamically linked build/bin/test_socketcan and python-can run unchanged inside. /init
# creates vcan0 and vcan1 with iproute2's ip, starts python-can's socketcan interface as an
# echo peer (tests/interop/python_can_socketcan_peer.py), runs the gtest binary, prints
# "WALKER-VM: ..." result lines on the serial console and powers off.
#
# The kernel package is fetched once with `apt-get download` (the version linux-image-amd64
# depends on) and cached with its extracted vmlinux under BUILD_DIR/vm-cache, so a warm run
# costs only the boot (~4 s through qemu's PVH entry) and the tests.
# Exit: the test's status; 77 (skipped, with the reason printed) when qemu, busybox-static or
# kmod is missing or the kernel cannot be fetched.
set -uo pipefail
build=$(cd "${1:?usage: run-socketcan-vm.sh BUILD_DIR}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
cache=$build/vm-cache
skip() { echo "SKIPPED: $*"; exit 77; }
t_start=$(date +%s.%N)

command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 is not installed (tools/install-deps.sh installs qemu-system-x86)"
# (grep reads the whole list: with -q it would exit early, and pipefail would see busybox's
# SIGPIPE as a failure.)
[[ -x /bin/busybox ]] && /bin/busybox --list | grep -x cpio >/dev/null || skip "busybox-static is not installed"
command -v modprobe >/dev/null && command -v depmod >/dev/null || skip "kmod (modprobe, depmod) is not installed"
[[ -x $build/bin/test_socketcan ]] || { echo "run-socketcan-vm: $build/bin/test_socketcan is not built" >&2; exit 1; }
mkdir -p "$cache"

# --- the kernel: Debian's, the one linux-image-amd64 depends on (cached) ---------------------
pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
if [[ -z $pkg ]]; then
  # No package index: use whatever kernel is already cached.
  pkg=$(ls "$cache" 2>/dev/null | sed -n 's/^\(linux-image-.*\)\.ready$/\1/p' | tail -1)
  [[ -n $pkg ]] || skip "apt cannot resolve linux-image-amd64 and nothing is cached in $cache"
fi
kdir=$cache/$pkg
if [[ ! -f $cache/$pkg.ready ]]; then
  echo "run-socketcan-vm: fetching $pkg (once; cached in $cache)"
  rm -rf "$kdir" && mkdir -p "$kdir"
  (cd "$kdir" && apt-get download -q "$pkg" >/dev/null 2>"$kdir/download.log") ||
    skip "cannot download $pkg: $(tail -1 "$kdir/download.log")"
  dpkg-deb -x "$kdir"/*.deb "$kdir/root" && rm -f "$kdir"/*.deb
  kver=$(ls "$kdir/root/lib/modules")
  depmod -b "$kdir/root" "$kver"
  # The uncompressed vmlinux boots through qemu's PVH entry: ~4 s to the test instead of ~10 s
  # for the compressed bzImage. Debian's is xz-compressed: find the stream and unpack it.
  /usr/bin/python3 - "$kdir/root/boot/vmlinuz-$kver" "$kdir/vmlinux" <<'PY' || skip "cannot extract vmlinux"
import lzma, sys
data = open(sys.argv[1], "rb").read()
at = data.find(b"\xfd7zXZ\x00")
if at < 0:
    sys.exit("no xz stream in " + sys.argv[1])
out = lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(data[at:])
open(sys.argv[2], "wb").write(out)
PY
  echo "$kver" >"$cache/$pkg.ready"
fi
kver=$(cat "$cache/$pkg.ready")

# --- the initramfs: busybox, the modules in dependency order, /init -------------------------
rd=$cache/initramfs
rm -rf "$rd" && mkdir -p "$rd"/{bin,dev,proc,sys,host,mod}
cp /bin/busybox "$rd/bin/busybox"
: >"$rd/modules"
for m in virtio_pci 9pnet_virtio 9p can-raw vcan; do
  modprobe -d "$kdir/root" -S "$kver" --show-depends "$m" | awk '$1 == "insmod" {print $2}'
done | awk '!seen[$0]++' | while read -r ko; do
  cp "$ko" "$rd/mod/"
  basename "$ko" >>"$rd/modules"
done
# The guest's writable scratch is /dev/shm, not /tmp: the checkout itself may live under /tmp
# (CI clones there), and a tmpfs over /tmp would hide it from the guest.
ready=/dev/shm/python-can-peer.ready
cat >"$rd/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for m in \$(cat /modules); do insmod /mod/\$m || echo "WALKER-VM: insmod \$m failed"; done
mount -t 9p -o trans=virtio,version=9p2000.L,ro,cache=loose,msize=512000 hostroot /host ||
  echo "WALKER-VM: cannot mount the host root"
mount -t proc proc /host/proc; mount -t sysfs sys /host/sys; mount -t devtmpfs dev /host/dev
mkdir -p /host/dev/shm && mount -t tmpfs shm /host/dev/shm
echo "WALKER-VM: kernel \$(uname -r) up after \$(cut -d' ' -f1 /proc/uptime) s (guest clock)"
for i in vcan0 vcan1; do
  chroot /host /sbin/ip link add dev \$i type vcan && chroot /host /sbin/ip link set \$i up
done
chroot /host /sbin/ip -br link show type vcan
chroot /host /usr/bin/env TMPDIR=/dev/shm /usr/bin/python3 $src/tests/interop/python_can_socketcan_peer.py vcan0 $ready &
peer=\$!
chroot /host /usr/bin/env TMPDIR=/dev/shm WALKER_CAN_INTERFACE=vcan0 WALKER_PYTHON_CAN_READY=$ready \
  $build/bin/test_socketcan --gtest_color=no
echo "WALKER-VM: gtest rc=\$?"
wait \$peer
echo "WALKER-VM: python-can peer rc=\$?"
poweroff -f
INIT
chmod +x "$rd/init"
(cd "$rd" && find . | /bin/busybox cpio -o -H newc 2>/dev/null | gzip -1 >"$cache/initramfs.gz")
t_ready=$(date +%s.%N)

# --- boot ----------------------------------------------------------------------------------
log=$build/vm-cache/console.log
timeout 900 qemu-system-x86_64 -machine q35,accel=tcg -cpu qemu64 -m 1024 -smp 1 \
  -nographic -nodefaults -serial stdio -no-reboot \
  -kernel "$kdir/vmlinux" -initrd "$cache/initramfs.gz" -append "console=ttyS0 quiet panic=-1" \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  2>&1 | tr -d '\r' | tee "$log" | sed -e 's/^Booting from ROM\.*//' -e '/SeaBIOS/d'
t_end=$(date +%s.%N)
awk -v a="$t_start" -v b="$t_ready" -v c="$t_end" \
  'BEGIN { printf "run-socketcan-vm: set-up %.1f s, qemu %.1f s, total %.1f s\n", b - a, c - b, c - a }'
grep -q '^WALKER-VM: gtest rc=0$' "$log" || { echo "run-socketcan-vm: the SocketCAN tests failed in the VM"; exit 1; }
grep -q '^WALKER-VM: python-can peer rc=0$' "$log" || { echo "run-socketcan-vm: the python-can peer failed"; exit 1; }
grep -q '\[  SKIPPED \]' "$log" && { echo "run-socketcan-vm: tests were skipped inside the VM"; exit 1; }
echo "run-socketcan-vm: PASSED inside the VM"
