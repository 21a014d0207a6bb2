# image.mk - the flashable image of the real-time PC (docs/deployment.md).
#
#   make image        build/image/modicas-rt.img: Debian 12 with
#                     linux-image-rt-amd64 and the packages of `make deb`
#                     (scripts/image/build.sh; the Debian base is cached in
#                     build/image/cache/, so a second run takes about 1.5 min)
#   make image-test   boots that image in QEMU (TCG) with two emulated
#                     kvaser_pci CAN controllers on one bus: the service drives
#                     pa10-sim through can0 and can1, the modicas CLI runs a
#                     PTP and GETs, check-rt runs (tests/image/run.sh;
#                     build/image-test/report.json). Not part of `make test`:
#                     about 10 minutes.
#
#   IMAGE_DEBS=DIR    take the packages from DIR instead of running `make deb`
#   IMAGE_SIZE_MIB=N  the image's size (default 2048; the first boot grows the
#                     root file system to the disk)

IMAGE          := $(BUILD)/image/modicas-rt.img
IMAGE_DEBS     ?=
IMAGE_SIZE_MIB ?= 2048

.PHONY: image image-test image-standin-debs

# Without a `deb` rule (this branch before the packaging lands) the image
# takes stand-in packages made from build/bin (tests/image/standin-debs.sh)
# and says so.
image: deps
ifeq ($(IMAGE_DEBS),)
	@if $(MAKE) --no-print-directory -n deb >/dev/null 2>&1; then \
	  $(MAKE) --no-print-directory deb && \
	  bash scripts/image/build.sh --debs $(BUILD)/deb --size $(IMAGE_SIZE_MIB); \
	else \
	  echo "image: no 'make deb' in this tree: stand-in packages from build/bin (not a release)"; \
	  $(MAKE) --no-print-directory image-standin-debs && \
	  bash scripts/image/build.sh --debs $(BUILD)/image/standin-debs --size $(IMAGE_SIZE_MIB); \
	fi
else
	bash scripts/image/build.sh --debs $(IMAGE_DEBS) --size $(IMAGE_SIZE_MIB)
endif

image-standin-debs: $(BIN)/modicasd $(BIN)/modicas $(BIN)/pa10-sim
	rm -rf $(BUILD)/image/standin-debs
	bash tests/image/standin-debs.sh $(BUILD)/image/standin-debs $(BIN) >/dev/null

image-test: $(BIN)/can_load
	@[ -f $(IMAGE) ] || $(MAKE) --no-print-directory image
	bash tests/image/run.sh $(IMAGE)
