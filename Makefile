# modicas - top-level, non-recursive GNU Makefile.
#
#   make            build everything into build/ (same as `make all`)
#   make test       install dependencies if missing, build, run every test
#                   (unit tests, the same unit tests under ASan+UBSan, tool tests)
#   make bench      build and run the benchmarks, JSON into build/bench/
#   make demo       the main job (see README.md)
#   make asan       build and run the unit tests under ASan + UBSan only
#   make clean      remove build/
#
# Out-of-tree: every object lands under build/, with automatic header
# dependencies (-MMD -MP). C11 for firmware/, hal/, sim_hal/; C++17 for
# host_tools/, tests/, bench/. Warnings are errors everywhere.

SHELL := /bin/bash
.DEFAULT_GOAL := all

BUILD   ?= build
OBJ     := $(BUILD)/obj
ASANOBJ := $(BUILD)/asan
BIN     := $(BUILD)/bin

CC  ?= cc
CXX ?= c++
ifeq ($(origin CC),default)
CC := gcc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif

WARN     := -Wall -Wextra -Werror
OPT      ?= -O2 -g
CPPFLAGS := -Ifirmware -Ihal -Iproto -Isim_hal -MMD -MP
CFLAGS   := -std=c11 $(WARN) $(OPT) -D_GNU_SOURCE -fno-fast-math
CXXFLAGS := -std=c++17 $(WARN) $(OPT) -I/usr/include/eigen3 -fno-fast-math
LDLIBS_C := -lm

SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
# The sanitizer build at -O1 with line tables (-g1): stack traces keep file and
# line, and it compiles 2.7x faster than -O2 -g (Eigen-heavy tests: 54 s -> 20 s
# per file), which was most of `make test`'s build time.
SAN_OPT  := -O1 -g1

GTEST_LIBS  := -lgtest -lgtest_main -pthread
MUJOCO_LIBS := -lmujoco
KDL_CFLAGS  := $(shell pkg-config --cflags orocos-kdl 2>/dev/null)
KDL_LIBS    := $(shell pkg-config --libs orocos-kdl 2>/dev/null || echo -lorocos-kdl)

# ---- sources ---------------------------------------------------------------
KIN_SRC  := $(wildcard firmware/kin/*.c)
KIN_OBJ  := $(KIN_SRC:%.c=$(OBJ)/%.o)
KIN_AOBJ := $(KIN_SRC:%.c=$(ASANOBJ)/%.o)
KIN_LIB  := $(BUILD)/lib/libmodicas_kin.a

# The firmware proper (C11): runtime, comm, controllers, sensor loops, HAL.
FW_SRC  := $(wildcard firmware/core/*.c firmware/comm/*.c firmware/control/*.c \
                      firmware/fts/*.c firmware/nav/*.c firmware/vf/*.c hal/*.c)
FW_OBJ  := $(FW_SRC:%.c=$(OBJ)/%.o)
FW_AOBJ := $(FW_SRC:%.c=$(ASANOBJ)/%.o)
FW_LIB  := $(BUILD)/lib/libmodicas_fw.a

# The simulated hardware (C11): the MuJoCo plant and its renderer.
SIM_SRC  := $(wildcard sim_hal/*.c)
SIM_OBJ  := $(SIM_SRC:%.c=$(OBJ)/%.o)
SIM_AOBJ := $(SIM_SRC:%.c=$(ASANOBJ)/%.o)
SIM_LIB  := $(BUILD)/lib/libmodicas_sim.a
SIM_LIBS := -lmujoco -lEGL -lOpenGL -lpng -lz

FW_LIBS := -linih -lpthread -lm

UNIT_SRC  := $(wildcard tests/unit/*.cpp)
UNIT_OBJ  := $(UNIT_SRC:%.cpp=$(OBJ)/%.o)
UNIT_AOBJ := $(UNIT_SRC:%.cpp=$(ASANOBJ)/%.o)

KINTOOL_SRC := $(wildcard host_tools/modicas-kin/*.cpp)
KINTOOL_OBJ := $(KINTOOL_SRC:%.cpp=$(OBJ)/%.o)

BENCH_KIN_SRC := bench/bench_kin.cpp
BENCH_KIN_OBJ := $(BENCH_KIN_SRC:%.cpp=$(OBJ)/%.o)

PROGRAMS := $(BIN)/modicasd $(BIN)/unit_tests $(BIN)/modicas-kin $(BIN)/bench_kin \
            $(BIN)/bench_runtime $(BIN)/bench_gvf

# ---- top-level targets -------------------------------------------------------
.PHONY: all test unit asan tooltests bench bench-run demo clean deps

all: $(PROGRAMS)

deps:
	@bash scripts/install-deps.sh

# `make test` brings its own dependencies, then builds in a second make so
# that pkg-config answers are taken after the install: first every program
# the tests run, in parallel (JOBS, default: all CPUs), then the test steps
# one after another (some measure timing: they do not share the CPUs).
# TEST_STEPS / BENCH_STEPS / TEST_BINS: what fragments in mk/ append.
TEST_STEPS  ?=
BENCH_STEPS ?=
TEST_BINS   ?=
JOBS        ?= $(shell nproc 2>/dev/null || echo 2)

test: deps
	@echo "== building everything the tests run ($(JOBS) jobs) =="
	@$(MAKE) --no-print-directory -j$(JOBS) all $(BIN)/unit_tests_asan $(TEST_BINS)
	@$(MAKE) --no-print-directory unit asan tooltests $(TEST_STEPS)
	@echo "make test: all test suites passed"

unit: $(BIN)/unit_tests
	@echo "== unit tests (sim_hal/models and reference data as oracles) =="
	$(BIN)/unit_tests --gtest_brief=1

asan: $(BIN)/unit_tests_asan
	@echo "== unit tests under AddressSanitizer + UndefinedBehaviorSanitizer =="
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(BIN)/unit_tests_asan --gtest_brief=1

tooltests: $(BIN)/modicas-kin $(BIN)/modicasd
	@echo "== command-line tool tests =="
	bash tests/tools/test_modicas_kin.sh $(BIN)/modicas-kin
	bash tests/tools/test_modicasd.sh $(BIN)/modicasd

bench: deps
	@$(MAKE) --no-print-directory bench-run

bench-run: $(BIN)/bench_kin $(BIN)/bench_runtime $(BIN)/bench_gvf $(BENCH_STEPS)
	@mkdir -p $(BUILD)/bench
	$(BIN)/bench_kin --out $(BUILD)/bench/kin.json
	$(BIN)/bench_runtime --out $(BUILD)/bench/runtime.json
	$(BIN)/bench_gvf --out $(BUILD)/bench/gvf.json

demo: deps
	@$(MAKE) --no-print-directory -j$(JOBS) all
	@bash scripts/demo.sh $(BUILD)

clean:
	rm -rf $(BUILD)

# ---- libraries and programs -------------------------------------------------
$(KIN_LIB): $(KIN_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_kin_asan.a: $(KIN_AOBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

$(FW_LIB): $(FW_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_fw_asan.a: $(FW_AOBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

$(SIM_LIB): $(SIM_OBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_sim_asan.a: $(SIM_AOBJ)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

ALL_LIBS      := $(FW_LIB) $(SIM_LIB) $(KIN_LIB)
ALL_LIBS_ASAN := $(BUILD)/lib/libmodicas_fw_asan.a $(BUILD)/lib/libmodicas_sim_asan.a \
                 $(BUILD)/lib/libmodicas_kin_asan.a
# The firmware and the plant refer to each other only through the HAL
# registry; --start-group lets the linker resolve that in any order.
LINK_ALL      = -Wl,--start-group $(1) -Wl,--end-group $(SIM_LIBS) $(FW_LIBS)

$(BIN)/modicasd: $(OBJ)/firmware/modicasd.o $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(call LINK_ALL,$(ALL_LIBS))

$(BIN)/unit_tests: $(UNIT_OBJ) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(UNIT_OBJ) $(call LINK_ALL,$(ALL_LIBS)) $(GTEST_LIBS)

$(BIN)/unit_tests_asan: $(UNIT_AOBJ) $(ALL_LIBS_ASAN)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(SANFLAGS) -o $@ $(UNIT_AOBJ) $(call LINK_ALL,$(ALL_LIBS_ASAN)) $(GTEST_LIBS)

$(BIN)/modicas-kin: $(KINTOOL_OBJ) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(KINTOOL_OBJ) $(KIN_LIB) $(LDLIBS_C)

$(BIN)/bench_runtime: $(OBJ)/bench/bench_runtime.o $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(call LINK_ALL,$(ALL_LIBS))

$(BIN)/bench_gvf: $(OBJ)/bench/bench_gvf.o $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(call LINK_ALL,$(ALL_LIBS))

$(BIN)/bench_kin: $(BENCH_KIN_OBJ) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(BENCH_KIN_OBJ) $(KIN_LIB) $(KDL_LIBS) $(LDLIBS_C)

# ---- pattern rules ------------------------------------------------------------
# Unit tests find the MJCF model relative to the repository root; the plant
# has the model's path built in (overridable with [hal] model).
$(OBJ)/tests/%.o: CPPFLAGS += -DMODICAS_SOURCE_DIR=\"$(CURDIR)\"
$(ASANOBJ)/tests/%.o: CPPFLAGS += -DMODICAS_SOURCE_DIR=\"$(CURDIR)\"
$(OBJ)/sim_hal/%.o: CPPFLAGS += -DMODICAS_MODEL_PATH=\"$(CURDIR)/sim_hal/models/pa10_6c.xml\"
$(ASANOBJ)/sim_hal/%.o: CPPFLAGS += -DMODICAS_MODEL_PATH=\"$(CURDIR)/sim_hal/models/pa10_6c.xml\"
$(OBJ)/bench/%.o: CXXFLAGS += $(KDL_CFLAGS)

$(OBJ)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

$(OBJ)/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

$(ASANOBJ)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(SANFLAGS) $(SAN_OPT) -c $< -o $@

$(ASANOBJ)/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) $(SANFLAGS) $(SAN_OPT) -c $< -o $@

# Fragments of subsystems (DDS, CAN, ...): each adds its sources, programs
# and test steps; see mk/README.
-include $(sort $(wildcard mk/*.mk))

# build/image/ holds the image's root file system (etc/*.d, ...): not ours, not searched.
-include $(shell find $(BUILD) -path $(BUILD)/image -prune -o -name '*.d' -type f -print 2>/dev/null)
