/*
 * can_cia402.c - the CiA 402 power drive state machine; see can_cia402.h.
 */
#include "can_cia402.h"

#include "can_profile.h"

const char *cia402_state_name(cia402_state s)
{
    static const char *const names[CIA402__COUNT] = {
        "not ready to switch on", "switch on disabled", "ready to switch on", "switched on",
        "operation enabled", "quick stop active", "fault reaction active", "fault",
    };
    return (s >= 0 && s < CIA402__COUNT) ? names[s] : "?";
}

cia402_cmd cia402_decode(uint16_t cw, uint16_t prev_cw)
{
    if (cw & CANP_CW_FAULT_RESET)
        return (prev_cw & CANP_CW_FAULT_RESET) ? CIA402_CMD_NONE : CIA402_CMD_FAULT_RESET;
    /* bits 3..0 (enable operation, quick stop, enable voltage, switch on) */
    if (!(cw & CANP_CW_ENABLE_VOLTAGE))
        return CIA402_CMD_DISABLE_VOLTAGE;                 /* x x 0 x */
    if (!(cw & CANP_CW_QUICK_STOP))
        return CIA402_CMD_QUICK_STOP;                      /* x 0 1 x */
    if (!(cw & CANP_CW_SWITCH_ON))
        return CIA402_CMD_SHUTDOWN;                        /* x 1 1 0 */
    if (!(cw & CANP_CW_ENABLE_OPERATION))
        return CIA402_CMD_SWITCH_ON;                       /* 0 1 1 1 */
    return CIA402_CMD_ENABLE_OPERATION;                    /* 1 1 1 1 */
}

cia402_state cia402_step(cia402_state s, cia402_cmd cmd)
{
    switch (s) {
    case CIA402_NOT_READY:
        return CIA402_SWITCH_ON_DISABLED;                  /* 1 */
    case CIA402_SWITCH_ON_DISABLED:
        return cmd == CIA402_CMD_SHUTDOWN ? CIA402_READY_TO_SWITCH_ON : s; /* 2 */
    case CIA402_READY_TO_SWITCH_ON:
        switch (cmd) {
        case CIA402_CMD_SWITCH_ON: return CIA402_SWITCHED_ON;          /* 3 */
        case CIA402_CMD_ENABLE_OPERATION: return CIA402_SWITCHED_ON;   /* 3, then 4 next cycle */
        case CIA402_CMD_DISABLE_VOLTAGE:
        case CIA402_CMD_QUICK_STOP: return CIA402_SWITCH_ON_DISABLED;  /* 7 */
        default: return s;
        }
    case CIA402_SWITCHED_ON:
        switch (cmd) {
        case CIA402_CMD_ENABLE_OPERATION: return CIA402_OPERATION_ENABLED; /* 4 */
        case CIA402_CMD_SHUTDOWN: return CIA402_READY_TO_SWITCH_ON;        /* 6 */
        case CIA402_CMD_DISABLE_VOLTAGE:
        case CIA402_CMD_QUICK_STOP: return CIA402_SWITCH_ON_DISABLED;      /* 10 */
        default: return s;
        }
    case CIA402_OPERATION_ENABLED:
        switch (cmd) {
        case CIA402_CMD_SWITCH_ON: return CIA402_SWITCHED_ON;              /* 5 */
        case CIA402_CMD_SHUTDOWN: return CIA402_READY_TO_SWITCH_ON;        /* 8 */
        case CIA402_CMD_DISABLE_VOLTAGE: return CIA402_SWITCH_ON_DISABLED; /* 9 */
        case CIA402_CMD_QUICK_STOP: return CIA402_QUICK_STOP_ACTIVE;       /* 11 */
        default: return s;
        }
    case CIA402_QUICK_STOP_ACTIVE:
        return CIA402_SWITCH_ON_DISABLED;                  /* 12: stopped at once */
    case CIA402_FAULT_REACTION_ACTIVE:
        return CIA402_FAULT;                               /* 14 */
    case CIA402_FAULT:
        return cmd == CIA402_CMD_FAULT_RESET ? CIA402_SWITCH_ON_DISABLED : s; /* 15 */
    default:
        return CIA402_NOT_READY;
    }
}

uint16_t cia402_statusword_bits(cia402_state s)
{
    const uint16_t V = CANP_SW_VOLTAGE_ENABLED, Q = CANP_SW_QUICK_STOP;
    switch (s) {
    case CIA402_NOT_READY: return 0x0000;
    case CIA402_SWITCH_ON_DISABLED: return CANP_SW_SWITCH_ON_DISABLED;              /* x1xx 0000 */
    case CIA402_READY_TO_SWITCH_ON: return (uint16_t)(Q | 0x01);                    /* x01x 0001 */
    case CIA402_SWITCHED_ON: return (uint16_t)(Q | V | 0x03);                       /* x01x 0011 */
    case CIA402_OPERATION_ENABLED: return (uint16_t)(Q | V | 0x07);                 /* x01x 0111 */
    case CIA402_QUICK_STOP_ACTIVE: return (uint16_t)(V | 0x07);                     /* x00x 0111 */
    case CIA402_FAULT_REACTION_ACTIVE: return (uint16_t)(V | 0x0F);                 /* x0xx 1111 */
    case CIA402_FAULT: return 0x0008;                                               /* x0xx 1000 */
    default: return 0x0000;
    }
}

cia402_state cia402_from_statusword(uint16_t sw)
{
    uint16_t a = sw & 0x4F, b = sw & 0x6F;
    if (a == 0x00) return CIA402_NOT_READY;
    if (a == 0x40) return CIA402_SWITCH_ON_DISABLED;
    if (b == 0x21) return CIA402_READY_TO_SWITCH_ON;
    if (b == 0x23) return CIA402_SWITCHED_ON;
    if (b == 0x27) return CIA402_OPERATION_ENABLED;
    if (b == 0x07) return CIA402_QUICK_STOP_ACTIVE;
    if (a == 0x0F) return CIA402_FAULT_REACTION_ACTIVE;
    if (a == 0x08) return CIA402_FAULT;
    return CIA402_NOT_READY;
}

uint16_t cia402_next_controlword(cia402_state s, cia402_state target, int fault_reset)
{
    int on = target == CIA402_OPERATION_ENABLED;
    switch (s) {
    case CIA402_FAULT:
        return fault_reset ? CANP_CW_FAULT_RESET : CANP_CW_DISABLE_VOLTAGE;
    case CIA402_NOT_READY:
    case CIA402_FAULT_REACTION_ACTIVE:
    case CIA402_QUICK_STOP_ACTIVE:
        return CANP_CW_DISABLE_VOLTAGE;
    case CIA402_SWITCH_ON_DISABLED:
        return CANP_CW_SHUTDOWN;
    case CIA402_READY_TO_SWITCH_ON:
        return on ? CANP_CW_SWITCH_ON_CMD : CANP_CW_SHUTDOWN;
    case CIA402_SWITCHED_ON:
    case CIA402_OPERATION_ENABLED:
        return on ? CANP_CW_ENABLE_OP_CMD : CANP_CW_SHUTDOWN;
    default:
        return CANP_CW_DISABLE_VOLTAGE;
    }
}
