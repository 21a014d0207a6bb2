#!/usr/bin/env bash
# install.sh - install modicas from the build tree (`make install`; the
# packages of `make deb` are made from the same three parts).
#
#   scripts/install.sh [--build DIR] [--destdir D] [--prefix P] PART...
#
# PART: target (modicasd, /etc/modicas/modicasd.ini, the systemd unit, its
# generator, can-setup, the docs), host (the modicas CLI, modicas-kin,
# libmodicas with its headers and modicas.pc), sim (pa10-sim, the MuJoCo
# module hal_mujoco.so, the models), or all. Installs what the build tree
# has: libmodicas.so* and hal_mujoco.so only where they exist (the programs
# must exist: build them first). PREFIX /usr puts the configuration in /etc
# and the unit in /lib/systemd/system; another prefix keeps both under it.
# Writes nothing outside DESTDIR/PREFIX. Exit: 0 done, 2 usage or a missing
# program.
set -euo pipefail
BUILD=build DESTDIR= PREFIX=/usr/local
parts=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --destdir) DESTDIR=$2; shift 2 ;;
    --prefix) PREFIX=$2; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    target|host|sim) parts+=("$1"); shift ;;
    all) parts+=(target host sim); shift ;;
    *) echo "install.sh: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done
[ ${#parts[@]} -gt 0 ] || { echo "install.sh: name a PART (--help)" >&2; exit 2; }
SRC=$(cd "$(dirname "$0")/.." && pwd)
BIN=$BUILD/bin LIB=$BUILD/lib
if [ "$PREFIX" = /usr ]; then ETC=/etc UNITDIR=/lib/systemd/system GENDIR=/lib/systemd/system-generators
else ETC=$PREFIX/etc UNITDIR=$PREFIX/lib/systemd/system GENDIR=$PREFIX/lib/systemd/system-generators; fi
D=$DESTDIR

need() { for f in "$@"; do [ -f "$f" ] || { echo "install.sh: $f is missing (build it first)" >&2; exit 2; }; done; }
inst() { install -D -m "$1" "$2" "$D$3"; }

# The target's configuration: config/modicasd.ini with the values of a real
# arm (pa10_can, the realtime clock, 250 Hz: classic CAN's limit,
# docs/can-profile.md). Every other key keeps its documented default.
target_ini() {
  sed -e 's/^instance = mujoco /instance = pa10_can /' \
      -e 's/^clock = sim   /clock = realtime/' \
      -e 's/^rate_hz = 1000 /rate_hz = 250  /' "$SRC/config/modicasd.ini"
}

part_target() {
  need "$BIN/modicasd"
  inst 755 "$BIN/modicasd" "$PREFIX/bin/modicasd"
  mkdir -p "$D$ETC/modicas"
  target_ini > "$D$ETC/modicas/modicasd.ini"
  chmod 644 "$D$ETC/modicas/modicasd.ini"
  inst 644 "$SRC/deploy/modicasd.service" "$UNITDIR/modicasd.service"
  inst 755 "$SRC/deploy/modicasd-generator" "$GENDIR/modicasd-generator"
  inst 755 "$SRC/deploy/can-setup" "$PREFIX/lib/modicas/can-setup"
  for f in README.md docs/deployment.md docs/safety.md docs/can-profile.md docs/protocol.md \
           docs/architecture.md proto/pa10_drive.eds proto/pa10_fts.eds; do
    [ -f "$SRC/$f" ] && inst 644 "$SRC/$f" "$PREFIX/share/doc/modicas/$(basename "$f")"
  done
  return 0
}

part_host() {
  need "$BIN/modicas" "$BIN/modicas-kin"
  inst 755 "$BIN/modicas" "$PREFIX/bin/modicas"
  inst 755 "$BIN/modicas-kin" "$PREFIX/bin/modicas-kin"
  local so
  so=$(ls "$LIB"/libmodicas.so.0.* 2>/dev/null | head -n1 || true)
  if [ -n "$so" ]; then
    inst 644 "$so" "$PREFIX/lib/$(basename "$so")"
    ln -sf "$(basename "$so")" "$D$PREFIX/lib/libmodicas.so.0"
    ln -sf libmodicas.so.0 "$D$PREFIX/lib/libmodicas.so"
    # the public headers: libmodicas.h and the proto/ headers it includes
    inst 644 "$SRC/host_tools/lib/libmodicas.h" "$PREFIX/include/modicas/libmodicas.h"
    local h
    for h in $(sed -n 's/^#include "\([^"]*\)".*/\1/p' "$SRC/host_tools/lib/libmodicas.h"); do
      if [ -f "$SRC/proto/$h" ]; then inst 644 "$SRC/proto/$h" "$PREFIX/include/modicas/$h"
      elif [ -f "$SRC/proto/${h#proto/}" ]; then inst 644 "$SRC/proto/${h#proto/}" "$PREFIX/include/modicas/$h"; fi
    done
    local ver
    ver=$(basename "$so"); ver=${ver#libmodicas.so.}
    mkdir -p "$D$PREFIX/lib/pkgconfig"
    cat > "$D$PREFIX/lib/pkgconfig/modicas.pc" <<PC
prefix=$PREFIX
libdir=\${prefix}/lib
includedir=\${prefix}/include

Name: modicas
Description: libmodicas, the host library of the modicas PA10 controller (docs/protocol.md)
Version: $ver
Libs: -L\${libdir} -lmodicas
Cflags: -I\${includedir}/modicas
PC
  fi
  return 0
}

part_sim() {
  need "$BIN/pa10-sim"
  inst 755 "$BIN/pa10-sim" "$PREFIX/bin/pa10-sim"
  [ -f "$LIB/modicas/hal_mujoco.so" ] && inst 644 "$LIB/modicas/hal_mujoco.so" "$PREFIX/lib/modicas/hal_mujoco.so"
  local models=$BUILD/share/modicas/models
  [ -d "$models" ] || models=$SRC/sim_hal/models
  local f
  for f in "$models"/*; do
    [ -f "$f" ] && inst 644 "$f" "$PREFIX/share/modicas/models/$(basename "$f")"
  done
  return 0
}

for p in "${parts[@]}"; do "part_$p"; done
