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

.PHONY: image image-test

image: deps
ifeq ($(IMAGE_DEBS),)
	@$(MAKE) --no-print-directory deb
	bash scripts/image/build.sh --debs $(BUILD)/deb --size $(IMAGE_SIZE_MIB)
else
	bash scripts/image/build.sh --debs $(IMAGE_DEBS) --size $(IMAGE_SIZE_MIB)
endif

image-test: $(BIN)/can_load
	@[ -f $(IMAGE) ] || $(MAKE) --no-print-directory image
	bash tests/image/run.sh $(IMAGE)
