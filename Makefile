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
CPPFLAGS := -MMD -MP
CFLAGS   := -std=c11 $(WARN) $(OPT) -D_GNU_SOURCE -fno-fast-math
CXXFLAGS := -std=c++17 $(WARN) $(OPT) -I/usr/include/eigen3 -fno-fast-math
LDLIBS_C := -lm

SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all \
            -DMODICAS_STATE_CHECKS=1
# The sanitizer build at -O1 with line tables (-g1): stack traces keep file and
# line, and it compiles 2.7x faster than -O2 -g (Eigen-heavy tests: 54 s -> 20 s
# per file), which was most of `make test`'s build time.
SAN_OPT  := -O1 -g1

GTEST_LIBS  := -lgtest -lgtest_main -pthread
MUJOCO_LIBS := -lmujoco
KDL_CFLAGS  := $(shell pkg-config --cflags orocos-kdl 2>/dev/null)
KDL_LIBS    := $(shell pkg-config --libs orocos-kdl 2>/dev/null || echo -lorocos-kdl)

# ---- include paths: each folder sees only what it may use ------------------
# (docs/architecture.md, "Dependencies"). A source file gets the INC_ of its
# own folder if there is one (sim_hal/pa10-sim), else that of its top folder:
# `$(call inc_of,FILE)` in every compile rule. A wrong-way include (the
# firmware including the plant's header, a driver the runtime's) is then a
# build error; `make layering-test` shows it (mk/layering.mk).
#   firmware/   its own folders, the HAL interface (hal/include), proto
#   hal/        drivers: the HAL interface, hal/ itself, proto, the pure math (firmware/kin)
#   sim_hal/    the plant: the HAL interface, proto, sim_hal/ itself
#   sim_hal/pa10-sim/  the virtual drives: the HAL interface, the CAN parts of hal/, proto
#   tests/, bench/: what they test; host_tools/, proto/: as before (their own part)
INC_firmware         := -Ifirmware -Ihal/include -Iproto
INC_hal              := -Ihal/include -Ihal -Iproto -Ifirmware/kin
INC_sim_hal          := -Ihal/include -Iproto -Isim_hal
INC_sim_hal/pa10-sim := -Ihal/include -Ihal -Iproto -Isim_hal/pa10-sim
INC_EVERYTHING       := -Ifirmware -Ihal/include -Ihal -Iproto -Isim_hal
INC_tests            := $(INC_EVERYTHING)
INC_bench            := $(INC_EVERYTHING)
# host_tools and proto: what HOST_CPPFLAGS (mk/dds.mk) and PROTO_CPPFLAGS
# allow (the objects also set those; the sanitizer builds take these);
# host_tools/experiments adds the firmware's set (EXP_CPPFLAGS).
INC_host_tools       := -Iproto -Ihost_tools/lib -I$(BUILD)/hostinc
INC_proto            := -Iproto
inc_dir_ = $(patsubst %/,%,$(dir $(1)))
inc_of   = $(if $(INC_$(call inc_dir_,$(1))),$(INC_$(call inc_dir_,$(1))),$(INC_$(firstword $(subst /, ,$(1)))))

# ---- sources ---------------------------------------------------------------
KIN_SRC  := $(wildcard firmware/kin/*.c)
KIN_OBJ  := $(KIN_SRC:%.c=$(OBJ)/%.o)
KIN_AOBJ := $(KIN_SRC:%.c=$(ASANOBJ)/%.o)
KIN_LIB  := $(BUILD)/lib/libmodicas_kin.a

# libmodicas_proto (C11, PIC, static): the protocol's leaf library - wire
# structs, codec, names, the text form of a command (proto/*.c but the
# proto_tool program). It compiles with -Iproto only: an include of firmware/
# or hal/ is a build error. Linked into the firmware, libmodicas and the tools.
PROTO_SRC  := $(filter-out proto/proto_tool.c,$(wildcard proto/*.c))
PROTO_OBJ  := $(PROTO_SRC:%.c=$(OBJ)/%.o)
PROTO_AOBJ := $(PROTO_SRC:%.c=$(ASANOBJ)/%.o)
PROTO_LIB  := $(BUILD)/lib/libmodicas_proto.a
PROTO_CPPFLAGS := -Iproto -MMD -MP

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

# The HAL instances a program links (they register themselves: hal_registry.h;
# -u pulls each one's object out of its archive). The target has the real
# arm's and the integrator; the plant comes to it as a module.
HAL_LINKED     := ideal pa10_can ndi
HAL_LINKED_SIM := $(HAL_LINKED) mujoco
hal_link        = $(foreach h,$(1),-Wl,-u,modicas_hal_$(h))

# The loadable plant (build/lib/modicas/hal_mujoco.so) and the models beside
# the build's programs (build/share/modicas/models/): both found relative to
# the executable (hal/include/hal_path.h), as installed under /usr.
HAL_MODULE_DIR := $(BUILD)/lib/modicas
HAL_MODULES    := $(HAL_MODULE_DIR)/hal_mujoco.so
HAL_MUJOCO_OBJ := $(OBJ)/sim_hal/mujoco_plant.o $(OBJ)/sim_hal/render_egl.o $(OBJ)/hal/hal_path.o \
                  $(OBJ)/hal/module/hal_module.o
MODEL_DIR      := $(BUILD)/share/modicas/models
MODEL_FILES    := $(patsubst sim_hal/models/%,$(MODEL_DIR)/%,$(wildcard sim_hal/models/*.xml))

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

# all: its prerequisites are named after the mk/ fragments are read (the end
# of this file), so that a fragment's PROGRAMS are built too.
all:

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
	rm -f $@ && $(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_kin_asan.a: $(KIN_AOBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(PROTO_LIB): $(PROTO_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_proto_asan.a: $(PROTO_AOBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(FW_LIB): $(FW_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_fw_asan.a: $(FW_AOBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(SIM_LIB): $(SIM_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(BUILD)/lib/libmodicas_sim_asan.a: $(SIM_AOBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

ALL_LIBS      := $(FW_LIB) $(SIM_LIB) $(KIN_LIB) $(PROTO_LIB)
ALL_LIBS_ASAN := $(BUILD)/lib/libmodicas_fw_asan.a $(BUILD)/lib/libmodicas_sim_asan.a \
                 $(BUILD)/lib/libmodicas_kin_asan.a $(BUILD)/lib/libmodicas_proto_asan.a
# LINK_ALL: a program with the plant linked in (tests, benches, experiments);
# LINK_TARGET: one without it (modicasd, pa10-sim: no MuJoCo, EGL, OpenGL or
# PNG; `--hal mujoco` loads the module). --start-group: the archives refer to
# each other in any order.
LINK_ALL      = $(call hal_link,$(HAL_LINKED_SIM)) -Wl,--start-group $(1) -Wl,--end-group \
                $(SIM_LIBS) $(FW_LIBS)
LINK_TARGET   = $(call hal_link,$(HAL_LINKED)) -Wl,--start-group $(1) -Wl,--end-group $(FW_LIBS)
TARGET_LIBS  := $(FW_LIB) $(KIN_LIB) $(PROTO_LIB)

$(BIN)/modicasd: $(OBJ)/firmware/modicasd.o $(TARGET_LIBS) | $(HAL_MODULES) $(MODEL_FILES)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(call LINK_TARGET,$(TARGET_LIBS))

# The plant as a module: its objects (PIC), the path helper, the entry point;
# only modicas_hal_module exported (hal/module/hal_module.map); -z defs: it
# needs nothing of the program that loads it.
$(HAL_MODULE_DIR)/hal_mujoco.so: $(HAL_MUJOCO_OBJ) hal/module/hal_module.map
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -shared -Wl,-soname,hal_mujoco.so -Wl,-z,defs \
	  -Wl,--version-script=hal/module/hal_module.map -o $@ $(HAL_MUJOCO_OBJ) $(SIM_LIBS) -lm

$(MODEL_DIR)/%: sim_hal/models/%
	@mkdir -p $(@D)
	cp $< $@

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
# Unit tests find reference files relative to the repository root (the
# programs' own lookups go relative to the executable: hal_path.h).
$(OBJ)/tests/%.o: CPPFLAGS += -DMODICAS_SOURCE_DIR=\"$(CURDIR)\"
$(ASANOBJ)/tests/%.o: CPPFLAGS += -DMODICAS_SOURCE_DIR=\"$(CURDIR)\"
$(OBJ)/bench/%.o: CXXFLAGS += $(KDL_CFLAGS)
# The module's objects are position-independent (the hal/ drivers as well:
# one object serves the programs and the module).
$(OBJ)/sim_hal/%.o $(OBJ)/hal/%.o: CFLAGS += -fPIC
# proto/: its own directory only (INC_proto), position-independent (libmodicas.so).
$(OBJ)/proto/%.o: CPPFLAGS := $(PROTO_CPPFLAGS)
$(OBJ)/proto/%.o: CFLAGS += -fPIC
$(ASANOBJ)/proto/%.o: CPPFLAGS := $(PROTO_CPPFLAGS)

$(OBJ)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(call inc_of,$<) $(CFLAGS) -c $< -o $@

$(OBJ)/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(call inc_of,$<) $(CXXFLAGS) -c $< -o $@

$(ASANOBJ)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(call inc_of,$<) $(CFLAGS) $(SANFLAGS) $(SAN_OPT) -c $< -o $@

$(ASANOBJ)/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(call inc_of,$<) $(CXXFLAGS) $(SANFLAGS) $(SAN_OPT) -c $< -o $@

# Fragments of subsystems (DDS, CAN, ...): each adds its sources, programs
# and test steps; see mk/README.
-include $(sort $(wildcard mk/*.mk))

# After the fragments: `all` and `bench-run` take what they added to
# PROGRAMS and BENCH_STEPS (a prerequisite list is expanded when its rule is
# read). Every program finds the models beside it (build/share/modicas/models).
all: $(PROGRAMS) $(HAL_MODULES) $(MODEL_FILES)
bench-run: $(BENCH_STEPS)
$(PROGRAMS): | $(MODEL_FILES)

# build/image/ holds the image's root file system (etc/*.d, ...): not ours, not searched.
-include $(shell find $(BUILD) -path $(BUILD)/image -prune -o -name '*.d' -type f -print 2>/dev/null)
