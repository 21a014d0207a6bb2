/*
 * runtime_check.c - the state machine's invariants. See runtime_check.h.
 */
#include "core/runtime_check.h"

#include <stdio.h>
#include <stdlib.h>

const char *runtime_invariant_name(int inv)
{
    if (inv >= ROB_INV_SUB_RANGE)
        return rob_invariant_name(inv);
    switch ((rt_invariant)inv) {
    case RT_INV_OK: return "ok";
    case RT_INV_STATE_RANGE: return "state out of range (or INITIALIZATION after open)";
    case RT_INV_CLOSED_NOT_EXIT: return "closed, but not in EXIT";
    case RT_INV_ENDING_OUTSIDE_RUNNING: return "stop or exit requested outside RUNNING";
    case RT_INV_TASKS_OUTSIDE_RUNNING: return "a task loop runs (or TCL-ROB not OFF) outside RUNNING";
    case RT_INV_RUNNING_WITHOUT_ROB: return "RUNNING without TCL-ROB running (or TCL-ROB OFF)";
    case RT_INV_BRAKES_IN_CONFIG: return "a brake released in CONFIGURATION";
    case RT_INV_EMERGENCY: return "emergency flag inconsistent with the state or the brakes";
    case RT_INV_OWNER_IN_CONFIG: return "an owner in CONFIGURATION";
    case RT_INV_FAULT_REASON: return "a fault reason kept without a latched fault";
    case RT_INV_FATAL_NOT_EXIT: return "an unrecoverable fault latched outside EXIT";
    case RT_INV__END: break;
    }
    return "?";
}

static int any_brake_released(const modicas_runtime *rt)
{
    for (int i = 0; i < 6; i++)
        if (rt->brake_release[i])
            return 1;
    return 0;
}

int runtime_check_state(const modicas_runtime *rt)
{
    const int st = (int)rt->state; /* a corrupted value need not be a sys_state */
    if (st != SYS_CONFIG && st != SYS_WAIT && st != SYS_RUNNING && st != SYS_EXIT)
        return RT_INV_STATE_RANGE;
    if (rt->closed && st != SYS_EXIT)
        return RT_INV_CLOSED_NOT_EXIT;
    /* EXIT may be entered from anywhere at once (a fatal fault), so the
     * rules of the other states do not bind it. */
    if (st == SYS_EXIT)
        return tcl_rob_check(&rt->rob);
    if ((rt->stop_requested || rt->exit_requested) && st != SYS_RUNNING)
        return RT_INV_ENDING_OUTSIDE_RUNNING;
    if (st == SYS_RUNNING) {
        if (!rt->task[TASK_TCL_ROB].running || rt->rob.sub == ROB_OFF)
            return RT_INV_RUNNING_WITHOUT_ROB;
        if (rt->emergency)
            return RT_INV_EMERGENCY;
    } else {
        for (int i = 0; i < TASK__COUNT; i++)
            if (rt->task[i].running)
                return RT_INV_TASKS_OUTSIDE_RUNNING;
        if (rt->rob.sub != ROB_OFF)
            return RT_INV_TASKS_OUTSIDE_RUNNING;
    }
    if (st == SYS_CONFIG) {
        if (any_brake_released(rt))
            return RT_INV_BRAKES_IN_CONFIG;
        if (rt->emergency)
            return RT_INV_EMERGENCY;
        if (rt->owner)
            return RT_INV_OWNER_IN_CONFIG;
    }
    if (st == SYS_WAIT && (rt->emergency != 0) != (any_brake_released(rt) != 0))
        return RT_INV_EMERGENCY;
    if (!rt->faults && rt->fault_reason[0])
        return RT_INV_FAULT_REASON;
    if (rt->faults & FAULT_FATAL)
        return RT_INV_FATAL_NOT_EXIT;
    return tcl_rob_check(&rt->rob);
}

void runtime_assert_state(const modicas_runtime *rt, const char *where)
{
    int inv = runtime_check_state(rt);
    if (inv == RT_INV_OK)
        return;
    /* A bug: report and stop here, where the state went wrong. */
    fprintf(stderr, "modicas: state invariant violated (%s): %s [%d]\n", where ? where : "?",
            runtime_invariant_name(inv), inv);
    abort();
}

int runtime_state_checks_enabled(void)
{
    return MODICAS_STATE_CHECKS;
}
