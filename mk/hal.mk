# mk/hal.mk - the HAL's boundaries (issue 12 section 1; docs/architecture.md,
# "Dependencies", "The HAL registry and the plant module"):
#
#   build/lib/modicas/hal_mujoco.so   the plant module (its rule: Makefile)
#   build/lib/test/hal_*.so           modules for the registry's unit tests
#                                     (tests/hal/hal_testmod.c, one per variant)
#   make layering-test                (a `make test` step) a wrong-way include is a
#                                     build error: probes compiled with each folder's
#                                     include path (tests/hal/layering.sh)
#   make hal-tooltests                (a `make test` step) modicasd and pa10-sim link
#                                     no MuJoCo/EGL/OpenGL/PNG, the module and the
#                                     models are found beside the executable or by
#                                     $MODICAS_HAL_DIR / $MODICAS_MODEL_DIR, a missing
#                                     module names its package, exit 5
#                                     (tests/tools/test_hal_module.sh)

HAL_TESTMOD_DIR := $(BUILD)/lib/test
HAL_TESTMODS    := $(HAL_TESTMOD_DIR)/hal_testmod.so $(HAL_TESTMOD_DIR)/hal_twomods.so \
                   $(HAL_TESTMOD_DIR)/hal_ideal.so $(HAL_TESTMOD_DIR)/hal_badabi.so
HAL_TESTMOD_VARIANT_hal_testmod := 1
HAL_TESTMOD_VARIANT_hal_twomods := 2
HAL_TESTMOD_VARIANT_hal_ideal   := 3
HAL_TESTMOD_VARIANT_hal_badabi  := 4
# variant 4 compiles the entry point itself (with another ABI number)
hal_testmod_entry = $(if $(filter 4,$(1)),,$(OBJ)/hal/module/hal_module.o)

$(HAL_TESTMOD_DIR)/%.so: tests/hal/hal_testmod.c $(OBJ)/hal/module/hal_module.o \
                         hal/module/hal_module.map $(wildcard hal/include/*.h)
	@mkdir -p $(@D)
	$(CC) $(INC_hal) $(CFLAGS) -fPIC -DTESTMOD_VARIANT=$(HAL_TESTMOD_VARIANT_$*) -shared \
	  -Wl,-z,defs -Wl,--version-script=hal/module/hal_module.map -o $@ $< \
	  $(call hal_testmod_entry,$(HAL_TESTMOD_VARIANT_$*))

# The registry's test knows what this program is linked with (its oracle).
$(OBJ)/tests/unit/test_hal_registry.o $(ASANOBJ)/tests/unit/test_hal_registry.o: \
  CPPFLAGS += -DMODICAS_TEST_LINKED_HALS='"$(HAL_LINKED_SIM)"'
$(BIN)/unit_tests $(BIN)/unit_tests_asan: | $(HAL_TESTMODS)

# ---- a wrong-way include is a build error -------------------------------------------
.PHONY: layering-test hal-tooltests
layering-test:
	@echo "== layering: each folder compiles with only the include paths it may use =="
	CC="$(CC)" CFLAGS="$(CFLAGS)" INC_FIRMWARE="$(INC_firmware)" INC_HAL="$(INC_hal)" \
	  INC_SIM="$(INC_sim_hal)" INC_PA10SIM="$(INC_sim_hal/pa10-sim)" \
	  bash tests/hal/layering.sh $(BUILD)/layering

hal-tooltests: $(BIN)/modicasd $(BIN)/pa10-sim $(BIN)/unit_tests $(HAL_MODULES) $(MODEL_FILES)
	@echo "== the HAL module: modicasd without MuJoCo, the module and models found by path =="
	bash tests/tools/test_hal_module.sh $(BUILD)

TEST_STEPS += layering-test hal-tooltests
TEST_BINS  += $(HAL_MODULES) $(MODEL_FILES) $(HAL_TESTMODS)
