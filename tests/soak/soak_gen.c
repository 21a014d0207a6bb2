/*
 * soak_gen.c - see soak_gen.h.
 */
#include "soak_gen.h"

#include <math.h>
#include <string.h>

#include "comm/cpm_packet.h"
#include "comm/cpm_wire.h"
#include "kin/kin_math.h"
#include "kin/kin_quat.h"
#include "kin/pa10_kin.h"
#include "vf/vf_spec.h"

#define DEG (M_PI / 180.0)
#define MAL_SEQ_BASE 0x40000000u

/* ---- the random stream (splitmix64: small, fast, the same on every machine) ---- */

static uint64_t rnext(soak_gen *g)
{
    uint64_t z = (g->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double runif(soak_gen *g, double a, double b)
{
    return a + (b - a) * (double)(rnext(g) >> 11) * 0x1.0p-53;
}

static int rint_below(soak_gen *g, int n)
{
    return (int)(rnext(g) % (uint64_t)n);
}

static int rchance(soak_gen *g, double p)
{
    return runif(g, 0.0, 1.0) < p;
}

/* A random unit vector (rejection in the unit ball). */
static void rdir(soak_gen *g, double v[3])
{
    for (;;) {
        double x = runif(g, -1, 1), y = runif(g, -1, 1), z = runif(g, -1, 1);
        double n = sqrt(x * x + y * y + z * z);
        if (n > 0.1 && n <= 1.0) {
            v[0] = x / n;
            v[1] = y / n;
            v[2] = z / n;
            return;
        }
    }
}

/* A unit vector perpendicular to u (unit). */
static void perp(soak_gen *g, const double u[3], double out[3])
{
    for (;;) {
        double r[3];
        rdir(g, r);
        double d = r[0] * u[0] + r[1] * u[1] + r[2] * u[2];
        double p[3] = { r[0] - d * u[0], r[1] - d * u[1], r[2] - d * u[2] };
        double n = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        if (n > 0.2) {
            for (int i = 0; i < 3; i++)
                out[i] = p[i] / n;
            return;
        }
    }
}

const char *gen_act_name(int a)
{
    static const char *const n[] = { "none", "ptp", "lin", "jvel", "cvel", "gvf", "end" };
    return (a >= 0 && a <= ACT_END) ? n[a] : "?";
}

void gen_init(soak_gen *g, const soak_gen_config *cfg, modicas_runtime *rt, cpm *parser,
              soak_ledger *L)
{
    memset(g, 0, sizeof(*g));
    g->cfg = *cfg;
    g->rt = rt;
    g->parser = parser;
    g->L = L;
    g->rng = cfg->seed ^ 0x5EED5EED5EEDull;
    g->seq = 0;
    g->mal_seq = MAL_SEQ_BASE;
    g->fix = -1;
    g->last_start = g->last_reset = g->last_unlock = -1e9;
    memcpy(g->tcp, rt->cfg.tcp, sizeof(g->tcp));
    g->tool_mass = rt->cfg.tool_mass;
    memcpy(g->tool_com, rt->cfg.tool_com, sizeof(g->tool_com));
}

static double now(const soak_gen *g)
{
    return g->rt->t;
}

/* ---- sending ---------------------------------------------------------------------- */

/* Encodes c, passes it through the network path as `host`, books it. */
static cmd_error send_as(soak_gen *g, command *c, int wait, int fix, uint32_t host,
                         uint32_t *seq_out)
{
    uint8_t buf[PROTO_PACKET_MAX];
    int n = cpm_encode_command(c, buf, sizeof(buf));
    uint32_t seq = ++g->seq;
    if (seq_out)
        *seq_out = seq;
    ack fail;
    memset(&fail, 0, sizeof(fail));
    cmd_error rc;
    if (n < 0) {
        /* a bug of the soak itself: say so through the ledger as a refusal */
        rc = ERR_DECODE;
    } else {
        rc = cpm_handle_packet(g->parser, buf, (size_t)n, host, seq, wait ? PROTO_FLAG_WAIT : 0,
                               &fail, NULL);
    }
    ledger_sent(g->L, c, seq, wait, rc, &fail, fix, g->rt->tick);
    return rc;
}

static cmd_error send_cmd(soak_gen *g, command *c, int wait, uint32_t *seq_out)
{
    return send_as(g, c, wait, -1, g->cfg.host, seq_out);
}

static void cmd_zero(command *c, cmd_kind k)
{
    memset(c, 0, sizeof(*c));
    c->kind = k;
    if (k == CMD_INIT || k == CMD_START) {
        for (int i = 0; i < 6; i++)
            c->u.config.tcp[i] = NAN;
        c->u.config.tool_mass = NAN;
        for (int i = 0; i < 3; i++)
            c->u.config.tool_com[i] = NAN;
    }
}

static cmd_error send_simple(soak_gen *g, cmd_kind k)
{
    command c;
    cmd_zero(&c, k);
    return send_cmd(g, &c, 0, NULL);
}

static void send_unlock(soak_gen *g)
{
    command c;
    cmd_zero(&c, CMD_UNLOCK);
    for (int i = 0; i < 6; i++)
        c.u.unlock.release[i] = 1;
    send_cmd(g, &c, 0, NULL);
}

/* SET hand: mode 1 with a wrench and the switches, or off. */
static void send_hand(soak_gen *g, const double w[6], int switches)
{
    command c;
    cmd_zero(&c, CMD_SET);
    c.instance = VAR_HAND;
    c.u.set.var = VAR_HAND;
    c.u.set.v[0] = w ? 1.0 : 0.0;
    for (int i = 0; i < 6; i++)
        c.u.set.v[1 + i] = w ? w[i] : 0.0;
    c.u.set.v[7] = switches;
    send_cmd(g, &c, 0, NULL);
    g->hand_on = w != NULL;
}

/* ---- targets -------------------------------------------------------------------------- */

/* Joint target inside the limits (q_margin plus 3 deg inside the braking
 * points), the TCP above the workspace floor and the wrist off the floor. */
static void random_q(soak_gen *g, double q[6], int central)
{
    const ctl_params *p = &g->parser->p;
    runtime_snapshot s;
    runtime_snapshot_read(g->rt, &s);
    static const double home[6] = { 0, 30 * DEG, 90 * DEG, 0, 60 * DEG, 0 };
    static const double span[6] = { 60 * DEG, 20 * DEG, 25 * DEG, 60 * DEG, 30 * DEG, 90 * DEG };
    for (int tries = 0; tries < 50; tries++) {
        for (int i = 0; i < 6; i++) {
            double lo = p->q_min[i] + p->q_margin + 3 * DEG, hi = p->q_max[i] - p->q_margin - 3 * DEG;
            if (central) {
                lo = fmax(lo, home[i] - span[i]);
                hi = fmin(hi, home[i] + span[i]);
            } else {
                /* within 60 deg of where the joint is: moves of a few seconds */
                lo = fmax(lo, s.q[i] - 60 * DEG);
                hi = fmin(hi, s.q[i] + 60 * DEG);
            }
            q[i] = runif(g, lo, hi);
        }
        pa10_fk fk;
        if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK)
            continue;
        if (fk.base_T_tcp.p.v[2] > p->ws_floor_z + 0.15 && fk.p_wr.v[2] > 0.15)
            return;
    }
    memcpy(q, home, sizeof(home));
}

static void start_ptp(soak_gen *g, int central)
{
    command c;
    cmd_zero(&c, CMD_PTP);
    random_q(g, c.u.ptp.q, central);
    if (!central && rchance(g, 0.3)) {
        const ctl_params *p = &g->parser->p;
        c.u.ptp.has_profile = 1;
        for (int i = 0; i < 6; i++) {
            c.u.ptp.vmax[i] = p->ptp_vmax[i] * runif(g, 0.5, 1.0);
            c.u.ptp.amax[i] = p->ptp_amax[i] * runif(g, 0.5, 1.0);
        }
    }
    g->act = ACT_PTP;
    g->act_done = 0;
    g->act_deadline = now(g) + 60.0;
    if (send_cmd(g, &c, 1, &g->act_seq) != ERR_NONE)
        g->act_done = 1;
}

static void start_lin(soak_gen *g)
{
    runtime_snapshot s;
    runtime_snapshot_read(g->rt, &s);
    command c;
    cmd_zero(&c, CMD_LIN);
    double d[3];
    rdir(g, d);
    double len = runif(g, 0.02, 0.15);
    for (int i = 0; i < 3; i++)
        c.u.lin.p[i] = s.tcp_p[i] + len * d[i];
    kin_vec3 ax;
    rdir(g, ax.v);
    kin_mat3 dR, R, R0;
    kin_rot_axis_angle(&ax, runif(g, 0.0, 20 * DEG), &dR);
    memcpy(R0.m, s.tcp_R, sizeof(R0.m));
    kin_m3_mul(&dR, &R0, &R);
    memcpy(c.u.lin.R, R.m, sizeof(c.u.lin.R));
    c.instance = rchance(g, 0.3) ? 1 : 0; /* LIN_RPY or LIN_R */
    g->act = ACT_LIN;
    g->act_done = 0;
    g->act_deadline = now(g) + 60.0;
    if (send_cmd(g, &c, 1, &g->act_seq) != ERR_NONE)
        g->act_done = 1;
}

static void burst_setpoint(soak_gen *g)
{
    command c;
    if (g->act == ACT_JVEL) {
        cmd_zero(&c, CMD_JVEL);
        memcpy(c.u.jvel.qd, g->burst_v, sizeof(c.u.jvel.qd));
    } else {
        cmd_zero(&c, CMD_CVEL);
        memcpy(c.u.cvel.twist, g->burst_v, sizeof(c.u.cvel.twist));
        c.u.cvel.frame = (uint8_t)g->burst_frame;
    }
    send_cmd(g, &c, 0, NULL);
}

static void start_burst(soak_gen *g, soak_act a)
{
    const ctl_params *p = &g->parser->p;
    g->act = a;
    g->act_seq = 0;
    g->act_end = now(g) + runif(g, 0.2, 1.5);
    g->burst_abort = rchance(g, 0.4);
    if (a == ACT_JVEL) {
        for (int i = 0; i < 6; i++)
            g->burst_v[i] = runif(g, -0.5, 0.5) * p->qd_max[i];
    } else {
        double v[3], w[3];
        rdir(g, v);
        rdir(g, w);
        double sv = runif(g, 0.0, 0.08), sw = runif(g, 0.0, 0.3);
        for (int i = 0; i < 3; i++) {
            g->burst_v[i] = sv * v[i];
            g->burst_v[3 + i] = sw * w[i];
        }
        g->burst_frame = rint_below(g, 2);
    }
    burst_setpoint(g);
    g->t_next = now(g) + runif(g, 0.02, 0.08);
}

/* ---- GVF sessions ------------------------------------------------------------------------ */

static void start_gvf(soak_gen *g)
{
    runtime_snapshot s;
    runtime_snapshot_read(g->rt, &s);
    kin_pose T;
    memcpy(T.p.v, s.tcp_p, sizeof(T.p.v));
    memcpy(T.R.m, s.tcp_R, sizeof(T.R.m));
    vf_spec v;
    double l[3], l2[3];
    rdir(g, l);
    perp(g, l, l2);
    int k = rint_below(g, FIX__COUNT);
    switch (k) {
    case FIX_TARGET: vf_spec_target(&v, &T); break;
    case FIX_AXIS: {
        double r = runif(g, 0.02, 0.08);
        vf_spec_axis(&v, &T, l, r, 0.2 * r);
        break;
    }
    case FIX_PLANE_CIRCLE: {
        double r = runif(g, 0.02, 0.08);
        vf_spec_plane_circle(&v, &T, l, l2, r, 0.2 * r);
        break;
    }
    case FIX_PLANE_SQUARE: {
        double r1 = runif(g, 0.02, 0.06), r2 = runif(g, 0.02, 0.06);
        vf_spec_plane_square(&v, &T, l, l2, r1, r2, 0.2 * fmin(r1, r2));
        break;
    }
    case FIX_TUBE: {
        double rv = runif(g, 0.005, 0.02), ru = runif(g, 0.02, 0.08);
        vf_spec_tube(&v, &T, l, rv, 0.3 * rv, ru, 0.2 * ru);
        break;
    }
    case FIX_CONE: vf_spec_cone(&v, &T, l, runif(g, 10, 40) * DEG, 0.003); break;
    case FIX_ROT_AXIS: {
        double r = runif(g, 10, 40) * DEG;
        vf_spec_rot_axis(&v, &T, l, r, 0.2 * r);
        break;
    }
    case FIX_ROT_TWO_AXES: {
        double r = runif(g, 10, 40) * DEG;
        vf_spec_rot_two_axes(&v, &T, l, l2, r, 0.2 * r);
        break;
    }
    default: vf_spec_free(&v); break;
    }
    v.flags |= VF_F_TARGET_AT_TCP;
    command c;
    cmd_zero(&c, CMD_GVF);
    c.u.gvf = v;
    g->act = ACT_GVF;
    g->fix = k;
    memcpy(g->fix_l, l, sizeof(l));
    g->push_left = 1 + rint_below(g, 4);
    g->push_phase = 0;
    g->push_step = 0;
    g->act_seq = 0;
    g->act_deadline = now(g) + 30.0;
    if (send_as(g, &c, 0, k, g->cfg.host, NULL) != ERR_NONE) {
        g->act = ACT_NONE;
        return;
    }
    g->t_next = now(g) + runif(g, 0.1, 0.3);
}

/* The push of one episode: a force of 5-40 N in a random direction (into
 * the apex for the cone, gentler for free guidance), a torque up to
 * 1 N m (0.3-2 N m for the rotational fixtures; 2 N m is the 11 deg/s of
 * docs/fixtures.md's k_torque). */
static void plan_push(soak_gen *g, double f[6])
{
    double d[3], m[3];
    rdir(g, d);
    rdir(g, m);
    double F = runif(g, 5.0, 40.0), M = runif(g, 0.0, 1.0);
    if (g->fix == FIX_CONE) {
        /* toward the apex (+l) and sideways: into the wall and the apex */
        double lat[3];
        perp(g, g->fix_l, lat);
        double s = runif(g, 0.0, 0.6);
        for (int i = 0; i < 3; i++)
            d[i] = g->fix_l[i] + s * lat[i];
        double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int i = 0; i < 3; i++)
            d[i] /= n;
    }
    if (g->fix == FIX_FREE)
        F = runif(g, 3.0, 12.0), M = runif(g, 0.0, 0.3);
    if (g->fix == FIX_ROT_AXIS || g->fix == FIX_ROT_TWO_AXES)
        M = runif(g, 0.3, 2.0);
    for (int i = 0; i < 3; i++) {
        f[i] = F * d[i];
        f[3 + i] = M * m[i];
    }
}

static void gvf_step_session(soak_gen *g)
{
    /* A hand grips (switch closed, no force yet), then pushes up over
     * 0.3 s, holds, eases off over 0.3 s and lets go: what a surgeon does,
     * not a step (docs/fixtures.md's numbers are for such onsets). */
    const int ramp_steps = 15;
    double t = now(g);
    switch (g->push_phase) {
    case 0: /* gap: next push or the end of the session */
        if (g->push_left-- <= 0) {
            if (g->hand_on)
                send_hand(g, NULL, 0);
            if (rchance(g, 0.5))
                send_simple(g, CMD_ABORT);
            g->act = ACT_NONE;
            g->fix = -1;
            g->t_next = t + runif(g, 0.1, 0.4);
            return;
        }
        plan_push(g, g->push_f);
        g->push_phase = 1;
        g->push_step = 0;
        g->push_sw = 1 + rint_below(g, 3);
        {
            static const double grip[6] = { 0 };
            send_hand(g, grip, g->push_sw);
        }
        g->t_next = t + 0.05;
        return;
    case 1: {
        g->push_step++;
        double w[6];
        for (int i = 0; i < 6; i++)
            w[i] = g->push_f[i] * g->push_step / ramp_steps;
        send_hand(g, w, g->push_sw);
        if (g->push_step >= ramp_steps) {
            g->push_phase = 2;
            g->t_next = t + runif(g, 0.2, 1.2);
        } else {
            g->t_next = t + 0.02;
        }
        return;
    }
    case 2:
        g->push_phase = 3;
        g->push_step = ramp_steps;
        /* FALLTHROUGH */
    case 3: {
        g->push_step--;
        if (g->push_step <= 0) {
            send_hand(g, NULL, 0);
            g->push_phase = 0;
            g->t_next = t + runif(g, 0.2, 0.5);
            return;
        }
        double w[6];
        for (int i = 0; i < 6; i++)
            w[i] = g->push_f[i] * g->push_step / ramp_steps;
        send_hand(g, w, g->push_sw);
        g->t_next = t + 0.02;
        return;
    }
    }
}

/* ---- faults -------------------------------------------------------------------------------- */

static void inject_fault(soak_gen *g)
{
    int kind = 1 + rint_below(g, 5);
    int arg = 0;
    uint32_t bits = 0;
    switch (kind) {
    case HAL_INJECT_DRIVE_FAULT: arg = rint_below(g, 6); bits = FAULT_DRIVE; break;
    case HAL_INJECT_READ_ERROR: arg = 1 + rint_below(g, 3); bits = FAULT_HAL_READ; break;
    case HAL_INJECT_FTS_STALE: arg = 10 + rint_below(g, 40); bits = FAULT_FTS | FAULT_TASK; break;
    case HAL_INJECT_FTS_NAN: arg = 0; bits = FAULT_FTS | FAULT_TASK; break;
    case HAL_INJECT_STOP_WRITES: arg = 5 + rint_below(g, 20); bits = FAULT_DRIVE_WATCHDOG; break;
    }
    if (hal_sim_inject(g->rt->hal, (hal_inject_kind)kind, arg) == HAL_OK)
        ledger_injected(g->L, kind, bits, g->rt->tick);
}

/* ---- malformed packets ---------------------------------------------------------------------- */

static const proto_entry *random_command_entry(soak_gen *g, int fixed_only)
{
    int n = proto_entry_count();
    for (;;) {
        const proto_entry *e = proto_entry_at(rint_below(g, n));
        if (e->cls != PC_COMMAND)
            continue;
        if (fixed_only && proto_payload_size(e) < 0)
            continue;
        return e;
    }
}

static size_t wire_bytes(int w)
{
    switch (w) {
    case PW_U8: return 1;
    case PW_U16: return 2;
    case PW_U32: return 4;
    default: return 8;
    }
}

static void put_u32(uint8_t *b, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        b[i] = (uint8_t)(v >> (8 * i));
}

static void put_u16(uint8_t *b, uint16_t v)
{
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
}

/* A byte offset (payload) of a field of the kind wanted: want_f64 (an f64
 * that is not a one-element keep field) or an integer with room above its
 * range. -1 if the entry has none. */
static long pick_field(soak_gen *g, const proto_entry *e, int want_f64, const proto_field **fo)
{
    long offs[PROTO_MAX_FIELDS];
    const proto_field *fs[PROTO_MAX_FIELDS];
    int nc = 0;
    long off = 0;
    for (int i = 0; i < e->nfields; i++) {
        const proto_field *f = &e->fields[i];
        size_t w = wire_bytes(f->wire);
        int ok;
        if (want_f64)
            ok = f->wire == PW_F64 && !((f->flags & PROTO_FL_KEEP) && f->n == 1);
        else
            ok = f->wire != PW_F64 && f->wire != PW_STR && f->wire <= PW_U32 &&
                 f->hi < (f->wire == PW_U8 ? 255.0 : f->wire == PW_U16 ? 65535.0 : 4294967295.0);
        if (ok) {
            offs[nc] = off + (long)(w * (size_t)rint_below(g, f->n));
            fs[nc++] = f;
        }
        off += (long)(w * f->n);
    }
    if (!nc)
        return -1;
    int k = rint_below(g, nc);
    *fo = fs[k];
    return offs[k];
}

static void send_malformed(soak_gen *g)
{
    uint8_t buf[4096];
    size_t len;
    uint32_t host = g->cfg.host;
    uint8_t flags = 0;
    cmd_error expect;
    int kind;
    for (;;) {
        kind = rint_below(g, MAL__COUNT);
        /* a valid packet of a random fixed-size command to start from */
        const proto_entry *e = random_command_entry(g, 1);
        proto_record r;
        proto_example(e, &r);
        int n = proto_encode_record(e, &r, buf, sizeof(buf));
        if (n < PROTO_HEADER_SIZE)
            continue;
        len = (size_t)n;
        size_t pl = len - PROTO_HEADER_SIZE;
        switch (kind) {
        case MAL_SHORT_HEADER:
            len = (size_t)rint_below(g, PROTO_HEADER_SIZE);
            expect = ERR_TRUNCATED;
            break;
        case MAL_SIZE_FIELD: {
            uint32_t bad = (uint32_t)pl;
            while (bad == pl)
                bad = (uint32_t)(rnext(g) & (rchance(g, 0.5) ? 0xFFu : 0xFFFFFFFFu));
            put_u32(buf, bad);
            expect = ERR_SIZE_MISMATCH;
            break;
        }
        case MAL_CUT:
            if (pl == 0)
                continue;
            len -= 1 + (size_t)rint_below(g, (int)pl);
            put_u32(buf, (uint32_t)(len - PROTO_HEADER_SIZE));
            expect = ERR_TRUNCATED;
            break;
        case MAL_PADDED: {
            size_t extra = 1 + (size_t)rint_below(g, 64);
            if (len + extra > PROTO_PACKET_MAX)
                continue;
            for (size_t i = 0; i < extra; i++)
                buf[len + i] = (uint8_t)rnext(g);
            len += extra;
            put_u32(buf, (uint32_t)(len - PROTO_HEADER_SIZE));
            expect = ERR_OVERSIZED;
            break;
        }
        case MAL_HUGE:
            len = PROTO_PACKET_MAX + 1 + (size_t)rint_below(g, (int)(sizeof(buf) - PROTO_PACKET_MAX - 1));
            for (size_t i = PROTO_HEADER_SIZE; i < len; i++)
                buf[i] = (uint8_t)rnext(g);
            put_u32(buf, (uint32_t)(len - PROTO_HEADER_SIZE));
            expect = ERR_OVERSIZED;
            break;
        case MAL_UNKNOWN_ID: {
            uint16_t id;
            do
                id = (uint16_t)rnext(g);
            while (proto_find_id(id) != NULL);
            put_u16(buf + 4, id);
            expect = ERR_UNKNOWN_ID;
            break;
        }
        case MAL_NOT_COMMAND: {
            const proto_entry *o;
            do
                o = proto_entry_at(rint_below(g, proto_entry_count()));
            while (o->cls == PC_COMMAND);
            put_u16(buf + 4, o->id);
            expect = ERR_UNKNOWN_ID;
            break;
        }
        case MAL_NAN: {
            const proto_field *f;
            long off = pick_field(g, e, 1, &f);
            if (off < 0)
                continue;
            static const double bad[3] = { NAN, INFINITY, -INFINITY };
            double v = bad[rint_below(g, 3)];
            memcpy(buf + PROTO_HEADER_SIZE + off, &v, sizeof(v)); /* little-endian host */
            expect = ERR_NOT_FINITE;
            break;
        }
        case MAL_RANGE: {
            const proto_field *f;
            long off = pick_field(g, e, 0, &f);
            if (off < 0)
                continue;
            double top = f->wire == PW_U8 ? 255.0 : f->wire == PW_U16 ? 65535.0 : 4294967295.0;
            uint64_t v = (uint64_t)f->hi + 1 + (uint64_t)(runif(g, 0.0, 1.0) * (top - f->hi - 1));
            uint8_t *p = buf + PROTO_HEADER_SIZE + off;
            for (size_t i = 0; i < wire_bytes(f->wire); i++)
                p[i] = (uint8_t)(v >> (8 * i));
            expect = ERR_OUT_OF_RANGE;
            break;
        }
        case MAL_RANDOM: {
            size_t want = (size_t)rint_below(g, 1400);
            if (want == pl)
                continue;
            len = PROTO_HEADER_SIZE + want;
            for (size_t i = PROTO_HEADER_SIZE; i < len; i++)
                buf[i] = (uint8_t)rnext(g);
            put_u32(buf, (uint32_t)want);
            expect = want < pl ? ERR_TRUNCATED : ERR_OVERSIZED;
            break;
        }
        case MAL_FLAGS:
            flags = (uint8_t)(PROTO_FLAGS_KNOWN + 1 + rint_below(g, 255 - PROTO_FLAGS_KNOWN));
            expect = ERR_OUT_OF_RANGE;
            break;
        default: /* MAL_HOST0 */
            host = 0;
            expect = ERR_BAD_ARGUMENT;
            break;
        }
        break;
    }
    uint32_t seq = g->mal_seq++;
    ack fail;
    cmd_error rc = cpm_handle_packet(g->parser, buf, len, host, seq, flags, &fail, NULL);
    ledger_malformed(g->L, kind, seq, expect, rc);
}

/* ---- the well-formed stream ------------------------------------------------------------------ */

/* Commands a host may send that the target must refuse (or answers): GET,
 * another host, TRK, a command of the wrong state; SET tcp / tool with
 * the host's own values (taken only while the arm holds; a new tool tares
 * HPL-FTS again). */
static void send_odd(soak_gen *g)
{
    command c;
    switch (rint_below(g, 8)) {
    case 6:
        cmd_zero(&c, CMD_SET);
        c.instance = VAR_TCP;
        c.u.set.var = VAR_TCP;
        memcpy(c.u.set.v, g->tcp, sizeof(g->tcp));
        send_cmd(g, &c, 0, NULL);
        return;
    case 7:
        cmd_zero(&c, CMD_SET);
        c.instance = VAR_TOOL;
        c.u.set.var = VAR_TOOL;
        c.u.set.v[0] = g->tool_mass;
        memcpy(c.u.set.v + 1, g->tool_com, sizeof(g->tool_com));
        send_cmd(g, &c, 0, NULL);
        g->t_next = now(g) + 0.3; /* HPL-FTS tares (0.2 s) */
        return;
    case 0:
    case 1: {
        static const cmd_var vars[] = { VAR_JOINTS, VAR_TCP, VAR_STATE, VAR_WRENCH, VAR_TIMING };
        cmd_zero(&c, CMD_GET);
        c.u.get.var = (uint8_t)vars[rint_below(g, 5)];
        c.instance = c.u.get.var;
        send_cmd(g, &c, 0, NULL);
        return;
    }
    case 2: /* another host: NOT_OWNER (GET would be allowed) */
        cmd_zero(&c, rchance(g, 0.5) ? CMD_ABORT : CMD_INIT);
        send_as(g, &c, 0, -1, g->cfg.host + 1, NULL);
        return;
    case 3:
        send_simple(g, CMD_TRK);
        return;
    case 4: /* START while running, RESET while running: WRONG_STATE */
        send_simple(g, rchance(g, 0.5) ? CMD_START : CMD_RESET);
        return;
    default:
        cmd_zero(&c, CMD_SET);
        c.instance = VAR_IK;
        c.u.set.var = VAR_IK;
        c.u.set.v[0] = rint_below(g, 2);
        send_cmd(g, &c, 0, NULL);
        return;
    }
}

static void end_episode(soak_gen *g, double gap)
{
    if (g->hand_on)
        send_hand(g, NULL, 0);
    g->act = ACT_NONE;
    g->act_seq = 0;
    g->intr = 0;
    g->fix = -1;
    g->t_next = now(g) + gap;
}

static void maybe_plan_interrupt(soak_gen *g)
{
    g->intr = 0;
    if (rchance(g, g->cfg.p_fault)) {
        g->intr = 4;
    } else if (rchance(g, 0.15)) {
        g->intr = 1 + rint_below(g, 3);
    }
    g->intr_t = now(g) + runif(g, 0.05, 1.5);
}

static void run_interrupt(soak_gen *g)
{
    int k = g->intr;
    g->intr = 0;
    g->interrupts[k]++;
    switch (k) {
    case 1: send_simple(g, CMD_ABORT); break;
    case 2: send_simple(g, CMD_STOP); break;
    case 3: start_ptp(g, 0); g->episodes[ACT_PTP]++; break;
    case 4: inject_fault(g); break;
    }
}

static void choose_episode(soak_gen *g)
{
    double r = runif(g, 0.0, 1.0);
    soak_act a;
    if (r < 0.22) a = ACT_PTP;
    else if (r < 0.36) a = ACT_LIN;
    else if (r < 0.50) a = ACT_JVEL;
    else if (r < 0.64) a = ACT_CVEL;
    else if (r < 0.90) a = ACT_GVF;
    else if (r < 0.94) {
        send_simple(g, CMD_STOP);
        g->t_next = now(g) + 0.05;
        return;
    } else {
        send_odd(g);
        if (g->t_next <= now(g) + 0.0100001)
            g->t_next = now(g) + runif(g, 0.01, 0.1);
        return;
    }
    g->episodes[a]++;
    switch (a) {
    case ACT_PTP: start_ptp(g, 0); break;
    case ACT_LIN: start_lin(g); break;
    case ACT_JVEL:
    case ACT_CVEL: start_burst(g, a); break;
    default:
        /* guidance where a surgeon works: a PTP to a central pose first */
        start_ptp(g, 1);
        g->act = ACT_PTP;
        g->intr = 0;
        g->fix = -2; /* a GVF session follows the PTP */
        return;
    }
    if (a != ACT_GVF)
        maybe_plan_interrupt(g);
}

void gen_on_ack(soak_gen *g, const ack *a)
{
    if (g->act_seq && a->seq == g->act_seq &&
        (a->kind == ACK_TSK_DONE || a->kind == ACK_CMD_FAIL))
        g->act_done = 1;
}

static void running_step(soak_gen *g, const runtime_snapshot *s)
{
    double t = now(g);
    int ending = t >= g->cfg.duration - 10.0;
    if (g->intr && t >= g->intr_t && g->act != ACT_NONE && g->act != ACT_GVF && !ending)
        run_interrupt(g);
    switch (g->act) {
    case ACT_NONE:
        if (ending) {
            g->act = ACT_END;
            return;
        }
        choose_episode(g);
        return;
    case ACT_PTP:
    case ACT_LIN:
        if (!g->act_done && t >= g->cfg.duration - 4.0) {
            send_simple(g, CMD_ABORT); /* the end is near: its TSK-DONE says aborted */
            g->act_deadline = t;
        }
        if (g->act_done || t > g->act_deadline) {
            if (g->fix == -2 && g->act_done && s->substate != ROB_RAMP && !ending) {
                start_gvf(g);
                return;
            }
            end_episode(g, runif(g, 0.02, 0.4));
        }
        return;
    case ACT_JVEL:
    case ACT_CVEL:
        if (t >= g->act_end || ending) {
            if (g->burst_abort)
                send_simple(g, CMD_ABORT);
            end_episode(g, 0.3); /* the set-point timeout ramps otherwise */
            return;
        }
        /* a random walk of the set point, refreshed inside the timeout */
        for (int i = 0; i < 6; i++)
            g->burst_v[i] *= runif(g, 0.8, 1.1);
        burst_setpoint(g);
        g->t_next = t + runif(g, 0.02, 0.08);
        return;
    case ACT_GVF:
        if (ending || t > g->act_deadline) {
            end_episode(g, 0.2);
            return;
        }
        if (g->push_phase == 2 && rchance(g, g->cfg.p_fault * 0.2)) {
            inject_fault(g); /* a fault while the hand pushes */
            g->interrupts[4]++;
        }
        gvf_step_session(g);
        return;
    case ACT_END:
        return;
    }
}

void gen_poll(soak_gen *g)
{
    if (g->ended)
        return;
    double t = now(g);
    if (g->cfg.p_malformed > 0 && rchance(g, g->cfg.p_malformed))
        send_malformed(g);
    if (t + 1e-9 < g->t_next)
        return;
    runtime_snapshot s;
    runtime_snapshot_read(g->rt, &s);
    g->t_next = t + 0.01;

    if (t >= g->cfg.duration - 1.0) {
        /* the end: EXIT (ramps if running, then the HAL closes) */
        if (g->hand_on)
            send_hand(g, NULL, 0);
        send_simple(g, CMD_EXIT);
        g->ended = 1;
        return;
    }
    switch (s.state) {
    case SYS_CONFIG:
        send_simple(g, CMD_INIT);
        g->t_next = t + 0.02;
        return;
    case SYS_WAIT:
        if (g->act != ACT_NONE && g->act != ACT_END)
            end_episode(g, 0.0);
        if (t >= g->cfg.duration - 10.0)
            return;
        if (s.faults) {
            if (t - g->last_reset > 0.3) {
                send_simple(g, CMD_RESET);
                g->last_reset = t;
            }
            g->t_next = t + 0.05;
        } else if (t - g->last_start > 0.1) {
            if (rchance(g, 0.1))
                send_simple(g, CMD_INIT); /* INIT again in WAIT: reconfigure */
            send_simple(g, CMD_START);
            g->last_start = t;
            g->t_next = t + 0.05;
        }
        return;
    case SYS_RUNNING:
        if (s.faults)
            return; /* ramping to WAIT */
        if (s.brakes_released != 0x3F) {
            if (t - g->last_unlock > 0.05) {
                send_unlock(g);
                g->last_unlock = t;
                /* let HPL-FTS tare (0.2 s) before the next episode */
                g->t_next = t + 0.3;
            }
            return;
        }
        running_step(g, &s);
        return;
    default:
        return;
    }
}
