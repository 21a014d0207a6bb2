#!/bin/bash
# run.sh BUILD - the libmodicas-test step (mk/libmodicas.mk): builds
# tests/libmodicas/pc_client.c with only `pkg-config --cflags --libs modicas`
# against BUILD/lib/pkgconfig/modicas.pc, checks the soname and what the
# client links, and runs it on the loopback DDS configuration.
# Exit 0: passed; 1: failed. Writes only under BUILD/libmodicas-test/.
set -eu
build=${1:?usage: run.sh BUILD}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out="$build/libmodicas-test"
mkdir -p "$out"
export PKG_CONFIG_PATH="$build/lib/pkgconfig"
flags=$(pkg-config --cflags --libs modicas)
echo "pkg-config --cflags --libs modicas: $flags"
${CC:-cc} -std=c11 -Wall -Wextra -Werror -o "$out/pc_client" "$here/pc_client.c" $flags
soname=$(readelf -d "$build/lib/libmodicas.so" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
[ "$soname" = "libmodicas.so.0" ] || { echo "soname is '$soname', want libmodicas.so.0"; exit 1; }
needed=$(readelf -d "$out/pc_client" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')
echo "pc_client needs: $needed"
case " $needed " in *" libmodicas.so.0 "*) ;; *) echo "pc_client does not link libmodicas.so.0"; exit 1 ;; esac
for lib in libmujoco libEGL libOpenGL libpng libinih; do
  case "$needed" in *"$lib"*) echo "pc_client links $lib: the host library pulls in the target's"; exit 1 ;; esac
done
# libmodicas itself: nothing of the plant either
lneeded=$(readelf -d "$build/lib/libmodicas.so" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')
echo "libmodicas.so.0 needs: $lneeded"
for lib in libmujoco libEGL libOpenGL libpng; do
  case "$lneeded" in *"$lib"*) echo "libmodicas links $lib"; exit 1 ;; esac
done
CYCLONEDDS_URI="file://$root/config/cyclonedds-loopback.xml" "$out/pc_client"
