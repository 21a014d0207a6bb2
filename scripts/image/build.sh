#!/bin/bash
# scripts/image/build.sh - the flashable image of the real-time PC (make image).
#
#   build.sh [--debs DIR] [--out FILE] [--cache DIR] [--size MIB] [--mirror URL]
#
# Writes FILE (default build/image/modicas-rt.img): a raw GPT disk image, one
# EFI system partition (systemd-boot, the kernel, its initrd) and one ext4 root
# file system, Debian 12 (bookworm) with linux-image-rt-amd64, the modicas
# packages of DIR (default build/deb/*.deb) installed, modicasd.service enabled,
# can0 configured, a login on the serial console ttyS0 and on tty1.
# docs/deployment.md says how to flash and boot it.
#
# Three stages, each a function of its inputs only:
#   base   mmdebstrap of Debian's packages      -> CACHE/base-<key>/ (a root directory, cached:
#          the key is a hash of the package list, the suite and the mirror)
#   root   base + DIR/*.deb + scripts/image/overlay + the settings below
#          -> build/image/root/ (a directory; rebuilt every time)
#   disk   root -> FILE, without loop devices or mounts: mkfs.ext4 -d, an ESP
#          made with mtools, sfdisk, dd at the partitions' offsets.
# Needs (scripts/install-deps.sh): mmdebstrap, fdisk (sfdisk), mtools,
# dosfstools, e2fsprogs; root (chroot and file ownership in the image).
#
# Exit codes: 0 image written, 1 a stage failed, 2 usage.
set -euo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
TOP=$(cd "$HERE/../.." && pwd)
DEBS=$TOP/build/deb
OUT=$TOP/build/image/modicas-rt.img
CACHE=$TOP/build/image/cache
SIZE_MIB=2048
ESP_MIB=256
MIRROR=http://deb.debian.org/debian
SUITE=bookworm

usage() { sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
    case "$1" in
    --debs) DEBS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --cache) CACHE=$2; shift 2 ;;
    --size) SIZE_MIB=$2; shift 2 ;;
    --mirror) MIRROR=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "build.sh: unknown argument '$1' (--help)" >&2; exit 2 ;;
    esac
done

# Debian's packages of the image. The modicas packages' own dependencies
# (libddsc, libinih, ...) come in the root stage, by apt, from their control files.
BASE_PKGS=(
    linux-image-rt-amd64 initramfs-tools systemd systemd-sysv systemd-boot-efi
    udev kmod dbus libpam-systemd iproute2 can-utils ethtool openssh-server
    systemd-timesyncd ca-certificates less procps nano sudo bash-completion
    linuxptp
)

log() { printf '[image %(%H:%M:%S)T] %s\n' -1 "$*" >&2; }

stage_base() {
    local key
    key=$(printf '%s\n' "$SUITE" "$MIRROR" "${BASE_PKGS[@]}" | sha256sum | cut -c1-12)
    BASE_DIR=$CACHE/base-$key
    if [ -d "$BASE_DIR/usr" ]; then
        log "base: cached $BASE_DIR"
        return 0
    fi
    rm -rf "$BASE_DIR.part"
    mkdir -p "$CACHE"
    log "base: mmdebstrap $SUITE from $MIRROR (first time: several minutes)"
    local comma
    comma=$(IFS=,; echo "${BASE_PKGS[*]}")
    mmdebstrap --mode=root --format=directory --variant=important --components=main \
        --include="$comma" \
        --aptopt='APT::Install-Recommends "false"' \
        --dpkgopt='path-exclude=/usr/share/doc/*' --dpkgopt='path-include=/usr/share/doc/*/copyright' \
        --dpkgopt='path-include=/usr/share/doc/modicas*' \
        --dpkgopt='path-exclude=/usr/share/locale/*' --dpkgopt='path-exclude=/usr/share/man/*' \
        "$SUITE" "$BASE_DIR.part" \
        "deb $MIRROR $SUITE main" \
        "deb $MIRROR $SUITE-updates main" \
        "deb http://deb.debian.org/debian-security $SUITE-security main"
    mv "$BASE_DIR.part" "$BASE_DIR"
    log "base: $(du -sh "$BASE_DIR" | cut -f1) in $BASE_DIR"
}

# in_root CMD...: CMD in the image's root, with /proc, /sys, /dev in a mount
# namespace of its own (they vanish with it, also when CMD fails).
# With APT_CACHE set, that directory is the root's /var/cache/apt/archives
# (the downloaded packages are kept for the next build).
in_root() {
    unshare --mount --propagation private -- /bin/sh -ec '
        r=$1; shift
        mount -t proc proc "$r/proc"; mount --rbind /sys "$r/sys"; mount --rbind /dev "$r/dev"
        mount -t tmpfs tmpfs "$r/run"
        [ -z "${APT_CACHE:-}" ] || mount --bind "$APT_CACHE" "$r/var/cache/apt/archives"
        exec chroot "$r" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LC_ALL=C.UTF-8 \
            DEBIAN_FRONTEND=noninteractive "$@"' in_root "$ROOT" "$@"
}

stage_root() {
    ROOT=$(dirname "$OUT")/root
    local debs=()
    shopt -s nullglob
    debs=("$DEBS"/*.deb)
    shopt -u nullglob
    [ ${#debs[@]} -gt 0 ] || { echo "build.sh: no packages in $DEBS (make deb first)" >&2; exit 1; }
    log "root: $ROOT from the base, packages: $(cd "$DEBS" && ls -- *.deb | tr '\n' ' ')"
    rm -rf "$ROOT"
    cp -a "$BASE_DIR" "$ROOT"
    mkdir -p "$ROOT/tmp/modicas-debs"
    cp -- "${debs[@]}" "$ROOT/tmp/modicas-debs/"
    cp /etc/resolv.conf "$ROOT/etc/resolv.conf"
    # the packages and their dependencies (from Debian's mirror, by apt)
    mkdir -p "$CACHE/apt-archives/partial"
    APT_CACHE=$CACHE/apt-archives in_root sh -ec 'apt-get update -qq
        apt-get install -y -q --no-install-recommends /tmp/modicas-debs/*.deb'
    in_root apt-get clean
    rm -rf "$ROOT/tmp/modicas-debs" "$ROOT"/var/lib/apt/lists/*_dists_* "$ROOT/etc/resolv.conf"
    # the image's own files (network, first boot, the ESP hooks)
    cp -a "$HERE/overlay/." "$ROOT/"
    # console login: root / modicas, to be changed at the first login
    in_root sh -ec 'echo root:modicas | chpasswd; passwd -e root >/dev/null'
    # machine identity and SSH host keys are made on the first boot, per PC
    : > "$ROOT/etc/machine-id"
    rm -f "$ROOT/var/lib/dbus/machine-id" "$ROOT"/etc/ssh/ssh_host_*
    ln -sf /usr/share/zoneinfo/Etc/UTC "$ROOT/etc/localtime"; echo Etc/UTC > "$ROOT/etc/timezone"
    in_root sh -ec 'systemctl enable systemd-networkd.service modicas-firstboot.service serial-getty@ttyS0.service
        systemctl disable systemd-networkd-wait-online.service 2>/dev/null || true
        # nothing that downloads, upgrades, scrubs or trims by itself next to
        # the arm (updates are done by hand: docs/deployment.md, "Updating")
        systemctl mask apt-daily.timer apt-daily-upgrade.timer e2scrub_all.timer \
            e2scrub_reap.service fstrim.timer man-db.timer dpkg-db-backup.timer 2>/dev/null
        # systemd-networkd configures the network; ifupdown would only raise lo
        apt-get purge -y -q ifupdown >/dev/null
        if [ -f /lib/systemd/system/modicasd.service ]; then systemctl enable modicasd.service
        else echo "build.sh: the packages installed no modicasd.service" >&2; exit 1; fi'
    # the partitions by their GPT ids (stage_disk gives them these). The
    # initrd mounts the root read-only without checking it (its fsck hook
    # cannot resolve a PARTUUID of a disk that is not there at build time);
    # systemd-fsck-root checks it before it is remounted read-write.
    esp_uuid=$(cat /proc/sys/kernel/random/uuid)
    root_uuid=$(cat /proc/sys/kernel/random/uuid)
    echo "root=PARTUUID=$root_uuid ro console=tty0 console=ttyS0,115200n8 loglevel=4" > "$ROOT/etc/kernel/cmdline"
    cat > "$ROOT/etc/fstab" <<FSTAB
# modicas image (scripts/image/build.sh)
PARTUUID=$root_uuid  /          ext4  errors=remount-ro  0 1
PARTUUID=$esp_uuid   /boot/efi  vfat  umask=0077,nofail  0 0
FSTAB
    mkdir -p "$ROOT/boot/efi"
    KVER=$(ls "$ROOT"/boot/vmlinuz-*-rt-amd64 | sed 's|.*/vmlinuz-||' | sort -V | tail -n1)
    [ -n "$KVER" ] && [ -f "$ROOT/boot/initrd.img-$KVER" ] || { echo "build.sh: no RT kernel/initrd in the root" >&2; exit 1; }
    log "root: kernel $KVER, $(du -sh "$ROOT" | cut -f1)"
}

# sizes in 512-byte sectors; partitions 1 MiB aligned
stage_disk() {
    local work mib=2048 esp_s root_s root_mib used_mib total_mib fs_uuid
    work=$(dirname "$OUT")/parts
    rm -rf "$work"; mkdir -p "$work"
    fs_uuid=$(cat /proc/sys/kernel/random/uuid)
    used_mib=$(du -s --block-size=1M "$ROOT" | cut -f1)
    # root: what is there + 40 % + 256 MiB for logs and updates; the first
    # boot grows it to the end of the disk (modicas-firstboot)
    root_mib=$(( (used_mib * 14 / 10 + 256 + 63) / 64 * 64 ))
    total_mib=$(( 1 + ESP_MIB + root_mib + 1 ))
    if [ "$SIZE_MIB" -gt "$total_mib" ]; then
        root_mib=$(( SIZE_MIB - 2 - ESP_MIB )); total_mib=$SIZE_MIB
    fi
    esp_s=$(( ESP_MIB * mib )); root_s=$(( root_mib * mib ))


    log "disk: ESP ${ESP_MIB} MiB (systemd-boot, kernel $KVER), root ${root_mib} MiB ext4"
    mkfs.vfat -C -F 32 -n MODICAS-ESP "$work/esp.img" $(( ESP_MIB * 1024 )) >/dev/null
    local m="mmd -i $work/esp.img" c="mcopy -i $work/esp.img"
    $m ::/EFI ::/EFI/BOOT ::/loader ::/loader/entries ::/modicas
    $c "$ROOT/usr/lib/systemd/boot/efi/systemd-bootx64.efi" ::/EFI/BOOT/BOOTX64.EFI
    $c "$ROOT/boot/vmlinuz-$KVER" "::/modicas/vmlinuz-$KVER"
    $c "$ROOT/boot/initrd.img-$KVER" "::/modicas/initrd.img-$KVER"
    printf 'default modicas.conf\ntimeout 3\nconsole-mode keep\n' > "$work/loader.conf"
    printf 'title   modicas (Debian 12, %s)\nlinux   /modicas/vmlinuz-%s\ninitrd  /modicas/initrd.img-%s\noptions %s\n' \
        "$KVER" "$KVER" "$KVER" "$(cat "$ROOT/etc/kernel/cmdline")" > "$work/modicas.conf"
    $c "$work/loader.conf" ::/loader/loader.conf
    $c "$work/modicas.conf" ::/loader/entries/modicas.conf

    mkfs.ext4 -q -F -L modicas-root -U "$fs_uuid" -E root_owner=0:0 -d "$ROOT" "$work/root.img" "${root_mib}M"

    rm -f "$OUT.part"
    truncate -s "${total_mib}M" "$OUT.part"
    sfdisk -q "$OUT.part" <<TABLE
label: gpt
first-lba: 2048
start=2048, size=$esp_s, type=C12A7328-F81F-11D2-BA4B-00A0C93EC93B, uuid=$esp_uuid, name="ESP"
start=$(( 2048 + esp_s )), size=$root_s, type=4F68BCE3-E8CD-4DB1-96E7-FBCAF984B709, uuid=$root_uuid, name="modicas-root"
TABLE
    dd if="$work/esp.img" of="$OUT.part" bs=1M seek=1 conv=notrunc,sparse status=none
    dd if="$work/root.img" of="$OUT.part" bs=1M seek=$(( 1 + ESP_MIB )) conv=notrunc,sparse status=none
    mv "$OUT.part" "$OUT"
    rm -rf "$work"
    (cd "$(dirname "$OUT")" && sha256sum "$(basename "$OUT")" > "$(basename "$OUT").sha256")
    log "disk: $OUT, $total_mib MiB ($(du -h "$OUT" | cut -f1) allocated), kernel $KVER"
}

# All in functions, called from the last line: bash has read the whole file
# before anything runs (editing it during a build cannot change that build).
main() {
    [ "$(id -u)" = 0 ] || { echo "build.sh: needs root (chroot, file owners in the image)" >&2; exit 1; }
    T0=$(date +%s)
    mkdir -p "$(dirname "$OUT")"
    stage_base
    stage_root
    stage_disk
    log "done in $(( $(date +%s) - T0 )) s"
}
main; exit $?
