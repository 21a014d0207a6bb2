# ---- registration for navigation (host_tools/nav/, docs/navigation.md) --------------------
# The host library of hand-eye calibration (AX = XB) and paired-point
# registration, C++17 with Eigen: host code (HOST_CPPFLAGS), linked into the
# modicas CLI (calibrate-nav, register-patient), its TSan build and the unit
# tests (tests/unit/test_nav_reg.cpp; the firmware's parser of the file,
# firmware/nav/nav_registration.c, is in FW_SRC already).
NAV_SRC  := $(wildcard host_tools/nav/*.cpp)
NAV_OBJ  := $(NAV_SRC:%.cpp=$(OBJ)/%.o)
NAV_AOBJ := $(NAV_SRC:%.cpp=$(ASANOBJ)/%.o)
NAV_TOBJ := $(NAV_SRC:%.cpp=$(BUILD)/tsan/%.o)
$(NAV_OBJ) $(NAV_AOBJ) $(NAV_TOBJ): CPPFLAGS := $(HOST_CPPFLAGS)
$(NAV_OBJ) $(NAV_AOBJ) $(NAV_TOBJ): | $(HOSTINC)/kin

$(BIN)/modicas: $(NAV_OBJ)
$(BIN)/modicas: CLI_OBJ += $(NAV_OBJ)
$(BUILD)/tsan/bin/modicas: $(NAV_TOBJ)
$(BUILD)/tsan/bin/modicas: TSAN_CLI_OBJ += $(NAV_TOBJ)

$(OBJ)/tests/unit/test_nav%.o $(ASANOBJ)/tests/unit/test_nav%.o: CPPFLAGS += -Ihost_tools/nav
$(BIN)/unit_tests: $(NAV_OBJ)
$(BIN)/unit_tests: UNIT_OBJ += $(NAV_OBJ)
$(BIN)/unit_tests_asan: $(NAV_AOBJ)
$(BIN)/unit_tests_asan: UNIT_AOBJ += $(NAV_AOBJ)

# The registration file's libFuzzer harness (DEVELOPERS.md "Fuzzing"): one more
# name for fuzz.mk's fuzz-test and fuzz (their recipes take FUZZ_NAMES when they run).
FUZZ_SRC_navreg  := firmware/nav/nav_registration.c firmware/core/numlist.c
FUZZ_LIBS_navreg := -linih
$(eval $(call FUZZ_RULE,navreg))
FUZZ_NAMES += navreg
FUZZ_BINS  += $(BIN)/fuzz_navreg
fuzz-build fuzz-test fuzz: $(BIN)/fuzz_navreg
TEST_BINS  += $(BIN)/fuzz_navreg
