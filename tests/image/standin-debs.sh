#!/bin/bash
# tests/image/standin-debs.sh OUTDIR [BINDIR] - three throwaway packages
# (modicas, modicas-host, modicas-sim) made with dpkg-deb from build/bin,
# for trying the image pipeline before `make deb` exists on the branch.
# Not a release: the real packages are `make deb`'s (build/deb/). Version
# 0~standin; dependencies from `dpkg -S` of the libraries ldd names.
set -euo pipefail
out=$1; bin=${2:-build/bin}
mkdir -p "$out"; work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
deps() {  # the Debian packages of the shared libraries of $@
    ldd "$@" | awk '/=> \//{print $3}' | sort -u | while read -r l; do
        dpkg -S "$(readlink -f "$l")" 2>/dev/null || dpkg -S "$l" 2>/dev/null || true
    done | cut -d: -f1 | sort -u | paste -sd, | sed 's/,/, /g'
}
pkg() {  # name description files...
    local name=$1 desc=$2 d=$work/$1; shift 2
    mkdir -p "$d/DEBIAN"
    cat > "$d/DEBIAN/control" <<CTL
Package: $name
Version: 0~standin
Architecture: amd64
Maintainer: modicas <modicas@localhost>
Depends: $DEPS
Description: $desc (stand-in package for the image pipeline)
CTL
    [ -f "$d/DEBIAN/conffiles.in" ] && mv "$d/DEBIAN/conffiles.in" "$d/DEBIAN/conffiles"
    dpkg-deb --root-owner-group -Zxz --build "$d" "$out/${name}_0~standin_amd64.deb" >/dev/null
}
# modicas: modicasd, its configuration, the unit
d=$work/modicas; mkdir -p "$d/usr/bin" "$d/etc/modicas" "$d/lib/systemd/system" "$d/DEBIAN"
cp "$bin/modicasd" "$d/usr/bin/"
sed -e 's/^instance = mujoco /instance = pa10_can /' -e 's/^clock = sim /clock = realtime /' \
    config/modicasd.ini > "$d/etc/modicas/modicasd.ini"
echo /etc/modicas/modicasd.ini > "$d/DEBIAN/conffiles.in"
cat > "$d/lib/systemd/system/modicasd.service" <<'UNIT'
[Unit]
Description=modicas controller (stand-in unit)
After=network.target
[Service]
Type=simple
ExecStartPre=-/sbin/ip link set can0 down
ExecStartPre=/sbin/ip link set can0 type can bitrate 1000000 restart-ms 100
ExecStartPre=/sbin/ip link set can0 txqueuelen 128 up
EnvironmentFile=-/etc/default/modicasd
ExecStart=/usr/bin/modicasd --config /etc/modicas/modicasd.ini --hal pa10_can --clock realtime $MODICASD_ARGS
Restart=on-failure
RestartSec=2
LimitRTPRIO=99
LimitMEMLOCK=infinity
[Install]
WantedBy=multi-user.target
UNIT
DEPS="$(deps "$bin/modicasd"), iproute2"; pkg modicas "modicas target"
d=$work/modicas-host; mkdir -p "$d/usr/bin"; cp "$bin/modicas" "$d/usr/bin/"
DEPS=$(deps "$bin/modicas"); pkg modicas-host "modicas host tools"
d=$work/modicas-sim; mkdir -p "$d/usr/bin"; cp "$bin/pa10-sim" "$d/usr/bin/"
DEPS=$(deps "$bin/pa10-sim"); pkg modicas-sim "modicas simulated PA10 drives"
ls -la "$out"
