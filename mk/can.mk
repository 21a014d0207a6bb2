# can.mk - the PA10 on CAN: the virtual drives program pa10-sim, the bench
# tools, the vcan integration tests in a VM and the CAN benchmark.
#
#   build/bin/pa10-sim            virtual drives + FT node (sim_hal/pa10-sim)
#   build/bin/can_load            candump log -> frames/bits per cycle, bus load, jitter
#   build/bin/can_sync_sender     a bare periodic sender (jitter reference)
#   make vcan-test                the vcan tests in one VM boot (part of `make test`)
#   make can-bench                build/bench/can.json in one VM boot (part of `make bench`)
#
# hal/pa10_can.c and hal/can_*.c come with FW_SRC (hal/*.c). The node logic
# of pa10-sim is a library of its own, linked into pa10-sim and into the
# unit tests (tests/unit/test_can_*.cpp run the master against it
# in-process, without CAN).

PA10SIM_SRC  := $(filter-out sim_hal/pa10-sim/main.c,$(wildcard sim_hal/pa10-sim/*.c))
PA10SIM_OBJ  := $(PA10SIM_SRC:%.c=$(OBJ)/%.o)
PA10SIM_AOBJ := $(PA10SIM_SRC:%.c=$(ASANOBJ)/%.o)
PA10SIM_LIB  := $(BUILD)/lib/libpa10sim.a
PA10SIM_ALIB := $(BUILD)/lib/libpa10sim_asan.a

CAN_BENCH_TOOLS := $(BIN)/can_load $(BIN)/can_sync_sender
PROGRAMS += $(BIN)/pa10-sim $(CAN_BENCH_TOOLS)
# `all` took its prerequisites when the Makefile was read: name ours there.
all: $(BIN)/pa10-sim $(CAN_BENCH_TOOLS)

$(PA10SIM_LIB): $(PA10SIM_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(PA10SIM_ALIB): $(PA10SIM_AOBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

# pa10-sim links no MuJoCo: `--backend mujoco` loads the plant module, as
# modicasd does (so the drives run in a VM or image without MuJoCo).
$(BIN)/pa10-sim: $(OBJ)/sim_hal/pa10-sim/main.o $(PA10SIM_LIB) $(TARGET_LIBS) | $(HAL_MODULES) $(MODEL_FILES)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(PA10SIM_LIB) $(call LINK_TARGET,$(TARGET_LIBS))

$(BIN)/can_load: $(OBJ)/bench/can_load.o $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(FW_LIB) -lm

$(BIN)/can_sync_sender: $(OBJ)/bench/can_sync_sender.o $(FW_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(FW_LIB) -lm

# The unit tests link the node library too (target-specific: only they do).
$(BIN)/unit_tests: $(PA10SIM_LIB)
$(BIN)/unit_tests: ALL_LIBS += $(PA10SIM_LIB)
$(BIN)/unit_tests_asan: $(PA10SIM_ALIB)
$(BIN)/unit_tests_asan: ALL_LIBS_ASAN += $(PA10SIM_ALIB)

# ---- the CAN programs on the command line (no CAN needed) -------------------------
.PHONY: can-tooltests
can-tooltests: $(BIN)/pa10-sim $(BIN)/modicasd $(BIN)/can_load
	@echo "== CAN command-line tool tests =="
	bash tests/tools/test_can_tools.sh $(BIN)

TEST_STEPS += can-tooltests

# ---- vcan tests in a VM (DEVELOPERS.md, "vcan tests in a VM") ------------------
# Everything the cases run inside the VM: the host tool too (vcase_host,
# tests/vcan/lib.sh). run_vm.sh checks the same list before it boots.
VCAN_BINS      := $(BIN)/modicasd $(BIN)/pa10-sim
VCAN_TEST_BINS := $(VCAN_BINS) $(BIN)/modicas

.PHONY: vcan-test can-bench
vcan-test: $(VCAN_TEST_BINS)
	@echo "== vcan integration tests (pa10_can + pa10-sim on vcan0, one virtme-ng boot) =="
	bash tests/vcan/run_vm.sh test $(BUILD)

TEST_STEPS += vcan-test

# ---- benchmark: build/bench/can.json (one more VM boot) --------------------------
can-bench: $(VCAN_BINS) $(CAN_BENCH_TOOLS)
	@echo "== CAN benchmark (candump capture in a VM) =="
	bash tests/vcan/run_vm.sh bench $(BUILD)

BENCH_STEPS += can-bench
# bench-run's prerequisites were read before this fragment: name ours there too.
bench-run: can-bench
