/*
 * cpm_wire.c - see cpm_wire.h.
 */
#include "comm/cpm_wire.h"

#include <string.h>

#include "control/tcl_rob.h"
#include "kin/kin_quat.h"
#include "vf/vf_spec.h"

/* ---- the firmware's enums agree with the wire's (proto/names.def) ---------------- */

#define PROTO_NAME_CMD(name, value) \
    _Static_assert((int)CMD_##name == (value), "cmd_kind CMD_" #name " differs from the wire");
#define PROTO_NAME_STATE(name, value, text) \
    _Static_assert((int)SYS_##name == (value), "sys_state SYS_" #name " differs from the wire");
#define PROTO_NAME_SUB(name, value) \
    _Static_assert((int)ROB_##name == (value), "rob_substate ROB_" #name " differs from the wire");
#define PROTO_NAME_VAR(name, value, text) \
    _Static_assert((int)VAR_##name == (value), "cmd_var VAR_" #name " differs from the wire");
#define PROTO_NAME_ACK(name, value, text) \
    _Static_assert((int)ACK_##name == (value), "ack_kind ACK_" #name " differs from the wire");
#define PROTO_NAME_ERR(name, value) \
    _Static_assert((int)ERR_##name == (value), "cmd_error ERR_" #name " differs from the wire");
#include "names.def"

/* ... and cover them: the counts are the same, so no firmware value is
 * missing from names.def. */
_Static_assert((int)CMD__COUNT == (int)PROTO_CMD__COUNT, "a command kind is not in names.def");
_Static_assert((int)SYS__COUNT == (int)PROTO_STATE__COUNT, "a system state is not in names.def");
_Static_assert((int)ROB__COUNT == (int)PROTO_SUB__COUNT, "a sub-state is not in names.def");
_Static_assert((int)VAR__COUNT == (int)PROTO_VAR__COUNT, "a variable is not in names.def");
_Static_assert((int)ERR_OUT_OF_RANGE + 1 == (int)PROTO_ERR__COUNT, "an error code is not in names.def");
_Static_assert(CMD_INST_START_CFG == PROTO_INST_START_CFG, "START_CFG instance");
_Static_assert((int)CMD_FRAME_BASE == (int)PROTO_FRAME_BASE && (int)CMD_FRAME_TCP == (int)PROTO_FRAME_TCP, "CVEL frames");
_Static_assert(ACK_MAX_DATA == PROTO_ACK_MAX_DATA, "GET data");
_Static_assert(sizeof(((ack *)0)->reason) == PROTO_REASON_MAX, "reason length");

/* The fixture's enums and bits (vf/vf_spec.h). */
_Static_assert((int)VF_T_FIXED == (int)PROTO_VF_T_FIXED && (int)VF_T_FREE == (int)PROTO_VF_T_FREE &&
               (int)VF_T_LINE == (int)PROTO_VF_T_LINE && (int)VF_T_PLANE == (int)PROTO_VF_T_PLANE &&
               (int)VF_T_TUBE == (int)PROTO_VF_T_TUBE && (int)VF_T_CONE == (int)PROTO_VF_T_CONE &&
               (int)VF_T_SPLINE == (int)PROTO_VF_T_SPLINE && (int)VF_T__COUNT == (int)PROTO_VF_T__COUNT,
               "vf_trans");
_Static_assert((int)VF_R_FIXED == (int)PROTO_VF_R_FIXED && (int)VF_R_FREE == (int)PROTO_VF_R_FREE &&
               (int)VF_R_AXIS == (int)PROTO_VF_R_AXIS && (int)VF_R_TWO_AXES == (int)PROTO_VF_R_TWO_AXES &&
               (int)VF_R__COUNT == (int)PROTO_VF_R__COUNT, "vf_rot");
_Static_assert((int)VF_FRAME_BASE == (int)PROTO_VF_FRAME_BASE && (int)VF_FRAME_TARGET == (int)PROTO_VF_FRAME_TARGET &&
               (int)VF_FRAME_TCP == (int)PROTO_VF_FRAME_TCP && (int)VF_FRAME__COUNT == (int)PROTO_VF_FRAME__COUNT,
               "vf_frame");
_Static_assert((int)VF_COMP_NONE == (int)PROTO_VF_COMP_NONE && (int)VF_COMP_MANUAL == (int)PROTO_VF_COMP_MANUAL &&
               (int)VF_COMP_AUTO == (int)PROTO_VF_COMP_AUTO && (int)VF_COMP__COUNT == (int)PROTO_VF_COMP__COUNT,
               "vf_comp");
_Static_assert((int)VF_IK_AUTO == (int)PROTO_VF_IK_AUTO && (int)VF_IK_DLS == (int)PROTO_VF_IK_DLS &&
               (int)VF_IK_ADJOINT == (int)PROTO_VF_IK_ADJOINT && (int)VF_IK__COUNT == (int)PROTO_VF_IK__COUNT,
               "vf_ik");
_Static_assert((int)VF_SPLINE_MAX_PTS == (int)PROTO_VF_SPLINE_MAX_PTS, "spline points");
_Static_assert((int)VF_F_TARGET_AT_TCP == (int)PROTO_VF_F_TARGET_AT_TCP && (int)VF_F_BOUND_U == (int)PROTO_VF_F_BOUND_U &&
               (int)VF_F_SQUARE == (int)PROTO_VF_F_SQUARE && (int)VF_F_BOUND_UR == (int)PROTO_VF_F_BOUND_UR &&
               (int)VF_F_BOUND_V == (int)PROTO_VF_F_BOUND_V && (int)VF_F_NO_CHORD == (int)PROTO_VF_F_NO_CHORD &&
               (int)VF_F__ALL == (int)PROTO_VF_F__ALL, "vf flags");

/* ---- fixtures -------------------------------------------------------------------- */

#define CP(dst, src, m) memcpy((dst)->m, (src)->m, sizeof((dst)->m))
#define SAME_SIZE(a, b, m) \
    _Static_assert(sizeof(((a *)0)->m) == sizeof(((b *)0)->m), #m " differs in size")

SAME_SIZE(vf_spec, proto_fixture, target_p);
SAME_SIZE(vf_spec, proto_fixture, target_R);
SAME_SIZE(vf_spec, proto_fixture, l);
SAME_SIZE(vf_spec, proto_fixture, a);
SAME_SIZE(vf_spec, proto_fixture, c_u);
SAME_SIZE(vf_spec, proto_fixture, c_v);
SAME_SIZE(vf_spec, proto_fixture, r_u);
SAME_SIZE(vf_spec, proto_fixture, mu_e);
SAME_SIZE(vf_spec, proto_fixture, k_v);
SAME_SIZE(vf_spec, proto_fixture, e_thr);
SAME_SIZE(vf_spec, proto_fixture, pts);

/* Both directions copy member by member (the same names on both sides). */
#define FIXTURE_COPY(d, s)                                                             \
    do {                                                                               \
        (d)->trans = (s)->trans;                                                       \
        (d)->rot = (s)->rot;                                                           \
        (d)->frame = (s)->frame;                                                       \
        (d)->comp = (s)->comp;                                                         \
        (d)->ik = (s)->ik;                                                             \
        (d)->n_exp = (s)->n_exp;                                                       \
        (d)->n_pts = (s)->n_pts;                                                       \
        (d)->flags = (s)->flags;                                                       \
        CP(d, s, target_p); CP(d, s, target_R); CP(d, s, l); CP(d, s, a);              \
        CP(d, s, c_u); CP(d, s, c_v); CP(d, s, r_u);                                   \
        (d)->mu_u = (s)->mu_u; (d)->r_ur = (s)->r_ur; (d)->mu_ur = (s)->mu_ur;         \
        (d)->r_v = (s)->r_v; (d)->mu_v = (s)->mu_v; (d)->cone_phi = (s)->cone_phi;     \
        CP(d, s, mu_e);                                                                \
        (d)->k_d = (s)->k_d;                                                           \
        CP(d, s, k_v); CP(d, s, e_thr); CP(d, s, pts);                                 \
    } while (0)

void cpm_fixture_from_wire(const proto_fixture *w, vf_spec *s)
{
    memset(s, 0, sizeof(*s));
    FIXTURE_COPY(s, w);
}

void cpm_fixture_to_wire(const vf_spec *s, proto_fixture *w)
{
    memset(w, 0, sizeof(*w));
    FIXTURE_COPY(w, s);
}

/* ---- commands ---------------------------------------------------------------------- */

SAME_SIZE(command, proto_command, u.ptp.q);
SAME_SIZE(command, proto_command, u.set.v);
SAME_SIZE(command, proto_command, u.config.tcp);
SAME_SIZE(command, proto_command, u.unlock.release);

void cpm_from_wire(const proto_command *w, command *c)
{
    memset(c, 0, sizeof(*c));
    c->kind = (cmd_kind)w->kind;
    c->instance = w->instance;
    c->seq = w->seq;
    c->host = w->host;
    c->wait = w->wait;
    switch (w->kind) {
    case PROTO_CMD_PTP:
        CP(&c->u.ptp, &w->u.ptp, q);
        CP(&c->u.ptp, &w->u.ptp, vmax);
        CP(&c->u.ptp, &w->u.ptp, amax);
        c->u.ptp.has_profile = w->u.ptp.has_profile;
        break;
    case PROTO_CMD_LIN:
        CP(&c->u.lin, &w->u.lin, p);
        if (w->instance == 1) {
            kin_mat3 R;
            kin_rpy_to_rot(w->u.lin.rpy[0], w->u.lin.rpy[1], w->u.lin.rpy[2], &R);
            memcpy(c->u.lin.R, R.m, sizeof(c->u.lin.R));
        } else {
            CP(&c->u.lin, &w->u.lin, R);
        }
        break;
    case PROTO_CMD_JVEL:
        CP(&c->u.jvel, &w->u.jvel, qd);
        break;
    case PROTO_CMD_CVEL:
        CP(&c->u.cvel, &w->u.cvel, twist);
        c->u.cvel.frame = w->u.cvel.frame;
        break;
    case PROTO_CMD_UNLOCK:
        CP(&c->u.unlock, &w->u.unlock, release);
        break;
    case PROTO_CMD_GET:
        c->u.get.var = w->u.get.var;
        break;
    case PROTO_CMD_SET:
        c->u.set.var = w->u.set.var;
        CP(&c->u.set, &w->u.set, v);
        break;
    case PROTO_CMD_INIT:
    case PROTO_CMD_START:
        c->u.config.loops = w->u.config.loops;
        CP(&c->u.config, &w->u.config, tcp);
        c->u.config.tool_mass = w->u.config.tool_mass;
        CP(&c->u.config, &w->u.config, tool_com);
        break;
    case PROTO_CMD_GVF:
        cpm_fixture_from_wire(&w->u.gvf, &c->u.gvf);
        break;
    default:
        break;
    }
}

void cpm_to_wire(const command *c, proto_command *w)
{
    memset(w, 0, sizeof(*w));
    w->kind = (uint16_t)c->kind;
    w->instance = c->instance;
    w->seq = c->seq;
    w->host = c->host;
    w->wait = c->wait;
    switch (c->kind) {
    case CMD_PTP:
        CP(&w->u.ptp, &c->u.ptp, q);
        CP(&w->u.ptp, &c->u.ptp, vmax);
        CP(&w->u.ptp, &c->u.ptp, amax);
        w->u.ptp.has_profile = c->u.ptp.has_profile;
        break;
    case CMD_LIN:
        CP(&w->u.lin, &c->u.lin, p);
        CP(&w->u.lin, &c->u.lin, R);
        if (c->instance == 1) {
            kin_mat3 R;
            memcpy(R.m, c->u.lin.R, sizeof(R.m));
            kin_rot_to_rpy(&R, &w->u.lin.rpy[0], &w->u.lin.rpy[1], &w->u.lin.rpy[2]);
        }
        break;
    case CMD_JVEL:
        CP(&w->u.jvel, &c->u.jvel, qd);
        break;
    case CMD_CVEL:
        CP(&w->u.cvel, &c->u.cvel, twist);
        w->u.cvel.frame = c->u.cvel.frame;
        break;
    case CMD_UNLOCK:
        CP(&w->u.unlock, &c->u.unlock, release);
        break;
    case CMD_GET:
        w->u.get.var = c->u.get.var;
        break;
    case CMD_SET:
        w->u.set.var = c->u.set.var;
        CP(&w->u.set, &c->u.set, v);
        break;
    case CMD_INIT:
    case CMD_START:
        w->u.config.loops = c->u.config.loops;
        CP(&w->u.config, &c->u.config, tcp);
        w->u.config.tool_mass = c->u.config.tool_mass;
        CP(&w->u.config, &c->u.config, tool_com);
        break;
    case CMD_GVF:
        cpm_fixture_to_wire(&c->u.gvf, &w->u.gvf);
        break;
    default:
        break;
    }
}

/* ---- acknowledgements and telemetry ------------------------------------------------- */

void cpm_ack_to_wire(const ack *a, proto_ack *w)
{
    memset(w, 0, sizeof(*w));
    w->kind = (uint16_t)a->kind;
    w->cmd = (uint32_t)a->cmd;
    w->seq = a->seq;
    w->host = a->host;
    w->code = (uint32_t)a->code;
    w->tick = a->tick;
    w->ndata = a->ndata;
    memcpy(w->data, a->data, sizeof(w->data));
    memcpy(w->reason, a->reason, sizeof(w->reason));
}

void cpm_ack_from_wire(const proto_ack *w, ack *a)
{
    memset(a, 0, sizeof(*a));
    a->kind = (ack_kind)w->kind;
    a->cmd = (cmd_kind)w->cmd;
    a->seq = w->seq;
    a->host = w->host;
    a->code = (cmd_error)w->code;
    a->tick = w->tick;
    a->ndata = w->ndata;
    memcpy(a->data, w->data, sizeof(a->data));
    memcpy(a->reason, w->reason, sizeof(a->reason));
}

#define TEL_FIELDS(X)                                                                   \
    X(tick) X(t) X(state) X(substate) X(servo_on) X(brakes_released) X(faults) X(safety) \
    X(drive_bits) X(last_seq) X(vf_e_pos) X(vf_e_ori) X(gvf_flags) X(gvf_comp) X(switches)  \
    X(nav_seq) X(nav_frame) X(nav_stamp)
#define TEL_ARRAYS(X) X(q) X(qd) X(qd_cmd) X(q_ref) X(tcp_p) X(tcp_q) X(tcp_ref) X(wrench) X(wrench_sensor) \
    X(nav_status) X(robot_p) X(robot_q) X(patient_p) X(patient_q) X(pointer_p) X(pointer_q) X(nav_rms)

#define TEL_SAME(m) SAME_SIZE(telemetry_sample, proto_telemetry, m);
TEL_FIELDS(TEL_SAME)
TEL_ARRAYS(TEL_SAME)

void cpm_tel_to_wire(const telemetry_sample *s, proto_telemetry *w)
{
    memset(w, 0, sizeof(*w));
#define TEL_SET(m) w->m = s->m;
#define TEL_CP(m) CP(w, s, m);
    TEL_FIELDS(TEL_SET)
    TEL_ARRAYS(TEL_CP)
#undef TEL_SET
#undef TEL_CP
}

void cpm_tel_from_wire(const proto_telemetry *w, telemetry_sample *s)
{
    memset(s, 0, sizeof(*s));
#define TEL_SET(m) s->m = w->m;
#define TEL_CP(m) CP(s, w, m);
    TEL_FIELDS(TEL_SET)
    TEL_ARRAYS(TEL_CP)
#undef TEL_SET
#undef TEL_CP
}

/* ---- the codec on firmware types ----------------------------------------------------- */

cmd_error cpm_decode_command(const uint8_t *buf, size_t len, command *cmd, char *why,
                             size_t whylen)
{
    if (!cmd)
        return ERR_BAD_ARGUMENT;
    proto_command w;
    int rc = proto_decode_command(buf, len, &w, why, whylen);
    if (rc != PROTO_ERR_NONE) {
        memset(cmd, 0, sizeof(*cmd));
        return (cmd_error)rc;
    }
    cpm_from_wire(&w, cmd);
    return ERR_NONE;
}

int cpm_encode_command(const command *c, uint8_t *buf, size_t cap)
{
    if (!c)
        return -1;
    proto_command w;
    cpm_to_wire(c, &w);
    return proto_encode_command(&w, buf, cap);
}

const proto_entry *cpm_entry_of_command(const command *c)
{
    if (!c)
        return NULL;
    proto_command w;
    cpm_to_wire(c, &w);
    return proto_entry_of_command(&w);
}

int cpm_encode_ack(const ack *a, uint8_t *buf, size_t cap)
{
    if (!a)
        return -1;
    proto_ack w;
    cpm_ack_to_wire(a, &w);
    return proto_encode_ack(&w, buf, cap);
}

int cpm_encode_telemetry(int loop, const telemetry_sample *s, uint8_t *buf, size_t cap)
{
    if (!s)
        return -1;
    proto_telemetry w;
    cpm_tel_to_wire(s, &w);
    return proto_encode_telemetry(loop, &w, buf, cap);
}

int cpm_decode_ack(const uint8_t *buf, size_t len, ack *a)
{
    if (!a)
        return -1;
    proto_ack w;
    int rc = proto_decode_ack(buf, len, &w);
    cpm_ack_from_wire(&w, a);
    return rc;
}

int cpm_decode_telemetry(const uint8_t *buf, size_t len, int *loop, telemetry_sample *s)
{
    if (!s)
        return -1;
    proto_telemetry w;
    int rc = proto_decode_telemetry(buf, len, loop, &w);
    cpm_tel_from_wire(&w, s);
    return rc;
}
