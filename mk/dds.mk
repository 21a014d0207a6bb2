# mk/dds.mk - the command protocol and its Cyclone DDS transport (issue 4;
# docs/protocol.md): IDL generation (idlc), libmodicas (CSM, DRM), the
# `modicas` CLI, proto_tool (docs, golden vectors, fuzz seeds), the DDS
# tests and the comm benchmark (the protocol's fuzz harness: mk/fuzz.mk).
#
#   make protocol-doc      rewrite the generated section of docs/protocol.md
#   make protocol-golden   rewrite tests/golden/protocol.golden
#   make protocol-corpus   rewrite the fuzz seeds in tests/fuzz/corpus/
# (the only targets here that write outside build/: they regenerate
# checked-in files after proto/commands.def changed; `make test` fails
# until they are current).
#
# The firmware sources in firmware/comm/ come in through FW_SRC; what they
# need from here is the generated IDL code (inside libmodicas_fw.a) and
# -lddsc (FW_LIBS, used by LINK_ALL when a program is linked).

DDS_GEN      := $(BUILD)/gen
DDS_IDL      := proto/modicas_dds.idl
DDS_GEN_C    := $(DDS_GEN)/modicas_dds.c
DDS_GEN_H    := $(DDS_GEN)/modicas_dds.h
DDS_GEN_OBJ  := $(OBJ)/gen/modicas_dds.o
DDS_GEN_AOBJ := $(ASANOBJ)/gen/modicas_dds.o
DDS_LIBS     := -lddsc

FW_LIBS += $(DDS_LIBS)

# Tests and the benchmark set CYCLONEDDS_URI themselves: loopback only, no
# multicast, unicast discovery to localhost (tests/dds/loopback_uri.h).

$(DDS_GEN_C) $(DDS_GEN_H) &: $(DDS_IDL)
	@mkdir -p $(DDS_GEN)
	idlc -o $(DDS_GEN) $<

$(DDS_GEN_OBJ): $(DDS_GEN_C) $(DDS_GEN_H)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -fPIC -I$(DDS_GEN) -c $< -o $@

$(DDS_GEN_AOBJ): $(DDS_GEN_C) $(DDS_GEN_H)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(SANFLAGS) $(SAN_OPT) -I$(DDS_GEN) -c $< -o $@

$(FW_LIB): $(DDS_GEN_OBJ)
$(BUILD)/lib/libmodicas_fw_asan.a: $(DDS_GEN_AOBJ)

DDS_FW_OBJ := $(OBJ)/firmware/comm/comm_dds.o $(ASANOBJ)/firmware/comm/comm_dds.o
$(DDS_FW_OBJ): $(DDS_GEN_H)
$(DDS_FW_OBJ): CPPFLAGS += -I$(DDS_GEN)

# ---- libmodicas (host, C) ---------------------------------------------------------
# A shared library (soname libmodicas.so.$(MODLIB_SOVERSION)) with libmodicas_proto
# inside, and a static one for the in-process tests. It compiles with
# HOST_CPPFLAGS: proto/, host_tools/lib and the kin library's headers only
# (build/hostinc/kin -> firmware/kin), so an include of firmware/ or hal/ from
# a host tool is a build error (docs/architecture.md, "Dependencies").
MODLIB_SRC := $(wildcard host_tools/lib/*.c)
MODLIB_OBJ := $(MODLIB_SRC:%.c=$(OBJ)/%.o)
MODLIB     := $(BUILD)/lib/libmodicas.a
MODLIB_SOVERSION := 0
MODLIB_VERSION   := 0.2.0
MODLIB_SO        := $(BUILD)/lib/libmodicas.so.$(MODLIB_VERSION)
MODLIB_SONAME    := libmodicas.so.$(MODLIB_SOVERSION)
HOSTINC          := $(BUILD)/hostinc
HOST_CPPFLAGS    := -Iproto -Ihost_tools/lib -I$(HOSTINC) -MMD -MP

$(HOSTINC)/kin:
	@mkdir -p $(@D)
	ln -sfn $(CURDIR)/firmware/kin $@

$(MODLIB_OBJ): $(DDS_GEN_H) | $(HOSTINC)/kin
$(MODLIB_OBJ): CPPFLAGS := $(HOST_CPPFLAGS) -I$(DDS_GEN)
$(MODLIB_OBJ): CFLAGS += -fPIC

$(MODLIB): $(MODLIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(MODLIB_SO): $(MODLIB_OBJ) $(DDS_GEN_OBJ) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,$(MODLIB_SONAME) -Wl,--no-undefined -o $@ $(MODLIB_OBJ) $(DDS_GEN_OBJ) \
	  -Wl,--whole-archive $(PROTO_LIB) -Wl,--no-whole-archive $(DDS_LIBS) -lpthread -lm
	ln -sfn libmodicas.so.$(MODLIB_VERSION) $(BUILD)/lib/$(MODLIB_SONAME)
	ln -sfn $(MODLIB_SONAME) $(BUILD)/lib/libmodicas.so

# Host programs link the shared library (found next to them: $ORIGIN/../lib)
# and the kin library; nothing of the firmware.
HOST_LINK = -L$(BUILD)/lib -Wl,-rpath,'$$ORIGIN/../lib' -lmodicas $(KIN_LIB) -lm

# ---- the modicas CLI (C++17, CLI11, nlohmann-json) -----------------------------
# All of it compiles with HOST_CPPFLAGS; calibrate-tool's estimator
# (tool_calib.c) and its reader of modicasd's ini (target_config.cpp) are
# host code here. The unit tests use both (with the firmware as the oracle).
CLI_SRC   := $(wildcard host_tools/modicas/*.cpp)
CLI_OBJ   := $(CLI_SRC:%.cpp=$(OBJ)/%.o)
CLI_CSRC  := $(wildcard host_tools/modicas/*.c)
CLI_COBJ  := $(CLI_CSRC:%.c=$(OBJ)/%.o)
CLI_CAOBJ := $(CLI_CSRC:%.c=$(ASANOBJ)/%.o) $(ASANOBJ)/host_tools/modicas/target_config.o
$(CLI_OBJ) $(CLI_COBJ) $(CLI_CAOBJ): CPPFLAGS := $(HOST_CPPFLAGS)
$(CLI_OBJ) $(CLI_COBJ) $(CLI_CAOBJ): | $(HOSTINC)/kin

$(BIN)/modicas: $(CLI_OBJ) $(CLI_COBJ) $(MODLIB_SO) $(KIN_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(CLI_OBJ) $(CLI_COBJ) $(HOST_LINK) -linih

# The unit tests of tool_calib and target_config (tests/unit/test_fts_calib.cpp,
# test_host_config.cpp) link those objects and see host_tools/modicas.
UNIT_HOST_OBJ  := $(CLI_COBJ) $(OBJ)/host_tools/modicas/target_config.o
UNIT_HOST_AOBJ := $(CLI_CAOBJ)
$(OBJ)/tests/unit/%.o $(ASANOBJ)/tests/unit/%.o: CPPFLAGS += -Ihost_tools/modicas
$(BIN)/unit_tests: $(UNIT_HOST_OBJ)
$(BIN)/unit_tests: UNIT_OBJ += $(UNIT_HOST_OBJ)
$(BIN)/unit_tests_asan: $(UNIT_HOST_AOBJ)
$(BIN)/unit_tests_asan: UNIT_AOBJ += $(UNIT_HOST_AOBJ)

# modicas-kin (the top-level Makefile's program) is a host tool too: the kin
# library only.
$(KINTOOL_OBJ): CPPFLAGS := $(HOST_CPPFLAGS)
$(KINTOOL_OBJ): | $(HOSTINC)/kin

# ---- proto_tool ---------------------------------------------------------------------
$(BIN)/proto_tool: $(OBJ)/proto/proto_tool.o $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(PROTO_LIB) -lm

.PHONY: protocol-doc protocol-golden protocol-corpus dds-test bench-comm

protocol-doc: $(BIN)/proto_tool
	$(BIN)/proto_tool doc > $(BUILD)/protocol-doc.md
	awk -v gen=$(BUILD)/protocol-doc.md '/<!-- END proto_tool doc -->/{skip=0} !skip{print} \
	  /<!-- BEGIN proto_tool doc -->/{while ((getline l < gen) > 0) print l; skip=1}' \
	  docs/protocol.md > $(BUILD)/protocol.md.new
	mv $(BUILD)/protocol.md.new docs/protocol.md

protocol-golden: $(BIN)/proto_tool
	@mkdir -p tests/golden
	$(BIN)/proto_tool golden > tests/golden/protocol.golden

protocol-corpus: $(BIN)/proto_tool
	rm -rf tests/fuzz/corpus
	mkdir -p tests/fuzz/corpus
	$(BIN)/proto_tool corpus tests/fuzz/corpus

# ---- DDS tests (own binary: they need Cyclone and spawn the programs) -------------
DDST_SRC := $(wildcard tests/dds/*.cpp)
DDST_OBJ := $(DDST_SRC:%.cpp=$(OBJ)/%.o)
$(DDST_OBJ): $(DDS_GEN_H)
$(DDST_OBJ): CPPFLAGS += -I$(DDS_GEN) -Ihost_tools/lib -DMODICAS_BIN_DIR=\"$(CURDIR)/$(BIN)\"

$(BIN)/dds_tests: $(DDST_OBJ) $(MODLIB) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(DDST_OBJ) $(MODLIB) $(call LINK_ALL,$(ALL_LIBS)) $(GTEST_LIBS)

dds-test: $(BIN)/dds_tests $(BIN)/modicasd $(BIN)/modicas $(BIN)/proto_tool
	@echo "== protocol: docs/protocol.md and the golden vectors match proto/commands.def =="
	$(BIN)/proto_tool doc > $(BUILD)/protocol-doc.md
	awk '/<!-- END proto_tool doc -->/{f=0} f{print} /<!-- BEGIN proto_tool doc -->/{f=1}' docs/protocol.md \
	  | diff -u - $(BUILD)/protocol-doc.md || { echo "docs/protocol.md is stale: make protocol-doc"; exit 1; }
	$(BIN)/proto_tool golden | diff -u tests/golden/protocol.golden - \
	  || { echo "encoder bytes differ from tests/golden/protocol.golden"; exit 1; }
	@echo "== DDS: target and hosts over loopback (in-process and end to end) =="
	$(BIN)/dds_tests --gtest_brief=1

# The in-process DDS tests (target end, libmodicas) again under ASan + UBSan.
MODLIB_AOBJ := $(MODLIB_SRC:%.c=$(ASANOBJ)/%.o)
DDST_AOBJ   := $(DDST_SRC:%.cpp=$(ASANOBJ)/%.o)
$(MODLIB_AOBJ) $(DDST_AOBJ): $(DDS_GEN_H)
$(MODLIB_AOBJ): CPPFLAGS := $(HOST_CPPFLAGS) -I$(DDS_GEN)
$(MODLIB_AOBJ): | $(HOSTINC)/kin
$(DDST_AOBJ): CPPFLAGS += -I$(DDS_GEN) -Ihost_tools/lib -DMODICAS_BIN_DIR=\"$(CURDIR)/$(BIN)\"

$(BIN)/dds_tests_asan: $(DDST_AOBJ) $(MODLIB_AOBJ) $(ALL_LIBS_ASAN)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(SANFLAGS) -o $@ $(DDST_AOBJ) $(MODLIB_AOBJ) $(call LINK_ALL,$(ALL_LIBS_ASAN)) $(GTEST_LIBS)

.PHONY: dds-asan
dds-asan: $(BIN)/dds_tests_asan
	@echo "== DDS in-process tests under AddressSanitizer + UndefinedBehaviorSanitizer =="
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(BIN)/dds_tests_asan --gtest_brief=1 --gtest_filter='DdsInproc.*'

# The libFuzzer harness of the protocol (tests/fuzz/fuzz_proto.c) and its
# `make test` step are in mk/fuzz.mk, with the other decoders' harnesses.

# ---- benchmark -------------------------------------------------------------------------
$(OBJ)/bench/bench_comm.o: $(DDS_GEN_H)
$(OBJ)/bench/bench_comm.o: CPPFLAGS += -I$(DDS_GEN) -Ihost_tools/lib -Itests/dds

$(BIN)/bench_comm: $(OBJ)/bench/bench_comm.o $(MODLIB) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $< $(MODLIB) $(call LINK_ALL,$(ALL_LIBS))

BENCH_COMM_TEL_S ?= 60
bench-comm: $(BIN)/bench_comm $(BIN)/modicasd
	@mkdir -p $(BUILD)/bench
	$(BIN)/bench_comm --modicasd $(BIN)/modicasd --out $(BUILD)/bench/comm.json \
	  --commands 5000 --telemetry-s $(BENCH_COMM_TEL_S) $(BENCH_COMM_ARGS)

DDS_PROGRAMS := $(BIN)/modicas $(BIN)/proto_tool $(BIN)/dds_tests $(BIN)/bench_comm
PROGRAMS    += $(DDS_PROGRAMS)
# `all` and `bench-run` took their prerequisites when the Makefile was read,
# before this fragment: add ours to them directly.
all: $(DDS_PROGRAMS)
bench-run: bench-comm
TEST_STEPS  += dds-test dds-asan
TEST_BINS   += $(BIN)/dds_tests_asan
BENCH_STEPS += bench-comm
