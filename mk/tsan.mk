# mk/tsan.mk - ThreadSanitizer (issue 9, section 6): the tests that run more
# than one thread of ours - the --clock realtime executive (cycle thread +
# feeder/recorder thread), the DDS target and host in one process, and
# modicasd + the modicas CLI end to end over loopback - built with
# -fsanitize=thread and run with the reports as failures.
#
#   make tsan     build build/tsan/bin/{tsan_tests,modicasd,modicas}, run
#                 the tests TSAN_TESTS picks (part of `make test`)
#
# Everything lands under build/tsan (objects, libraries, the programs in
# build/tsan/bin, so the end-to-end tests spawn the TSan modicasd and CLI;
# their runs' files in build/tsan/dds-test). -O1 -g1 as the ASan build
# (SAN_OPT). A report in any process - the test binary or a program it
# spawned - is written to build/tsan/reports/ (TSAN_OPTIONS log_path) and
# fails the step, which then prints it.
#
# Which tests run: the gtest filter TSAN_TESTS (one variable: add a test's
# name, or its suite's, to extend it). The unit-test files compiled are
# TSAN_UNIT_SRC (only those, to keep the build small: Eigen-heavy files
# cost ~20 s each at -O1); every tests/dds/*.cpp is compiled, so a new DDS
# test needs only its name in TSAN_TESTS.
#
# Suppressions (tests/tsan/tsan.supp) are for third-party internals only,
# each with its reason; none names our code.

TSANOBJ   := $(BUILD)/tsan
TSANBIN   := $(TSANOBJ)/bin
# -fno-builtin-mem*: GCC expands a fixed-size memcpy inline (rep movs, SSE)
# after its TSan pass, so such copies went unchecked (the seqlock reader's
# copy of the snapshot, for one); as calls they go through TSan's
# interceptors.
TSANFLAGS := -fsanitize=thread -fno-omit-frame-pointer -fno-builtin-memcpy -fno-builtin-memmove \
             -fno-builtin-memset -DMODICAS_STATE_CHECKS=1

TSAN_UNIT_SRC ?= tests/unit/test_executive_pace.cpp tests/unit/test_executive_realtime.cpp \
                 tests/unit/test_spsc.cpp
# (E2E.AHostKilledDuringJvelStopsTheArmWithinTheLease passes too, 3 of 3,
# but it bounds the reaction to the lease within 11 ms, and the TSan
# modicasd came within 24 ms of that: not in the default set, not to flake.)
TSAN_TESTS    ?= ExecutivePace.*:ExecutiveRealtime.*:Spsc.*:DdsInproc.*:E2E.TheCliDrivesModicasdThroughAProcedure
TSAN_SUPP     := tests/tsan/tsan.supp
TSAN_OPTS     := halt_on_error=1 second_deadlock_stack=1 history_size=4 \
                 suppressions=$(CURDIR)/$(TSAN_SUPP) log_path=$(CURDIR)/$(TSANOBJ)/reports/tsan

TSAN_FW_OBJ   := $(FW_SRC:%.c=$(TSANOBJ)/%.o) $(PROTO_SRC:%.c=$(TSANOBJ)/%.o) $(TSANOBJ)/gen/modicas_dds.o
TSAN_SIM_OBJ  := $(SIM_SRC:%.c=$(TSANOBJ)/%.o)
TSAN_KIN_OBJ  := $(KIN_SRC:%.c=$(TSANOBJ)/%.o)
TSAN_MOD_OBJ  := $(MODLIB_SRC:%.c=$(TSANOBJ)/%.o)
TSAN_CLI_OBJ  := $(CLI_SRC:%.cpp=$(TSANOBJ)/%.o) $(CLI_CSRC:%.c=$(TSANOBJ)/%.o)
TSAN_TEST_OBJ := $(TSAN_UNIT_SRC:%.cpp=$(TSANOBJ)/%.o) $(DDST_SRC:%.cpp=$(TSANOBJ)/%.o)
TSAN_LIBS     := $(TSANOBJ)/lib/libmodicas_fw.a $(TSANOBJ)/lib/libmodicas_sim.a \
                 $(TSANOBJ)/lib/libmodicas_kin.a
TSAN_MODLIB   := $(TSANOBJ)/lib/libmodicas.a

# ---- objects: the same flags as build/obj, plus TSan ---------------------------------
$(TSANOBJ)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(call inc_of,$<) $(CFLAGS) $(TSANFLAGS) $(SAN_OPT) -c $< -o $@

$(TSANOBJ)/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(call inc_of,$<) $(CXXFLAGS) $(TSANFLAGS) $(SAN_OPT) -c $< -o $@

$(TSANOBJ)/gen/modicas_dds.o: $(DDS_GEN_C) $(DDS_GEN_H)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(TSANFLAGS) $(SAN_OPT) -I$(DDS_GEN) -c $< -o $@

$(TSANOBJ)/tests/%.o: CPPFLAGS += -DMODICAS_SOURCE_DIR=\"$(CURDIR)\"
# The TSan programs (the plant linked in) find the models beside them, as
# every program does: build/tsan/share/modicas/models.
$(TSANOBJ)/share/modicas/models/%: sim_hal/models/%
	@mkdir -p $(@D)
	cp $< $@
$(TSANOBJ)/firmware/comm/comm_dds.o $(TSAN_MOD_OBJ) $(TSAN_CLI_OBJ) $(TSAN_TEST_OBJ): $(DDS_GEN_H)
$(TSANOBJ)/firmware/comm/comm_dds.o: CPPFLAGS += -I$(DDS_GEN)
$(TSAN_MOD_OBJ): CPPFLAGS += -I$(DDS_GEN) -Ihost_tools/lib
$(TSAN_CLI_OBJ): CPPFLAGS += -Ihost_tools/lib
$(TSAN_MOD_OBJ) $(TSAN_CLI_OBJ): | $(HOSTINC)/kin
# The DDS tests spawn the programs of MODICAS_BIN_DIR: here the TSan ones.
$(TSAN_TEST_OBJ): CPPFLAGS += -I$(DDS_GEN) -Ihost_tools/lib -DMODICAS_BIN_DIR=\"$(CURDIR)/$(TSANBIN)\"

# ---- libraries and programs --------------------------------------------------------------
$(TSANOBJ)/lib/libmodicas_fw.a: $(TSAN_FW_OBJ)
$(TSANOBJ)/lib/libmodicas_sim.a: $(TSAN_SIM_OBJ)
$(TSANOBJ)/lib/libmodicas_kin.a: $(TSAN_KIN_OBJ)
$(TSAN_MODLIB): $(TSAN_MOD_OBJ)
$(TSAN_LIBS) $(TSAN_MODLIB):
	@mkdir -p $(@D)
	rm -f $@
	rm -f $@ && $(AR) rcs $@ $^

$(TSANBIN)/modicasd: $(TSANOBJ)/firmware/modicasd.o $(TSAN_LIBS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(TSANFLAGS) -o $@ $< $(call LINK_ALL,$(TSAN_LIBS))

$(TSANBIN)/modicas: $(TSAN_CLI_OBJ) $(TSAN_MODLIB) $(TSAN_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(TSANFLAGS) -o $@ $(TSAN_CLI_OBJ) $(TSAN_MODLIB) \
	  $(TSANOBJ)/lib/libmodicas_fw.a $(TSANOBJ)/lib/libmodicas_kin.a $(DDS_LIBS) -linih -lpthread -lm

$(TSANBIN)/tsan_tests: $(TSAN_TEST_OBJ) $(TSAN_MODLIB) $(TSAN_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(TSANFLAGS) -o $@ $(TSAN_TEST_OBJ) $(TSAN_MODLIB) \
	  $(call LINK_ALL,$(TSAN_LIBS)) $(GTEST_LIBS)

TSAN_PROGRAMS := $(TSANBIN)/tsan_tests $(TSANBIN)/modicasd $(TSANBIN)/modicas
$(TSAN_PROGRAMS): | $(TSANOBJ)/share/modicas/models/pa10_6c.xml

# ---- the step -----------------------------------------------------------------------------
.PHONY: tsan
tsan: $(TSAN_PROGRAMS)
	@echo "== ThreadSanitizer: realtime executive, DDS in process and end to end ($(TSAN_TESTS)) =="
	@rm -rf $(TSANOBJ)/reports $(TSANOBJ)/dds-test && mkdir -p $(TSANOBJ)/reports
	@start=$$(date +%s); \
	TSAN_OPTIONS="$(TSAN_OPTS)" $(TSANBIN)/tsan_tests --gtest_brief=1 --gtest_filter='$(TSAN_TESTS)'; \
	rc=$$?; \
	if [ -n "$$(ls -A $(TSANOBJ)/reports)" ]; then \
	  cat $(TSANOBJ)/reports/*; echo "make tsan: ThreadSanitizer reports above (in $(TSANOBJ)/reports)"; exit 1; \
	fi; \
	echo "make tsan: no ThreadSanitizer report ($$(( $$(date +%s) - start )) s)"; exit $$rc

TEST_STEPS += tsan
TEST_BINS  += $(TSAN_PROGRAMS)
