#!/usr/bin/env bash
# mkdeb.sh - the Debian packages from the build tree (`make deb`;
# docs/deployment.md "Packages"): modicas, modicas-host, modicas-sim into
# BUILD/deb/, without a package rebuild: scripts/install.sh stages each part,
# dpkg-shlibdeps computes the library dependencies, dpkg-gencontrol writes
# the control file, dpkg-deb builds (owner root:root, xz).
#
#   scripts/mkdeb.sh [--build DIR] [--version V]     (--help)
#
# Version: `git describe --tags` made a Debian version: a tag vX.Y.Z gives
# X.Y.Z, N commits after it X.Y.Z+gitN.HASH; with no tag (today)
# 0.9.0~gitN.HASH (N = commits on HEAD), so a first tag v0.9.0 sorts above.
# Prints each package with its size. Exit: 0 built, 1 a tool failed, 2 usage.
set -euo pipefail
BUILD=build VERSION=
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --version) VERSION=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "mkdeb.sh: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "$BUILD" && pwd)

deb_version() {
  local d
  if d=$(git -C "$SRC" describe --tags --long --match 'v[0-9]*' 2>/dev/null); then
    local tag=${d%-*-g*} rest=${d#"${d%-*-g*}"-}
    local n=${rest%%-*} h=${rest#*-g}
    tag=${tag#v}
    if [ "$n" = 0 ]; then echo "$tag"; else echo "$tag+git$n.$h"; fi
  else
    echo "0.9.0~git$(git -C "$SRC" rev-list --count HEAD).$(git -C "$SRC" rev-parse --short=7 HEAD)"
  fi
}
[ -n "$VERSION" ] || VERSION=$(deb_version)

OUT=$BUILD/deb
WORK=$OUT/work
rm -rf "$WORK" "$OUT"/*.deb
mkdir -p "$WORK/src/debian"
cp "$SRC/deploy/debian/control" "$WORK/src/debian/control"
cat > "$WORK/src/debian/changelog" <<CL
modicas ($VERSION) unstable; urgency=medium

  * Built from git $(git -C "$SRC" rev-parse --short=12 HEAD) by scripts/mkdeb.sh.

 -- modicas developers <modicas@example.org>  $(date -R -d "@$(git -C "$SRC" log -1 --format=%ct)")
CL

stage() { # PACKAGE PART
  local pkg=$1 part=$2 root=$WORK/$1
  rm -rf "$root"
  bash "$SRC/scripts/install.sh" --build "$BUILD" --destdir "$root" --prefix /usr "$part"
  local doc=$root/usr/share/doc/$pkg
  mkdir -p "$doc" "$root/DEBIAN"
  install -m 644 "$SRC/deploy/debian/copyright" "$doc/copyright"
  gzip -9n < "$WORK/src/debian/changelog" > "$doc/changelog.gz"
  # docs of the target package are compressed as policy asks (not the EDS files)
  find "$doc" -name '*.md' -size +4k -exec gzip -9n {} \;
  # ELF files: stripped (the debug data stays in the build tree)
  local f
  while IFS= read -r f; do
    if file -b "$f" | grep -q '^ELF'; then strip --strip-unneeded --remove-section=.comment --remove-section=.note "$f"; fi
  done < <(find "$root" -type f \( -path '*/bin/*' -o -name '*.so*' \))
  # a shared libmodicas: its shlibs and the ldconfig trigger
  if ls "$root"/usr/lib/libmodicas.so.0.* >/dev/null 2>&1; then
    echo "libmodicas 0 $pkg (>= ${VERSION%%[~+]*})" > "$root/DEBIAN/shlibs"
    echo "activate-noawait ldconfig" > "$root/DEBIAN/triggers"
  fi
}

shlibdeps() { # PACKAGE
  local pkg=$1 root=$WORK/$1 elves=()
  local f
  while IFS= read -r f; do
    if file -b "$f" | grep -q '^ELF'; then elves+=("$f"); fi
  done < <(find "$root" -type f ! -path '*/DEBIAN/*' | sort)
  [ ${#elves[@]} -gt 0 ] || return 0
  local libdirs=()
  [ -d "$WORK/modicas-host/usr/lib" ] && libdirs=(-l"$WORK/modicas-host/usr/lib")
  (cd "$WORK/src" && dpkg-shlibdeps -T"debian/$pkg.substvars" -S"$WORK/modicas-host" "${libdirs[@]}" "${elves[@]}")
}

build_pkg() { # PACKAGE
  local pkg=$1 root=$WORK/$1
  shlibdeps "$pkg"
  (cd "$WORK/src" && dpkg-gencontrol -p"$pkg" -P"$root" -T"debian/$pkg.substvars" -v"$VERSION")
  if [ "$pkg" = modicas ]; then
    install -m 755 "$SRC/deploy/debian/postinst" "$SRC/deploy/debian/prerm" "$SRC/deploy/debian/postrm" "$root/DEBIAN/"
    (cd "$root" && find etc -type f | sed 's|^|/|' | sort) > "$root/DEBIAN/conffiles"
  fi
  (cd "$root" && find . -type f ! -path './DEBIAN/*' -printf '%P\0' | sort -z | xargs -0 md5sum) > "$root/DEBIAN/md5sums"
  find "$root" -type d -exec chmod 755 {} +
  dpkg-deb --root-owner-group -Zxz --build "$root" "$OUT/${pkg}_${VERSION}_amd64.deb" >/dev/null
  printf 'mkdeb: %-48s %8d bytes (installed %s KiB)\n' "${pkg}_${VERSION}_amd64.deb" \
    "$(stat -c %s "$OUT/${pkg}_${VERSION}_amd64.deb")" "$(dpkg-deb -f "$OUT/${pkg}_${VERSION}_amd64.deb" Installed-Size)"
}

stage modicas-host host
stage modicas target
stage modicas-sim sim
for p in modicas modicas-host modicas-sim; do build_pkg "$p"; done
echo "$VERSION" > "$OUT/version"
