/*
 * can_pdo.c - the profile's frame codecs and wire units; see can_pdo.h.
 */
#include "can_pdo.h"

#include <math.h>
#include <string.h>

#include "can_profile.h"

uint8_t can_fd_len_round(unsigned n)
{
    static const uint8_t steps[] = { 12, 16, 20, 24, 32, 48, 64 };
    if (n <= 8)
        return (uint8_t)n;
    for (unsigned i = 0; i < sizeof(steps); i++)
        if (n <= steps[i])
            return steps[i];
    return 0;
}

void canp_pack_drive_rx(const canp_drive_rx *rx, uint8_t out[8])
{
    can_put_u16(out, rx->controlword);
    can_put_u32(out + 2, (uint32_t)rx->target_velocity);
    out[6] = rx->pa10;
    out[7] = rx->counter;
}

int canp_unpack_drive_rx(const uint8_t *in, unsigned len, canp_drive_rx *rx)
{
    memset(rx, 0, sizeof(*rx));
    if (len < CANP_DRIVE_PDO_LEN)
        return -1;
    rx->controlword = can_get_u16(in);
    rx->target_velocity = (int32_t)can_get_u32(in + 2);
    rx->pa10 = in[6];
    rx->counter = in[7];
    return 0;
}

void canp_pack_drive_tx(const canp_drive_tx *tx, uint8_t out[8])
{
    can_put_u16(out, tx->statusword);
    can_put_u32(out + 2, (uint32_t)tx->position);
    can_put_u16(out + 6, (uint16_t)tx->velocity);
}

int canp_unpack_drive_tx(const uint8_t *in, unsigned len, canp_drive_tx *tx)
{
    memset(tx, 0, sizeof(*tx));
    if (len < CANP_DRIVE_PDO_LEN)
        return -1;
    tx->statusword = can_get_u16(in);
    tx->position = (int32_t)can_get_u32(in + 2);
    tx->velocity = (int16_t)can_get_u16(in + 6);
    return 0;
}

void canp_pack_fts_tpdo1(const canp_fts_tx *s, uint8_t out[8])
{
    for (int i = 0; i < 3; i++)
        can_put_u16(out + 2 * i, (uint16_t)s->raw[i]);
    out[6] = s->status;
    out[7] = s->sample;
}

void canp_pack_fts_tpdo2(const canp_fts_tx *s, uint8_t out[8])
{
    for (int i = 0; i < 3; i++)
        can_put_u16(out + 2 * i, (uint16_t)s->raw[3 + i]);
    out[6] = s->switches;
    out[7] = s->sample;
}

int canp_unpack_fts_tpdo1(const uint8_t *in, unsigned len, canp_fts_tx *s)
{
    if (len < 8)
        return -1;
    for (int i = 0; i < 3; i++)
        s->raw[i] = (int16_t)can_get_u16(in + 2 * i);
    s->status = in[6];
    s->sample = in[7];
    return 0;
}

int canp_unpack_fts_tpdo2(const uint8_t *in, unsigned len, canp_fts_tx *s)
{
    if (len < 8)
        return -1;
    for (int i = 0; i < 3; i++)
        s->raw[3 + i] = (int16_t)can_get_u16(in + 2 * i);
    s->switches = in[6];
    s->sample = in[7];
    return 0;
}

void canp_pack_fts_fd(const canp_fts_tx *s, uint8_t out[16])
{
    for (int i = 0; i < 6; i++)
        can_put_u16(out + 2 * i, (uint16_t)s->raw[i]);
    out[12] = s->status;
    out[13] = s->switches;
    out[14] = s->sample;
    out[15] = 0;
}

int canp_unpack_fts_fd(const uint8_t *in, unsigned len, canp_fts_tx *s)
{
    memset(s, 0, sizeof(*s));
    if (len < CANP_FTS_FD_LEN)
        return -1;
    for (int i = 0; i < 6; i++)
        s->raw[i] = (int16_t)can_get_u16(in + 2 * i);
    s->status = in[12];
    s->switches = in[13];
    s->sample = in[14];
    return 0;
}

void canp_sync_msg(uint8_t counter, int fd, can_msg *m)
{
    memset(m, 0, sizeof(*m));
    m->id = CANP_COB_SYNC;
    m->len = 1;
    m->data[0] = counter;
    if (fd)
        m->flags = CAN_MSG_FD | CAN_MSG_BRS;
}

void canp_nmt_msg(uint8_t cmd, uint8_t node, can_msg *m)
{
    memset(m, 0, sizeof(*m));
    m->id = CANP_COB_NMT;
    m->len = 2;
    m->data[0] = cmd;
    m->data[1] = node;
}

void canp_heartbeat_msg(uint8_t node, uint8_t state, can_msg *m)
{
    memset(m, 0, sizeof(*m));
    m->id = CANP_COB_HEARTBEAT + node;
    m->len = 1;
    m->data[0] = state;
}

void canp_emcy_msg(uint8_t node, uint16_t code, uint8_t err_reg, uint8_t detail, can_msg *m)
{
    memset(m, 0, sizeof(*m));
    m->id = CANP_COB_EMCY + node;
    m->len = 8;
    can_put_u16(m->data, code);
    m->data[2] = err_reg;
    m->data[3] = detail;
}

int canp_parse_emcy(const can_msg *m, uint16_t *code, uint8_t *err_reg, uint8_t *detail)
{
    *code = 0;
    *err_reg = 0;
    *detail = 0;
    if (m->len < 3 || (m->flags & CAN_MSG_ERR))
        return -1;
    *code = can_get_u16(m->data);
    *err_reg = m->data[2];
    *detail = m->len > 3 ? m->data[3] : 0;
    return 0;
}

uint8_t canp_sync_next(uint8_t c)
{
    return (uint8_t)(c >= CANP_SYNC_OVERFLOW ? 1 : c + 1);
}

static int32_t sat_i32(double x)
{
    if (!isfinite(x))
        return isnan(x) ? 0 : (x > 0 ? INT32_MAX : INT32_MIN);
    double r = nearbyint(x);
    if (r >= 2147483647.0)
        return INT32_MAX;
    if (r <= -2147483648.0)
        return INT32_MIN;
    return (int32_t)r;
}

static int16_t sat_i16(double x, int *sat)
{
    if (isnan(x))
        return 0;
    double r = nearbyint(x);
    if (r > 32767.0) {
        if (sat) *sat = 1;
        return INT16_MAX;
    }
    if (r < -32768.0) {
        if (sat) *sat = 1;
        return INT16_MIN;
    }
    return (int16_t)r;
}

int32_t canp_rad_to_pos(double rad) { return sat_i32(rad / CANP_POS_UNIT); }
double canp_pos_to_rad(int32_t pos) { return (double)pos * CANP_POS_UNIT; }
int32_t canp_rads_to_vel(double rad_s) { return sat_i32(rad_s / CANP_VEL_UNIT); }
double canp_vel_to_rads(int32_t vel) { return (double)vel * CANP_VEL_UNIT; }
int16_t canp_rads_to_vel16(double rad_s) { return sat_i16(rad_s / CANP_VEL_SHORT_UNIT, NULL); }
double canp_vel16_to_rads(int16_t v) { return (double)v * CANP_VEL_SHORT_UNIT; }

int16_t canp_raw_to_counts(double raw, double scale, int *sat)
{
    if (!(scale > 0.0) || !isfinite(raw)) {
        if (sat && !isnan(raw) && !(scale > 0.0))
            *sat = 1;
        return 0;
    }
    return sat_i16(raw / scale, sat);
}

void canp_pack_maxis_rx(const canp_drive_rx rx[6], uint8_t out[32])
{
    uint8_t cmd = (uint8_t)(rx[0].pa10 & CANP_PA10_SERVO_ON);
    for (int k = 0; k < 6; k++) {
        int32_t v = rx[k].target_velocity;
        if (v > CANP_I24_MAX)
            v = CANP_I24_MAX;
        if (v < -CANP_I24_MAX)
            v = -CANP_I24_MAX;
        uint32_t u = (uint32_t)v;
        can_put_u16(out + 5 * k, rx[k].controlword);
        out[5 * k + 2] = (uint8_t)u;
        out[5 * k + 3] = (uint8_t)(u >> 8);
        out[5 * k + 4] = (uint8_t)(u >> 16);
        if (rx[k].pa10 & CANP_PA10_BRAKE_RELEASE)
            cmd |= (uint8_t)CANP_MAXIS_BRAKE(k);
    }
    out[30] = cmd;
    out[31] = rx[0].counter;
}

int canp_unpack_maxis_rx(const uint8_t *in, unsigned len, canp_drive_rx rx[6])
{
    memset(rx, 0, 6 * sizeof(*rx));
    if (len < CANP_MAXIS_RPDO_LEN)
        return -1;
    for (int k = 0; k < 6; k++) {
        uint32_t u = (uint32_t)in[5 * k + 2] | (uint32_t)in[5 * k + 3] << 8 |
                     (uint32_t)in[5 * k + 4] << 16;
        rx[k].controlword = can_get_u16(in + 5 * k);
        rx[k].target_velocity = (u & 0x800000u) ? (int32_t)(u | 0xFF000000u) : (int32_t)u;
        rx[k].pa10 = (uint8_t)((in[30] & CANP_PA10_SERVO_ON) |
                               ((in[30] & CANP_MAXIS_BRAKE(k)) ? CANP_PA10_BRAKE_RELEASE : 0));
        rx[k].counter = in[31];
    }
    return 0;
}
