# mk/experiments.mk - the thesis's experiments of 5.9 and 6.5 reproduced on
# the MuJoCo plant (issue 6 section 3; docs/experiments.md).
#
#   make experiments    install dependencies if missing, build
#                       build/bin/modicas-experiments, run every experiment
#                       at 200 Hz and 1 kHz, then write the plots and
#                       build/experiments/report.md (scripts/experiments_report.py)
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

PROGRAMS += $(BIN)/modicas-experiments

$(BIN)/modicas-experiments: $(EXP_OBJ) $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) -o $@ $(EXP_OBJ) $(call LINK_ALL,$(ALL_LIBS))

.PHONY: experiments experiments-run experiments-report

experiments: deps
	@$(MAKE) --no-print-directory experiments-run

experiments-run: $(BIN)/modicas-experiments
	@mkdir -p $(EXP_OUT)
	@start=$$(date +%s); \
	$(BIN)/modicas-experiments --out $(EXP_OUT) $(EXP_ARGS); rc=$$?; \
	$(EXP_PY) scripts/experiments_report.py $(EXP_OUT) || exit 1; \
	echo "make experiments: $$(( $$(date +%s) - start )) s; see $(EXP_OUT)/report.md"; \
	exit $$rc

experiments-report:
	$(EXP_PY) scripts/experiments_report.py $(EXP_OUT)
