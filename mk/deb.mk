# deb.mk - installing and packaging (issue 12 sections 3 and 4;
# docs/deployment.md "Packages" and "The service").
#
#   make install DESTDIR=D PREFIX=/usr   install from the build tree (scripts/install.sh)
#   make deb                             build/deb/modicas{,-host,-sim}_<ver>_amd64.deb (scripts/mkdeb.sh)
#   make deb-test                        the packages: lintian, systemd-analyze verify, installed
#                                        into a throwaway root (dpkg --root), removed and purged,
#                                        sd_notify and the watchdog (part of `make test`)
# The vcan VM runs the packaged modicasd from build/deb/root (tests/vcan/cases.sh,
# case pkg_ptp): vcan-test depends on deb-root.

PREFIX  ?= /usr/local
DESTDIR ?=
DEB_PROGRAMS := $(BIN)/modicasd $(BIN)/modicas $(BIN)/modicas-kin $(BIN)/pa10-sim

.PHONY: install deb deb-root deb-test
install: $(DEB_PROGRAMS)
	bash scripts/install.sh --build $(BUILD) --destdir "$(DESTDIR)" --prefix $(PREFIX) all

# Whatever else the contract's libraries need (libmodicas.so, hal_mujoco.so)
# comes with their own rules in `all`; the packages take what exists.
deb: $(DEB_PROGRAMS)
	bash scripts/mkdeb.sh --build $(BUILD)

# The target package alone, installed into a throwaway root (no MuJoCo in it):
# what the vcan VM runs.
deb-root: deb
	bash tests/deb/deb_test.sh --root-only $(BUILD)

deb-test: deb
	@echo "== packages: lintian, systemd-analyze verify, install/remove/purge in a throwaway root, sd_notify =="
	bash tests/deb/deb_test.sh $(BUILD)

vcan-test: deb-root
TEST_STEPS += deb-test
TEST_BINS  += $(DEB_PROGRAMS)
