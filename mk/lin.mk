# mk/lin.mk - LIN's time law through the wrist singularity (issue 13 §2):
# the planner's benchmark (build/bench/lin.json, part of `make bench`).
# Its tests are unit tests (tests/unit/test_lin_singular.cpp,
# test_control_lin.cpp, test_cvel_adjoint.cpp), run by `make test`.

PROGRAMS += $(BIN)/bench_lin
BENCH_STEPS += lin-bench
# (bench-run's prerequisites were expanded before the fragments were read)
bench-run: lin-bench

$(BIN)/bench_lin: $(OBJ)/bench/bench_lin.o $(ALL_LIBS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(call LINK_ALL,$(ALL_LIBS))

.PHONY: lin-bench
lin-bench: $(BIN)/bench_lin
	@mkdir -p $(BUILD)/bench
	$(BIN)/bench_lin --out $(BUILD)/bench/lin.json
