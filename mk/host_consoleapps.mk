# mk/consoleapps.mk - the console's Application and Visualization parts
# (issue 10 section 2): the arm's geometry for the 3D view, the execution
# modules' logic (teach, GVF preview) and their tests. docs/console.md.
#
#   build/share/modicas/console/model.json   the arm from the MJCF (scripts/mjcf2json.py),
#                                            served by modicas-console at /model.json
#   make console-model-test   model.json against MuJoCo's own forward kinematics
#                             (build/bin/mjcf_fk, libmujoco: 1e-9 m, 12 poses)
#   make consoleapps-test     the modules' unit tests (build/bin/consoleapps_tests)

CONSOLE_SHARE := $(BUILD)/share/modicas/console
CONSOLE_MODEL := $(CONSOLE_SHARE)/model.json

$(CONSOLE_MODEL): sim_hal/models/pa10_6c.xml scripts/mjcf2json.py
	@mkdir -p $(@D)
	python3 scripts/mjcf2json.py $< $@

$(BIN)/mjcf_fk: tests/console/mjcf_fk.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(MUJOCO_LIBS) -lm

PROGRAMS   += $(CONSOLE_MODEL)
TEST_BINS  += $(CONSOLE_MODEL) $(BIN)/mjcf_fk
TEST_STEPS += console-model-test

.PHONY: console-model-test
console-model-test: $(CONSOLE_MODEL) $(BIN)/mjcf_fk
	@echo "== console: model.json against MuJoCo's forward kinematics =="
	python3 tests/console/check_model.py sim_hal/models/pa10_6c.xml $(CONSOLE_MODEL) $(BIN)/mjcf_fk
	@echo "== console: ... and the check fails for a model.json with one body 1 um off =="
	python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); b=[b for b in d["bodies"] if b["name"]=="forearm"][0]; b["pos"][2]+=1e-6; json.dump(d,open(sys.argv[2],"w"))' \
	  $(CONSOLE_MODEL) $(BUILD)/console-model-bad.json
	! python3 tests/console/check_model.py sim_hal/models/pa10_6c.xml $(BUILD)/console-model-bad.json $(BIN)/mjcf_fk > $(BUILD)/console-model-bad.log
	grep -q "FAIL body forearm" $(BUILD)/console-model-bad.log

# ---- the execution modules' logic and its unit tests ---------------------------
# teach.c and gvf_preview.c are host code (HOST_CPPFLAGS: proto, host_tools/lib);
# modicas-console links the same objects (CONSOLEAPPS_OBJ).
CONSOLEAPPS_SRC  := host_tools/console/teach.c host_tools/console/gvf_preview.c
CONSOLEAPPS_OBJ  := $(CONSOLEAPPS_SRC:%.c=$(OBJ)/%.o)
CONSOLEAPPS_LIBS := -ljansson
CONSOLEAPPS_TOBJ := $(OBJ)/tests/console/test_apps.o

# (deferred `=`: this fragment is read before mk/dds.mk defines HOST_CPPFLAGS)
$(CONSOLEAPPS_OBJ): CPPFLAGS = $(HOST_CPPFLAGS)
$(CONSOLEAPPS_TOBJ): CPPFLAGS = $(HOST_CPPFLAGS) -Ihost_tools/console

$(OBJ)/tests/console/%.o: tests/console/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(CPPFLAGS) -c $< -o $@

$(BIN)/consoleapps_tests: $(CONSOLEAPPS_TOBJ) $(CONSOLEAPPS_OBJ) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $^ $(CONSOLEAPPS_LIBS) -lm $(GTEST_LIBS)

TEST_BINS  += $(BIN)/consoleapps_tests
TEST_STEPS += consoleapps-test

.PHONY: consoleapps-test
consoleapps-test: $(BIN)/consoleapps_tests
	@echo "== console: the execution modules' logic (teach, GVF preview) =="
	$(BIN)/consoleapps_tests --gtest_brief=1

# ---- into modicas-console (mk/host_console.mk, read before this fragment) -------
# app_*.cpp are in CONSOLE_SRC (host_tools/console/*.cpp); their C logic, the
# calibrate-tool procedure and jansson are added to the console's link here.
CONSOLEAPPS_LINK_OBJ := $(CONSOLEAPPS_OBJ) $(OBJ)/host_tools/modicas/calibrate_tool.o \
                        $(OBJ)/host_tools/modicas/host_steps.o $(OBJ)/host_tools/modicas/tool_calib.o
ifdef CONSOLE_BIN
CONSOLE_OBJ += $(CONSOLEAPPS_LINK_OBJ)
$(CONSOLE_BIN): $(CONSOLEAPPS_LINK_OBJ) $(CONSOLE_MODEL)
$(CONSOLE_BIN): HOST_LINK += -ljansson
endif

# ---- the browser test of the Application and Visualization sections ----------
# tests/console/test_apps.py: headless chromium (selenium) against modicasd
# on the MuJoCo plant (--clock sim --pace 1) and modicas-console, domain 183.
ifdef CONSOLE_BIN
TEST_STEPS += console-apps-test
.PHONY: console-apps-test
console-apps-test: $(CONSOLE_BIN) $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES) $(CONSOLE_MODEL)
	@echo "== console: teach, tool calibration, GVF planning, the 3D view in headless chromium =="
	/usr/bin/python3 tests/console/test_apps.py --build $(BUILD)
endif
