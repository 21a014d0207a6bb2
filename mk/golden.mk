# golden.mk - the deterministic runs' telemetry stays bit-identical
# (issue 12 section 2; scripts/telemetry-golden.sh --help).
#
#   make telemetry-golden        run them and rewrite tests/golden/telemetry.sha256
#                                (after a deliberate change of behaviour: say why
#                                in the commit)
#   make telemetry-golden-test   (part of `make test`) run them and compare: any
#                                difference in a telemetry CSV, an ack log or an
#                                exit code fails
#
# The runs: every scenario of scenarios/, tests/vcan/scn/ and tests/golden/ on
# --hal mujoco and --hal ideal (--clock sim), and a 30 s soak (seed 3).

GOLDEN_TEL := tests/golden/telemetry.sha256
GOLDEN_BINS := $(BIN)/modicasd $(BIN)/modicas-soak

.PHONY: telemetry-golden telemetry-golden-test
telemetry-golden: $(GOLDEN_BINS)
	scripts/telemetry-golden.sh write $(GOLDEN_TEL) $(BIN)

telemetry-golden-test: $(GOLDEN_BINS)
	@echo "== telemetry golden: the deterministic runs bit-identical to $(GOLDEN_TEL) =="
	@mkdir -p $(BUILD)/golden
	TMPDIR=$(BUILD)/golden scripts/telemetry-golden.sh check $(GOLDEN_TEL) $(BIN)

TEST_STEPS += telemetry-golden-test
TEST_BINS  += $(GOLDEN_BINS)
