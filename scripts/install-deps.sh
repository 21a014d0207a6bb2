#!/usr/bin/env bash
# install-deps.sh - bring everything modicas needs onto a Debian 12 machine.
#
# Idempotent: it checks each Debian package and the PyPI tool, installs only
# what is missing, and says what it installs. Called by `make test`,
# `make bench` and `make demo`; safe to run by hand at any time.
#
# Needs root (or sudo) only when something is missing.
#
# Environment:
#   MODICAS_SKIP_INSTALL=1   check only; fail if something is missing
set -euo pipefail

# Debian packages, with the reason each is here.
DEB_PACKAGES=(
  build-essential     # gcc, g++, make
  pkg-config
  clang               # the fuzz harness (libFuzzer)
  libclang-rt-14-dev  # libFuzzer and sanitizer runtimes for clang
  googletest          # unit tests
  libgtest-dev
  libeigen3-dev       # the oracle in tests, pose math in host tools
  liborocos-kdl-dev   # benchmark comparison (KDL)
  libmujoco-dev       # the MuJoCo 2.2 plant and oracle
  libcli11-dev        # command-line parsing in host tools
  nlohmann-json3-dev  # JSON in host tools
  libinih-dev         # configuration files (INI)
  cyclonedds-dev      # DDS transport
  cyclonedds-tools    # idlc
  libddsc0debian      # Cyclone's DDS Security plugins (docs/security.md)
  libssl-dev          # OpenSSL: the keystore checks (firmware/comm/dds_security.c)
  openssl             # make pki (scripts/make-pki.sh)
  python3-cryptography  # the security tests' oracle of the host id
  can-utils           # candump, cansend for the vcan tests
  iproute2            # ip link for vcan
  qemu-system-x86     # the VM that runs the vcan tests
  linux-image-amd64   # a Debian kernel with vcan for that VM
  busybox-static      # virtme-ng's init inside that VM
  libegl1             # offscreen rendering (EGL, surfaceless)
  libegl-dev
  libgl-dev
  libopengl-dev
  libegl-mesa0
  libgl1-mesa-dri
  libpng-dev          # PNG snapshots
  python3             # report and plot scripts
  python3-matplotlib
  python3-pip
  dpkg-dev            # make deb: dpkg-shlibdeps, dpkg-gencontrol (scripts/mkdeb.sh)
  lintian             # make deb-test: the packages checked
  file                # scripts/mkdeb.sh: which staged files are ELF
  systemd             # make deb-test: systemd-analyze verify of modicasd.service
  mmdebstrap          # make image: the Debian root of the RT PC's image
  fdisk               # make image: sfdisk (the image's GPT)
  mtools              # make image: the EFI system partition without mounting
  dosfstools          # make image: mkfs.vfat
  ovmf                # make image-test: UEFI firmware for QEMU
  libcivetweb-dev     # modicas-console: the HTTP + WebSocket server (docs/console.md)
  libjansson-dev      # modicas-console: the teach files and the GVF preview (teach.c, gvf_preview.c)
  libjs-three         # the console's 3D view (three.js, served from the build)
  libjs-chart.js      # the console's plots (Chart.js)
  chromium            # make console-test: a real browser, headless
  chromium-driver     # ... driven by selenium
  python3-selenium    # the console's browser tests (tests/console/)
  python3-websocket   # the console's test and benchmark clients
  libxml2-dev         # modicas-console's external producer: XML parsing, XSD validation
  libxml2-utils       # xmllint: xml-test checks every reply against proto/external.xsd
  xxd                 # the schema embedded into the console at build time
)

# PyPI: NAME or NAME==VERSION (a pinned one is reinstalled if another version
# is present).
#   virtme-ng            the vcan tests' VM (Debian 12 does not package it)
#   cyclonedds==11.0.1   the interop test's third-party host (tests/interop/):
#                        a current Cyclone DDS (the wheel bundles its own
#                        libddsc), unlike Debian 12's 0.10.2 that modicasd links
PIP_PACKAGES=(virtme-ng cyclonedds==11.0.1)

say() { printf 'install-deps: %s\n' "$*"; }

missing_deb=()
for p in "${DEB_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing_deb+=("$p")
  fi
done

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  SUDO="sudo"
fi

if [ ${#missing_deb[@]} -gt 0 ]; then
  if [ "${MODICAS_SKIP_INSTALL:-0}" = "1" ]; then
    say "missing Debian packages: ${missing_deb[*]} (MODICAS_SKIP_INSTALL=1, not installing)"
    exit 1
  fi
  say "installing Debian packages: ${missing_deb[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -q --no-install-recommends "${missing_deb[@]}"
else
  say "all ${#DEB_PACKAGES[@]} Debian packages present"
fi

# From PyPI, for the python3 on PATH (`vng` lands next to it).
PY=python3
missing_pip=()
for p in "${PIP_PACKAGES[@]}"; do
  name=${p%%==*}
  have=$($PY -m pip show "$name" 2>/dev/null | sed -n 's/^Version: //p')
  if [ -z "$have" ] || { [ "$name" != "$p" ] && [ "$have" != "${p#*==}" ]; }; then
    missing_pip+=("$p")
  fi
done
if [ ${#missing_pip[@]} -gt 0 ]; then
  if [ "${MODICAS_SKIP_INSTALL:-0}" = "1" ]; then
    say "missing PyPI packages: ${missing_pip[*]} (MODICAS_SKIP_INSTALL=1, not installing)"
    exit 1
  fi
  say "installing from PyPI: ${missing_pip[*]}"
  # Debian's own python3 is "externally managed" (PEP 668); a pyenv or venv
  # python is not. --break-system-packages only matters for the former.
  if $PY -m pip install --help 2>/dev/null | grep -q -- '--break-system-packages'; then
    $PY -m pip install -q --break-system-packages "${missing_pip[@]}"
  else
    $PY -m pip install -q "${missing_pip[@]}"
  fi
else
  say "PyPI packages present: ${PIP_PACKAGES[*]}"
fi
say "done"
