#!/usr/bin/env bash
# deb_test.sh - the packages of `make deb` (docs/deployment.md "Packages").
#
#   tests/deb/deb_test.sh BUILD              every check below (make deb-test)
#   tests/deb/deb_test.sh --root-only BUILD  only BUILD/deb/root: the target
#       package alone installed into an empty root, for the vcan VM's pkg_ptp
#
# Checks: the three packages and their fields (version, computed Depends,
# the conffile); lintian without errors (warnings printed); installed with
# dpkg --root into a throwaway root (maintainer scripts run chrootless with
# DPKG_ROOT: the unit enabled offline); the installed files at the
# contract's paths; the installed ini parses and names pa10_can/realtime;
# the generator's drop-in; can-setup's ip commands; systemd-analyze verify
# clean (and a broken copy not); sd_notify and the watchdog of the packaged
# modicasd (notify_test.py); the module contract (no MuJoCo, EGL, OpenGL or
# PNG in modicasd, no source-tree path in an installed binary) once
# BUILD/lib/modicas/hal_mujoco.so exists; libmodicas (soname, pkg-config, a
# program built against the installed headers) once libmodicas.so exists;
# remove keeps the conffile, purge removes it and the enablement.
# Exit 0 pass, 1 a check failed.
set -uo pipefail
ROOT_ONLY=0
[ "${1:-}" = --root-only ] && { ROOT_ONLY=1; shift; }
BUILD=$(cd "${1:-build}" && pwd)
SRC=$(cd "$(dirname "$0")/../.." && pwd)
DEBS=$BUILD/deb
VER=$(cat "$DEBS/version")
T=$BUILD/deb-test
fails=0
ok()   { echo "ok   $*"; }
bad()  { echo "FAIL $*"; fails=$((fails + 1)); }
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; fi; }

new_root() { # DIR: an empty root with a dpkg database
  rm -rf "$1"
  mkdir -p "$1/var/lib/dpkg/info" "$1/var/lib/dpkg/updates" "$1/var/lib/dpkg/triggers"
  : > "$1/var/lib/dpkg/status"
}
dpkg_root() { # ROOT ARGS...
  local r=$1; shift
  dpkg --root="$r" --force-script-chrootless --force-depends --force-unsafe-io "$@"
}
MOD=$DEBS/modicas_${VER}_amd64.deb HOST=$DEBS/modicas-host_${VER}_amd64.deb SIM=$DEBS/modicas-sim_${VER}_amd64.deb

if [ "$ROOT_ONLY" = 1 ]; then
  new_root "$DEBS/root"
  dpkg_root "$DEBS/root" -i "$MOD" > "$DEBS/root.log" 2>&1 || { cat "$DEBS/root.log"; exit 1; }
  [ -x "$DEBS/root/usr/bin/modicasd" ] || { echo "deb_test: no modicasd in $DEBS/root"; exit 1; }
  echo "deb_test: $DEBS/root has the modicas package alone ($VER)"
  exit 0
fi

rm -rf "$T"; mkdir -p "$T"
MODULE=0; [ -f "$BUILD/lib/modicas/hal_mujoco.so" ] && MODULE=1
SHLIB=0; ls "$BUILD"/lib/libmodicas.so.0.* >/dev/null 2>&1 && SHLIB=1

# ---- the packages ------------------------------------------------------------------
for f in "$MOD" "$HOST" "$SIM"; do
  check "$(basename "$f") exists ($(stat -c %s "$f" 2>/dev/null) bytes)" test -s "$f"
done
case "$VER" in
  *[!0-9A-Za-z.+~]*|'') bad "version '$VER' is not a Debian upstream version" ;;
  *) check "version $VER is valid and sorts above 0.8" dpkg --compare-versions "$VER" gt 0.8 ;;
esac
check "modicas Version field is $VER" test "$(dpkg-deb -f "$MOD" Version)" = "$VER"
dep=$(dpkg-deb -f "$MOD" Depends)
check "modicas Depends computed (libc6, libddsc, libinih, iproute2): $dep" \
  bash -c "grep -q 'libc6 (>=' <<<'$dep' && grep -q libddsc <<<'$dep' && grep -q libinih <<<'$dep' && grep -q iproute2 <<<'$dep'"
check "modicas-host Depends computed (libddsc)" bash -c "dpkg-deb -f '$HOST' Depends | grep -q libddsc"
check "modicas-sim Depends computed (libc6)" bash -c "dpkg-deb -f '$SIM' Depends | grep -q 'libc6 (>='"
check "conffile /etc/modicas/modicasd.ini" bash -c "dpkg-deb -I '$MOD' conffiles | grep -qx /etc/modicas/modicasd.ini"
if [ "$MODULE" = 1 ]; then
  check "contract: modicas does not depend on MuJoCo, EGL, OpenGL or PNG" \
    bash -c "! grep -Eq 'libmujoco|libegl|libopengl|libpng' <<<'$dep'"
else
  echo "note pre-module build (no $BUILD/lib/modicas/hal_mujoco.so): modicas depends on MuJoCo; the no-MuJoCo checks wait for it"
fi

# ---- lintian ---------------------------------------------------------------------------
lintian --tag-display-limit 0 "$MOD" "$HOST" "$SIM" > "$T/lintian.txt" 2>&1
grep -v '^running with root privileges' "$T/lintian.txt" | sed 's/^/     lintian: /'
check "lintian: no errors" bash -c "! grep -q '^E:' '$T/lintian.txt'"

# ---- install into a throwaway root -------------------------------------------------------
R=$T/root
new_root "$R"
check "dpkg --root installs the three packages" bash -c "dpkg --root='$R' --force-script-chrootless --force-depends --force-unsafe-io -i '$MOD' '$HOST' '$SIM' > '$T/install.log' 2>&1"
for f in usr/bin/modicasd usr/bin/modicas usr/bin/modicas-kin usr/bin/pa10-sim usr/lib/modicas/can-setup \
         lib/systemd/system/modicasd.service lib/systemd/system-generators/modicasd-generator \
         etc/modicas/modicasd.ini usr/share/modicas/models/pa10_6c.xml usr/share/doc/modicas/copyright \
         usr/share/doc/modicas-host/copyright usr/share/doc/modicas-sim/copyright; do
  check "installed: /$f" test -e "$R/$f"
done
check "status: the three installed" bash -c "[ \$(dpkg --root='$R' -l 'modicas*' | grep -c '^ii') = 3 ]"
check "postinst enabled the unit (offline, systemctl --root)" \
  test -L "$R/etc/systemd/system/multi-user.target.wants/modicasd.service"
check "modicasd --help from the package" bash -c "'$R/usr/bin/modicasd' --help > /dev/null"
check "the packaged modicasd finds every library" bash -c "! ldd '$R/usr/bin/modicasd' | grep -q 'not found'"
ini=$R/etc/modicas/modicasd.ini
check "installed ini: [hal] instance = pa10_can" grep -Eq '^instance = pa10_can ' "$ini"
check "installed ini: clock = realtime" grep -Eq '^clock = realtime' "$ini"
check "installed ini: rate_hz = 250" grep -Eq '^rate_hz = 250 ' "$ini"
"$R/usr/bin/modicasd" --config "$ini" --hal ideal --clock sim --no-dds --max-time 0.05 \
  > "$T/ini_run.out" 2> "$T/ini_run.err"
rc=$?
check "the packaged modicasd reads the installed ini (exit $rc, not 2)" test "$rc" -le 1
if [ "$MODULE" = 1 ]; then
  need=$(readelf -d "$R/usr/bin/modicasd" | grep NEEDED)
  check "contract: modicasd NEEDS no MuJoCo, EGL, OpenGL, PNG" bash -c "! grep -Eiq 'mujoco|libEGL|libOpenGL|libpng' <<<'$need'"
  check "installed: /usr/lib/modicas/hal_mujoco.so" test -f "$R/usr/lib/modicas/hal_mujoco.so"
  check "contract: no source-tree path in an installed binary" \
    bash -c "! grep -rlF '$SRC/' '$R/usr/bin' '$R/usr/lib' 2>/dev/null | grep -q ."
fi
if [ "$SHLIB" = 1 ]; then
  check "libmodicas soname libmodicas.so.0" bash -c "readelf -d '$R'/usr/lib/libmodicas.so.0 | grep -q 'SONAME.*\[libmodicas.so.0\]'"
  pc="PKG_CONFIG_SYSROOT_DIR=$R PKG_CONFIG_LIBDIR=$R/usr/lib/pkgconfig"
  cat > "$T/client.c" <<'C'
#include <libmodicas.h>
int main(void) { modicas_options o; modicas_options_default(&o); return 0; }
C
  check "a program builds against the installed headers and modicas.pc" bash -c \
    "cc -o '$T/client' '$T/client.c' \$(env $pc pkg-config --cflags --libs modicas) 2> '$T/client.err' || { cat '$T/client.err'; false; }"
fi

# ---- the generator and can-setup ------------------------------------------------------------
G=$T/gen
MODICAS_INI=$ini "$R/lib/systemd/system-generators/modicasd-generator" "$G" "$G.early" "$G.late"
conf=$G/modicasd.service.d/50-modicasd-ini.conf
check "generator: LimitRTPRIO=80 from rt_priority, no CPUAffinity (service_cpus empty)" \
  bash -c "grep -qx 'LimitRTPRIO=80' '$conf' && ! grep -q CPUAffinity '$conf'"
sed -e 's/^rt_priority = 80 /rt_priority = 70 /' -e 's/^service_cpus = /service_cpus = 0 2-3/' "$ini" > "$T/alt.ini"
MODICAS_INI=$T/alt.ini "$R/lib/systemd/system-generators/modicasd-generator" "$G.alt"
check "generator: rt_priority 70, service_cpus '0 2-3'" \
  bash -c "grep -qx 'LimitRTPRIO=70' '$G.alt/modicasd.service.d/50-modicasd-ini.conf' && grep -qx 'CPUAffinity=0 2-3' '$G.alt/modicasd.service.d/50-modicasd-ini.conf'"
"$R/usr/lib/modicas/can-setup" --config "$ini" --dry-run > "$T/can.txt"
printf '%s\n' "ip link set dev can0 down" "ip link set dev can0 type can bitrate 1000000 restart-ms 100" \
  "ip link set dev can0 txqueuelen 1000" "ip link set dev can0 up" > "$T/can.expected"
check "can-setup: classic CAN at the configured bitrate, restart-ms, txqueuelen" diff -u "$T/can.expected" "$T/can.txt"
sed -e 's/^data_bitrate = 0 /data_bitrate = 5000000 /' -e 's/^can = can0 /can = can1,fd /' "$ini" > "$T/fd.ini"
check "can-setup: CAN FD on can1" bash -c "'$R/usr/lib/modicas/can-setup' --config '$T/fd.ini' --dry-run | grep -qx 'ip link set dev can1 type can bitrate 1000000 dbitrate 5000000 fd on restart-ms 100'"
sed -e 's/^bitrate = 1000000 /bitrate = fast /' "$ini" > "$T/badcan.ini"
"$R/usr/lib/modicas/can-setup" --config "$T/badcan.ini" --dry-run > /dev/null 2>&1
check "can-setup: a bad value is exit 2" test $? -eq 2
sed -e 's/^can = can0 /can = vcan0 /' "$ini" > "$T/vcan.ini"
check "can-setup: vcan has no bit timing" bash -c "! '$R/usr/lib/modicas/can-setup' --config '$T/vcan.ini' --dry-run | grep -q bitrate"

# ---- systemd-analyze verify -------------------------------------------------------------------
# The root gets the system's own units (what the systemd package installs),
# and the generator's drop-in where systemd would look for it.
cp -an /lib/systemd/system/. "$R/lib/systemd/system/" 2>/dev/null
mkdir -p "$R/etc/systemd/system/modicasd.service.d"
cp "$conf" "$R/etc/systemd/system/modicasd.service.d/"
systemd-analyze --root="$R" verify modicasd.service > "$T/verify.txt" 2>&1
vrc=$?
check "systemd-analyze verify: clean (exit $vrc, $(wc -l < "$T/verify.txt") lines)" bash -c "[ $vrc = 0 ] && [ ! -s '$T/verify.txt' ]"
[ -s "$T/verify.txt" ] && sed 's/^/     verify: /' "$T/verify.txt"
B=$T/broken; rm -rf "$B"; cp -a "$R" "$B"
sed -i 's/^Type=notify/Type=notifyy/; s/^WatchdogSec=3/WatchdogSec=soon/' "$B/lib/systemd/system/modicasd.service"
systemd-analyze --root="$B" verify modicasd.service > "$T/verify_broken.txt" 2>&1
check "systemd-analyze verify: a broken copy is reported" grep -q 'Failed to parse' "$T/verify_broken.txt"
rm -rf "$B"

# ---- sd_notify and the watchdog of the packaged modicasd -------------------------------------
check "sd_notify: READY=1, WATCHDOG=1 while all is well, none while the comm child is stopped" \
  bash -c "python3 '$SRC/tests/deb/notify_test.py' '$R/usr/bin' '$T/notify' > '$T/notify.txt' 2>&1"
sed 's/^/     notify: /' "$T/notify.txt"

# ---- remove and purge ---------------------------------------------------------------------------
check "dpkg -r modicas" bash -c "dpkg --root='$R' --force-script-chrootless --force-depends -r modicas > '$T/remove.log' 2>&1"
check "removed: /usr/bin/modicasd gone, the conffile kept" bash -c "[ ! -e '$R/usr/bin/modicasd' ] && [ -f '$ini' ]"
check "dpkg -P modicas" bash -c "dpkg --root='$R' --force-script-chrootless --force-depends -P modicas > '$T/purge.log' 2>&1"
check "purged: the conffile and the enablement gone" bash -c "[ ! -e '$ini' ] && [ ! -e '$R/etc/systemd/system/multi-user.target.wants/modicasd.service' ]"

echo "deb_test: package sizes: $(for f in "$MOD" "$HOST" "$SIM"; do printf '%s %s B (installed %s KiB); ' "$(dpkg-deb -f "$f" Package)" "$(stat -c %s "$f")" "$(dpkg-deb -f "$f" Installed-Size)"; done)"
if [ $fails -gt 0 ]; then echo "deb_test: $fails check(s) failed (logs and the root in $T)"; exit 1; fi
rm -rf "$R" "$G" "$G.alt" "$G.early" "$G.late"   # the logs stay in $T
echo "deb_test: all checks passed"
