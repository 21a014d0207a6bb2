/*
 * runtime_check.h - the invariants of the state machine (runtime.h) and of
 * TCL-ROB's sub-state (control/tcl_rob.h), checked in the style of SQLite's
 * assert_pager_state(): one function that knows every rule relating the
 * fields, called at fixed points of the cycle in debug and sanitizer builds.
 *
 * Contract:
 *   - runtime_check_state() is always compiled (the tests call it on a
 *     runtime they corrupted on purpose). It reads, never writes; no
 *     allocation, no blocking, no printing. It returns RT_INV_OK (0) or the
 *     first invariant that does not hold: an rt_invariant, or a
 *     rob_invariant (values from 100) from tcl_rob_check().
 *   - runtime_assert_state() aborts the process with the invariant's name
 *     on stderr when one does not hold (a bug, never an operating condition:
 *     faults of the arm are latched and reacted to, not asserted).
 *   - RT_ASSERT_STATE(rt) is what runtime_cycle() calls: at its start, after
 *     every command it takes, and at its end. It expands to
 *     runtime_assert_state() when MODICAS_STATE_CHECKS is non-zero (the
 *     sanitizer builds, `make asan` and `make tsan`, set it) and to nothing
 *     otherwise (the release build: the cycle pays nothing).
 *   - runtime_state_checks_enabled() says which of the two the firmware
 *     library was built with (1: the cycle checks).
 *
 * The invariants hold between the steps of a cycle; they are listed with
 * their names in runtime_check.c (runtime_invariant_name()).
 */
#ifndef MODICAS_RUNTIME_CHECK_H
#define MODICAS_RUNTIME_CHECK_H

#include "core/runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef MODICAS_STATE_CHECKS
#define MODICAS_STATE_CHECKS 0
#endif

typedef enum {
    RT_INV_OK = 0,
    RT_INV_STATE_RANGE = 1,         /* state is CONFIGURATION, WAIT, RUNNING or EXIT */
    RT_INV_CLOSED_NOT_EXIT,         /* a closed runtime is in EXIT */
    RT_INV_ENDING_OUTSIDE_RUNNING,  /* stop/exit requested only in RUNNING (or EXIT) */
    RT_INV_TASKS_OUTSIDE_RUNNING,   /* CONFIGURATION, WAIT: no task loop runs, TCL-ROB OFF */
    RT_INV_RUNNING_WITHOUT_ROB,     /* RUNNING: TCL-ROB runs and is not OFF */
    RT_INV_BRAKES_IN_CONFIG,        /* CONFIGURATION: every brake applied */
    RT_INV_EMERGENCY,               /* emergency only in WAIT (or EXIT), and in WAIT
                                       exactly when a brake is released */
    RT_INV_OWNER_IN_CONFIG,         /* CONFIGURATION: no owner (INIT leaves it) */
    RT_INV_FAULT_REASON,            /* no fault latched: no reason kept */
    RT_INV_FATAL_NOT_EXIT,          /* an unrecoverable fault means EXIT */
    RT_INV__END
} rt_invariant;

int runtime_check_state(const modicas_runtime *rt);
const char *runtime_invariant_name(int inv);
void runtime_assert_state(const modicas_runtime *rt, const char *where);
int runtime_state_checks_enabled(void);

#if MODICAS_STATE_CHECKS
#define RT_ASSERT_STATE(rt, where) runtime_assert_state((rt), (where))
#else
#define RT_ASSERT_STATE(rt, where) ((void)0)
#endif

#ifdef __cplusplus
}
#endif

#endif
