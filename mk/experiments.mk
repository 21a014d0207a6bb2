# mk/experiments.mk - the thesis's experiments of 5.9 and 6.5 reproduced on
# the MuJoCo plant (issue 6 section 3; docs/experiments.md).
#
#   make experiments    install dependencies if missing, build
#                       build/bin/modicas-experiments, run every experiment
#                       at 200 Hz and 1 kHz, then (EXP_CANFD=1, the default)
#                       the CAN path's part in one VM boot, then write the
#                       plots and build/experiments/report.md
#                       (scripts/experiments_report.py)
#   make experiments-canfd  only the CAN path's part (issue 13 section 1):
#                       modicas-experiments --can vcan0,fd,multi_axis,lockstep
#                       at 1 kHz with pa10-sim's MuJoCo backend, in the vcan
#                       VM (tests/vcan/run_vm.sh experiments; EXP_CANFD_ONLY
#                       picks the runs, default Table 5.1); its tables go into
#                       results.json under "at_1khz_canfd" (docs/experiments.md)
#
# Plots need Debian's matplotlib: the report runs with /usr/bin/python3
# (the python3 on PATH may be a pyenv without it).

EXP_SRC := $(wildcard host_tools/experiments/*.cpp)
EXP_OBJ := $(EXP_SRC:%.cpp=$(OBJ)/%.o)
# Not a host tool: a simulation harness that runs the firmware and the plant
# in process (like tests/), so it compiles with the firmware's include set,
# named here (docs/architecture.md, "Dependencies"); not shipped to hosts.
EXP_CPPFLAGS := -Ifirmware -Ihal/include -Ihal -Iproto -Isim_hal -MMD -MP
$(EXP_OBJ): CPPFLAGS := $(EXP_CPPFLAGS)
EXP_OUT := $(BUILD)/experiments
EXP_PY  ?= /usr/bin/python3
EXP_CANFD ?= 1

PROGRAMS += $(BIN)/modicas-experiments

$(BIN)/modicas-experiments: $(EXP_OBJ) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(EXP_OBJ) $(call LINK_ALL,$(ALL_LIBS))

.PHONY: experiments experiments-run experiments-report experiments-canfd

experiments: deps
	@$(MAKE) --no-print-directory experiments-run

experiments-run: $(BIN)/modicas-experiments $(if $(filter 1,$(EXP_CANFD)),$(BIN)/pa10-sim $(HAL_MODULES))
	@mkdir -p $(EXP_OUT)
	@start=$$(date +%s); \
	$(BIN)/modicas-experiments --out $(EXP_OUT) $(EXP_ARGS); rc=$$?; \
	if [ "$(EXP_CANFD)" = 1 ]; then $(MAKE) --no-print-directory experiments-canfd-vm || rc=1; fi; \
	$(EXP_PY) scripts/experiments_report.py $(EXP_OUT) || exit 1; \
	echo "make experiments: $$(( $$(date +%s) - start )) s; see $(EXP_OUT)/report.md"; \
	exit $$rc

experiments-report:
	$(EXP_PY) scripts/experiments_report.py $(EXP_OUT)

# The CAN path's part: one VM boot; what it wrote goes to $(EXP_OUT)/canfd/,
# which experiments_report.py merges into results.json ("at_1khz_canfd").
experiments-canfd: $(BIN)/modicas-experiments $(BIN)/pa10-sim $(HAL_MODULES)
	@$(MAKE) --no-print-directory experiments-canfd-vm; rc=$$?; \
	$(EXP_PY) scripts/experiments_report.py $(EXP_OUT) || exit 1; exit $$rc

.PHONY: experiments-canfd-vm
experiments-canfd-vm:
	@mkdir -p $(EXP_OUT)
	@bash tests/vcan/run_vm.sh experiments $(BUILD); rc=$$?; \
	rm -rf $(EXP_OUT)/canfd; mkdir -p $(EXP_OUT)/canfd; \
	cp -r $(BUILD)/vcan-experiments/canfd/. $(EXP_OUT)/canfd/ 2>/dev/null; exit $$rc
