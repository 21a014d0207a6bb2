/*
 * hal_testmod.c - HAL modules for the registry's tests (tests/unit/test_hal_registry.cpp),
 * built from this one file with -DTESTMOD_VARIANT=N into build/lib/test/:
 *
 *   1  hal_testmod.so      a good module: one instance "testmod" (robot read only)
 *   2  hal_twomods.so      two instances in one module (refused: a module holds one)
 *   3  hal_ideal.so        an instance called "ideal" (refused: that name is linked)
 *   4  hal_badabi.so       built for another ABI (refused)
 *
 * Linked as the plant module is (hal/module/hal_module.c, the version script).
 */
#include <string.h>

#include "hal_registry.h"

#ifndef TESTMOD_VARIANT
#error "TESTMOD_VARIANT must be 1..4"
#endif

#if TESTMOD_VARIANT == 4
#undef HAL_MODULE_ABI
#define HAL_MODULE_ABI 999
#include "../../hal/module/hal_module.c"
#endif

static int tm_open(hal_instance *inst, const hal_options *opt)
{
    (void)inst;
    (void)opt;
    return HAL_OK;
}

static void tm_close(hal_instance *inst)
{
    (void)inst;
}

static int tm_read(hal_instance *inst, hal_robot_state *st)
{
    (void)inst;
    memset(st, 0, sizeof *st);
    st->q[0] = 0.25; /* what the test reads back */
    return HAL_OK;
}

static const hal_api tm_api = { .open = tm_open, .close = tm_close, .robot_read = tm_read };

#if TESTMOD_VARIANT == 3
static hal_instance tm_instance = { "ideal", "a second 'ideal'", HAL_CAP_ROBOT, &tm_api, NULL, 0 };
#else
static hal_instance tm_instance = { "testmod", "the registry's test module", HAL_CAP_ROBOT,
                                    &tm_api, NULL, 0 };
#endif
HAL_INSTANCE_REGISTER(testmod, tm_instance);

#if TESTMOD_VARIANT == 2
static hal_instance tm_second = { "testmod2", "a second instance", HAL_CAP_ROBOT, &tm_api, NULL, 0 };
HAL_INSTANCE_REGISTER(testmod2, tm_second);
#endif
