/*
 * command.c - names and the state/command table of Fig. 4.6 and 4.10.
 */
#include "command.h"

const char *cmd_name(cmd_kind k)
{
    static const char *const names[CMD__COUNT] = {
        "NONE", "ABORT", "CVEL", "EXIT", "GET", "GVF", "INIT", "JVEL", "LIN",
        "PTP", "RESET", "SET", "START", "STOP", "TRK", "UNLOCK",
    };
    return (k >= 0 && k < CMD__COUNT) ? names[k] : "?";
}

const char *sys_state_name(sys_state s)
{
    static const char *const names[SYS__COUNT] = {
        "INITIALIZATION", "CONFIGURATION", "WAIT", "RUNNING", "EXIT",
    };
    return (s >= 0 && s < SYS__COUNT) ? names[s] : "?";
}

const char *cmd_error_name(cmd_error e)
{
    switch (e) {
    case ERR_NONE: return "NONE";
    case ERR_WRONG_STATE: return "WRONG_STATE";
    case ERR_NOT_FINITE: return "NOT_FINITE";
    case ERR_JOINT_LIMIT: return "JOINT_LIMIT";
    case ERR_VEL_LIMIT: return "VEL_LIMIT";
    case ERR_ACC_LIMIT: return "ACC_LIMIT";
    case ERR_WORKSPACE: return "WORKSPACE";
    case ERR_UNREACHABLE: return "UNREACHABLE";
    case ERR_BAD_ARGUMENT: return "BAD_ARGUMENT";
    case ERR_NOT_AVAILABLE: return "NOT_AVAILABLE";
    case ERR_BUSY: return "BUSY";
    case ERR_BRAKES: return "BRAKES";
    case ERR_FAULT_ACTIVE: return "FAULT_ACTIVE";
    case ERR_NOT_OWNER: return "NOT_OWNER";
    case ERR_DECODE: return "DECODE";
    case ERR_HAL: return "HAL";
    case ERR_SUPERSEDED: return "SUPERSEDED";
    case ERR_TRUNCATED: return "TRUNCATED";
    case ERR_OVERSIZED: return "OVERSIZED";
    case ERR_SIZE_MISMATCH: return "SIZE_MISMATCH";
    case ERR_UNKNOWN_ID: return "UNKNOWN_ID";
    case ERR_OUT_OF_RANGE: return "OUT_OF_RANGE";
    }
    return "?";
}

/*
 * Which state takes which command. Columns follow the thesis:
 *  - configuration: only INIT (the host's configuration), GET, and EXIT;
 *  - wait: reconfiguration (SET, INIT again), RESET after an error, the
 *    emergency mode (UNLOCK with the servos off), START, GET, EXIT;
 *  - running: everything but INIT and RESET (a fault leaves running first);
 *  - initialization and exit take nothing.
 */
int cmd_allowed(sys_state s, cmd_kind k)
{
    switch (s) {
    case SYS_CONFIG:
        return k == CMD_INIT || k == CMD_GET || k == CMD_EXIT;
    case SYS_WAIT:
        return k == CMD_INIT || k == CMD_SET || k == CMD_RESET || k == CMD_UNLOCK ||
               k == CMD_START || k == CMD_GET || k == CMD_EXIT;
    case SYS_RUNNING:
        return k == CMD_ABORT || k == CMD_CVEL || k == CMD_EXIT || k == CMD_GET ||
               k == CMD_GVF || k == CMD_JVEL || k == CMD_LIN || k == CMD_PTP ||
               k == CMD_SET || k == CMD_STOP || k == CMD_TRK || k == CMD_UNLOCK;
    case SYS_INIT:
    case SYS_EXIT:
    default:
        return 0;
    }
}
