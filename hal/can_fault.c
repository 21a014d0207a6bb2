/*
 * can_fault.c - classification and text of bus faults; see can_fault.h.
 */
#include "can_fault.h"

#include <stdio.h>
#include <string.h>

#include "can_profile.h"
#include "flagnames.h"

uint32_t can_fault_classify(const can_msg *m)
{
    if (!(m->flags & CAN_MSG_ERR))
        return 0;
    uint32_t ev = 0, cls = m->id;
    if (cls & CANF_ERR_BUSOFF)
        ev |= CAN_BUS_BUS_OFF;
    if (cls & CANF_ERR_RESTARTED)
        ev |= CAN_BUS_RESTARTED;
    if (cls & CANF_ERR_ACK)
        ev |= CAN_BUS_NO_ACK;
    if (cls & (CANF_ERR_PROT | CANF_ERR_TRX | CANF_ERR_BUSERROR | CANF_ERR_LOSTARB |
               CANF_ERR_TX_TIMEOUT))
        ev |= CAN_BUS_ERROR;
    if ((cls & CANF_ERR_CRTL) && m->len >= 2) {
        uint8_t c = m->data[1];
        if (c & (CANF_CRTL_RX_PASSIVE | CANF_CRTL_TX_PASSIVE))
            ev |= CAN_BUS_PASSIVE;
        if (c & (CANF_CRTL_RX_WARNING | CANF_CRTL_TX_WARNING))
            ev |= CAN_BUS_WARNING;
        if (c & CANF_CRTL_ACTIVE)
            ev |= CAN_BUS_ACTIVE;
        if (c & (CANF_CRTL_RX_OVERFLOW | CANF_CRTL_TX_OVERFLOW))
            ev |= CAN_BUS_OVERFLOW;
    }
    return ev;
}

const char *can_bus_events_str(uint32_t ev, char *buf, size_t len)
{
    static const flag_name n[] = {
        { CAN_BUS_BUS_OFF, "bus-off" }, { CAN_BUS_PASSIVE, "error-passive" },
        { CAN_BUS_WARNING, "error-warning" }, { CAN_BUS_ACTIVE, "error-active" },
        { CAN_BUS_RESTARTED, "restarted" }, { CAN_BUS_OVERFLOW, "overflow" },
        { CAN_BUS_NO_ACK, "no-ack" }, { CAN_BUS_ERROR, "bus-error" },
    };
    return flag_names_str(ev, n, sizeof(n) / sizeof(n[0]), buf, len);
}

const char *can_emcy_text(uint16_t code)
{
    switch (code) {
    case CANP_EMCY_NONE: return "error reset";
    case CANP_EMCY_OVERCURRENT: return "continuous over-current";
    case CANP_EMCY_VOLTAGE: return "DC link over-voltage";
    case CANP_EMCY_TEMPERATURE: return "drive over-temperature";
    case CANP_EMCY_ENCODER: return "position sensor fault";
    case CANP_EMCY_COMM: return "communication error";
    case CANP_EMCY_HEARTBEAT: return "heartbeat error";
    case CANP_EMCY_PDO_LENGTH: return "PDO not processed: length error";
    case CANP_EMCY_RPDO_TIMEOUT: return "RPDO timeout: set points missed, drive braked";
    case CANP_EMCY_FOLLOWING: return "following error";
    case CANP_EMCY_BRAKE: return "brake fault";
    default:
        switch (code & 0xF000) {
        case 0x2000: return "current";
        case 0x3000: return "voltage";
        case 0x4000: return "temperature";
        case 0x5000: return "device hardware";
        case 0x6000: return "device software";
        case 0x7000: return "additional modules";
        case 0x8000: return "monitoring";
        case 0x9000: return "external error";
        case 0xF000: return "additional functions";
        default: return "generic error";
        }
    }
}

const char *can_fault_cause_name(can_fault_cause c)
{
    static const char *const names[CANF__COUNT] = {
        "none", "TPDO missing", "TPDO stale", "heartbeat lost", "NMT state", "restarted",
        "EMCY", "drive fault", "drive watchdog", "bus-off", "error-passive", "send failed",
    };
    return (c >= 0 && c < CANF__COUNT) ? names[c] : "?";
}

const char *can_node_name(uint8_t node)
{
    static const char *const drives[CANP_NUM_DRIVES] = { "S1", "S2", "E1", "W1", "W2", "W3" };
    if (node >= 1 && node <= CANP_NUM_DRIVES)
        return drives[node - 1];
    if (node == CANP_NODE_FTS)
        return "FT sensor";
    if (node == 0)
        return "bus";
    return "node";
}

static const char *nmt_state_text(uint16_t s)
{
    switch (s) {
    case CANP_NMT_BOOTUP: return "boot-up";
    case CANP_NMT_STOPPED: return "stopped";
    case CANP_NMT_OPERATIONAL: return "operational";
    case CANP_NMT_PREOPERATIONAL: return "pre-operational";
    default: return "unknown";
    }
}

int can_fault_format(const can_fault_event *e, char *buf, size_t len)
{
    char who[40];
    if (e->axis >= 1 && e->axis <= CANP_NUM_DRIVES)
        snprintf(who, sizeof(who), "axis %s (node %u, axis %u)", can_node_name(e->axis), e->node,
                 e->axis);
    else if (e->node >= 1 && e->node <= CANP_NUM_DRIVES)
        snprintf(who, sizeof(who), "drive %s (node %u)", can_node_name(e->node), e->node);
    else if (e->node == CANP_NODE_FTS)
        snprintf(who, sizeof(who), "FT sensor (node %u)", e->node);
    else if (e->node == 0)
        snprintf(who, sizeof(who), "bus");
    else
        snprintf(who, sizeof(who), "node %u", e->node);
    switch (e->cause) {
    case CANF_TPDO_MISSING:
        return snprintf(buf, len, "%s: no TPDO for %u cycles", who, e->detail);
    case CANF_TPDO_STALE:
        return snprintf(buf, len, "%s: TPDO stale (answers an older SYNC) for %u cycles", who,
                        e->detail);
    case CANF_HEARTBEAT_LOST:
        return snprintf(buf, len, "%s: heartbeat lost (none for %u ms, consumer time %u ms)", who,
                        e->detail, (unsigned)CANP_HB_CONSUMER_MS);
    case CANF_NMT_STATE:
        return snprintf(buf, len, "%s: NMT state %s (0x%02x), expected operational", who,
                        nmt_state_text(e->code), e->code);
    case CANF_BOOTUP:
        return snprintf(buf, len, "%s: restarted (boot-up message)", who);
    case CANF_EMCY:
        return snprintf(buf, len, "%s: EMCY 0x%04x %s", who, e->code, can_emcy_text(e->code));
    case CANF_DRIVE_FAULT:
        return snprintf(buf, len, "%s: statusword reports FAULT (no EMCY seen)", who);
    case CANF_WATCHDOG:
        return snprintf(buf, len, "%s: EMCY 0x%04x %s", who, e->code, can_emcy_text(e->code));
    case CANF_BUS_OFF:
        return snprintf(buf, len, "%s: bus-off (CAN controller stopped)", who);
    case CANF_ERROR_PASSIVE:
        return snprintf(buf, len, "%s: error-passive (error counters >= 128)", who);
    case CANF_TX_FAILED:
        return snprintf(buf, len, "%s: frame could not be sent (errno %u)", who, e->detail);
    default:
        return snprintf(buf, len, "%s: no fault", who);
    }
}
