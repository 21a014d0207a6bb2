#!/bin/bash
# pkg_modicasd.sh - run the packaged modicasd (the modicas package alone,
# installed into ROOT by tests/deb/deb_test.sh --root-only) for the vcan
# case pkg_ptp (tests/vcan/cases.sh), inside the VM, as root.
#
#   pkg_modicasd.sh ROOT HIDE DIR MODICASD-ARGS...
#
# HIDE=1 (modicasd is built without MuJoCo: the build has the module
# hal_mujoco.so): a mount namespace of its own in which every libmujoco file
# the dynamic linker knows of is an empty file (bind-mounted over it), so
# no MuJoCo library is present for the run; then checks that modicasd's
# /proc/PID/maps names no MuJoCo, EGL, OpenGL or PNG library.
# HIDE=0 (a build that still links MuJoCo): runs it as it is and says so.
# DIR gets maps.txt. Exit: modicasd's; 97 the library could not be hidden;
# 98 a hidden library was mapped after all.
set -u
root=$1 hide=$2 dir=$3; shift 3
md=$root/usr/bin/modicasd
[ -x "$md" ] || { echo "pkg_modicasd: $md missing (make deb-root)" >&2; exit 97; }
if [ "$hide" = 1 ] && [ -z "${PKG_MODICASD_INNER:-}" ]; then
  PKG_MODICASD_INNER=1 exec unshare --mount --propagation private "$0" "$root" "$hide" "$dir" "$@"
fi
if [ "$hide" = 1 ]; then
  : > /tmp/pkg_modicasd.empty
  libs=$(ldconfig -p | awk '/libmujoco/ {print $NF}' | xargs -r readlink -f | sort -u)
  [ -n "$libs" ] || libs=$(ls /usr/lib/x86_64-linux-gnu/libmujoco*.so* 2>/dev/null | xargs -r readlink -f | sort -u)
  n=0
  for f in $libs; do
    mount --bind /tmp/pkg_modicasd.empty "$f" || { echo "pkg_modicasd: cannot hide $f" >&2; exit 97; }
    [ -s "$f" ] && { echo "pkg_modicasd: $f still has content" >&2; exit 97; }
    n=$((n + 1))
  done
  echo "pkg_modicasd: libmujoco hidden: $n file(s) empty in this mount namespace ($libs)" >&2
else
  echo "pkg_modicasd: pre-module build: modicasd still links MuJoCo, nothing hidden" >&2
fi
"$md" "$@" &
pid=$!
trap 'kill $pid 2>/dev/null' TERM INT
# Its maps while it runs, the last complete copy kept (a run on a quiet
# machine lasts well under a second: a single copy after a fixed sleep
# found it gone; a zombie's maps are empty and do not replace a copy).
while kill -0 "$pid" 2>/dev/null; do
  cp "/proc/$pid/maps" "$dir/maps.tmp" 2>/dev/null && [ -s "$dir/maps.tmp" ] && mv "$dir/maps.tmp" "$dir/maps.txt"
  sleep 0.02
done
wait $pid
rc=$?
mapped=$(grep -Eio 'lib(mujoco|EGL|OpenGL|png)[^ /]*' "$dir/maps.txt" 2>/dev/null | sort -u | tr '\n' ' ')
if [ "$hide" = 1 ]; then
  [ -s "$dir/maps.txt" ] || { echo "pkg_modicasd: no maps of modicasd read" >&2; exit 98; }
  [ -z "$mapped" ] || { echo "pkg_modicasd: mapped: $mapped" >&2; exit 98; }
  echo "pkg_modicasd: modicasd's maps: no MuJoCo, EGL, OpenGL or PNG library" >&2
else
  echo "pkg_modicasd: modicasd's maps: ${mapped:-none of them}" >&2
fi
exit $rc
