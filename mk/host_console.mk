# mk/host_console.mk - modicas-console, the operator console in the browser (issue
# 10; docs/console.md): the program (C++17, civetweb, nlohmann-json,
# libmodicas), its page (host_tools/console/www/, copied with Debian's
# three.js and Chart.js to build/share/modicas/console/), `make console`
# (modicasd on the MuJoCo plant plus the console), the `make test` step
# `console-test` (tests/console/: headless chromium through selenium) and the
# benchmark build/bench/console.json.
# (This fragment is named after dds.mk: it uses HOSTINC, MODLIB_SO; fragments are read in name order).
#
#   make console              modicasd --hal mujoco --clock sim --pace 1 + the console; prints the URL
#   make console-test         the browser tests (about 1-2 min)
#   make console-bench        build/bench/console.json (part of `make bench`)

CONSOLE_SRC := $(wildcard host_tools/console/*.cpp)
CONSOLE_OBJ := $(CONSOLE_SRC:%.cpp=$(OBJ)/%.o)
CONSOLE_BIN := $(BIN)/modicas-console
CONSOLE_WWW := $(BUILD)/share/modicas/console
CONSOLE_JS_THREE ?= /usr/share/javascript/three/three.min.js
CONSOLE_JS_CHART ?= /usr/share/javascript/chart.js/chart.min.js

$(CONSOLE_OBJ): CPPFLAGS := $(HOST_CPPFLAGS) -Ihost_tools/console -Ihost_tools/modicas
$(CONSOLE_OBJ): | $(HOSTINC)/kin

$(CONSOLE_BIN): $(CONSOLE_OBJ) $(OBJ)/host_tools/modicas/target_config.o $(MODLIB_SO) $(KIN_LIB) | console-www
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(CONSOLE_OBJ) $(OBJ)/host_tools/modicas/target_config.o $(HOST_LINK) \
	  -lcivetweb -linih -lpthread

# The page's assets as the console serves them (/static/NAME): the files of
# www/ (and what other parts put there, e.g. model.json) and the two Debian
# libraries under the names of the protocol.
CONSOLE_WWW_SRC := $(wildcard host_tools/console/www/*)
.PHONY: console-www
console-www: $(CONSOLE_WWW_SRC)
	@mkdir -p $(CONSOLE_WWW)
	cp -f $(CONSOLE_WWW_SRC) $(CONSOLE_WWW)/
	cp -f $(CONSOLE_JS_THREE) $(CONSOLE_WWW)/three.min.js
	cp -f $(CONSOLE_JS_CHART) $(CONSOLE_WWW)/chart.umd.js

PROGRAMS += $(CONSOLE_BIN)

.PHONY: console console-test console-bench
console: $(CONSOLE_BIN) $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES)
	@bash scripts/console.sh $(BUILD)

console-test: $(CONSOLE_BIN) $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES)
	@echo "== console: the operator console in headless chromium (tests/console) =="
	/usr/bin/python3 tests/console/test_console.py --build $(BUILD)

console-bench: $(CONSOLE_BIN) $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES)
	@mkdir -p $(BUILD)/bench
	/usr/bin/python3 bench/bench_console.py --build $(BUILD) --out $(BUILD)/bench/console.json

TEST_STEPS  += console-test
TEST_BINS   += $(CONSOLE_BIN)
BENCH_STEPS += console-bench
