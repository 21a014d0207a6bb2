# ndi.mk - the NDI tracker (issue 11 section 1; docs/ndi.md):
#
#   build/bin/ndi-sim        a simulated Polaris Vega on TCP (sim_hal/ndi-sim)
#   build/bin/ndi_tests      the `ndi` HAL instance against ndi-sim (tests/ndi/)
#   make ndi-test            (a `make test` step) ndi_tests, then modicasd
#                            --hal mujoco --nav ndi against ndi-sim
#                            (tests/ndi/test_modicasd_ndi.sh)
#   make ndi-bench           (a `make bench` step) build/bench/nav.json: BX
#                            decode time per frame and per handle
#
# hal/ndi.c and hal/ndi_bx.c come with FW_SRC (hal/*.c); ndi is in HAL_LINKED.
# ndi-sim links only the byte-level module (hal/ndi_bx.o): no HAL, no MuJoCo.

INC_sim_hal/ndi-sim := -Ihal/include -Ihal -Iproto -Isim_hal/ndi-sim
INC_tests/ndi       := $(INC_EVERYTHING) -Isim_hal/ndi-sim

NDISIM_OBJ := $(OBJ)/sim_hal/ndi-sim/main.o $(OBJ)/sim_hal/ndi-sim/ndi_sim_core.o $(OBJ)/hal/ndi_bx.o
NDITEST_OBJ := $(patsubst %.cpp,$(OBJ)/%.o,$(wildcard tests/ndi/*.cpp)) \
               $(OBJ)/sim_hal/ndi-sim/ndi_sim_core.o

PROGRAMS += $(BIN)/ndi-sim $(BIN)/ndi_tests

$(BIN)/ndi-sim: $(NDISIM_OBJ)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $(NDISIM_OBJ) -lm

$(BIN)/ndi_tests: $(NDITEST_OBJ) $(TARGET_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(NDITEST_OBJ) $(call LINK_TARGET,$(TARGET_LIBS)) $(GTEST_LIBS)

$(BIN)/bench_nav: $(OBJ)/bench/bench_nav.o $(OBJ)/hal/ndi_bx.o
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $^ -lm

.PHONY: ndi-test ndi-bench
ndi-test: $(BIN)/ndi_tests $(BIN)/ndi-sim $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES)
	@echo "== the ndi HAL instance against ndi-sim; modicasd --nav ndi =="
	$(BIN)/ndi_tests --gtest_brief=1
	bash tests/ndi/test_modicasd_ndi.sh $(BUILD)

ndi-bench: $(BIN)/bench_nav
	@mkdir -p $(BUILD)/bench
	$(BIN)/bench_nav --out $(BUILD)/bench/nav.json

TEST_STEPS  += ndi-test
TEST_BINS   += $(BIN)/ndi_tests $(BIN)/ndi-sim
BENCH_STEPS += ndi-bench

# The byte level's libFuzzer harness (DEVELOPERS.md "Fuzzing"): one more name
# for fuzz.mk's fuzz-test and fuzz (its recipes take FUZZ_NAMES when they run).
FUZZ_SRC_ndi_bx := hal/ndi_bx.c
$(eval $(call FUZZ_RULE,ndi_bx))
FUZZ_NAMES += ndi_bx
FUZZ_BINS  += $(BIN)/fuzz_ndi_bx
fuzz-build fuzz-test fuzz: $(BIN)/fuzz_ndi_bx
TEST_BINS  += $(BIN)/fuzz_ndi_bx
