/*
 * cpm.c - see cpm.h.
 */
#include "cpm.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kin/kin_math.h"

#include "control/cvel.h"
#include "control/jvel.h"
#include "control/lin.h"
#include "control/ptp.h"
#include "vf/gvf.h"
#include "core/runtime.h"

/* SET hand: the simulated hand's plausibility bounds, well above a
 * surgeon's push (thesis 5.9: 5-50 N) and below the sensor's range. */
#define CPM_HAND_MAX_FORCE 200.0  /* [N] */
#define CPM_HAND_MAX_TORQUE 20.0  /* [N m] */
#include "core/runtime_params.h"

void cpm_init(cpm *c, void *runtime)
{
    memset(c, 0, sizeof(*c));
    c->rt = runtime;
    modicas_runtime *rt = runtime;
    c->snap = &rt->snap;
    c->out = &rt->cmd_q;
    runtime_ctl_from_config(&rt->cfg, &rt->kin, rt->dt, &c->p);
}

void cpm_attach(cpm *c, struct snapshot_lock_s *snap, struct spsc_queue_s *out)
{
    c->snap = snap;
    c->out = out;
}

static cmd_error refuse(cpm *c, const command *cmd, ack *fail, cmd_error code, const char *why)
{
    memset(fail, 0, sizeof(*fail));
    fail->kind = ACK_CMD_FAIL;
    fail->cmd = cmd->kind;
    fail->seq = cmd->seq;
    fail->host = cmd->host;
    fail->code = code;
    snprintf(fail->reason, sizeof(fail->reason), "%s", why);
    c->refused++;
    return code;
}

static cmd_error from_ctl(int rc)
{
    switch (rc) {
    case CTL_E_NOT_FINITE: return ERR_NOT_FINITE;
    case CTL_E_JOINT_LIMIT: return ERR_JOINT_LIMIT;
    case CTL_E_VEL_LIMIT: return ERR_VEL_LIMIT;
    case CTL_E_ACC_LIMIT: return ERR_ACC_LIMIT;
    case CTL_E_WORKSPACE: return ERR_WORKSPACE;
    case CTL_E_PATH_LIMIT:
    case CTL_E_UNREACHABLE: return ERR_UNREACHABLE;
    case CTL_E_NOT_ROTATION:
    case CTL_E_INVAL: return ERR_BAD_ARGUMENT;
    default: return ERR_BAD_ARGUMENT;
    }
}

cmd_error cpm_handle(cpm *c, const command *cmd, ack *fail)
{
    modicas_runtime *rt = c->rt;
    runtime_snapshot s;
    snapshot_lock_read(c->snap, &s);
    char why[160];

    if (cmd->kind <= CMD_NONE || cmd->kind >= CMD__COUNT)
        return refuse(c, cmd, fail, ERR_DECODE, "unknown command");
    if (!cmd_allowed(s.state, cmd->kind)) {
        snprintf(why, sizeof(why), "%s is not accepted in state %s", cmd_name(cmd->kind),
                 sys_state_name(s.state));
        return refuse(c, cmd, fail, ERR_WRONG_STATE, why);
    }
    if (s.owner && cmd->host != s.owner && cmd->kind != CMD_GET)
        return refuse(c, cmd, fail, ERR_NOT_OWNER, "another host initialised this target");

    ctl_joint_state js;
    memcpy(js.q, s.q, sizeof(js.q));
    memcpy(js.qd, s.qd, sizeof(js.qd));
    int rc = CTL_OK;
    why[0] = '\0';
    const command *push = cmd; /* what goes to the cycle */
    command lin_out;
    switch (cmd->kind) {
    case CMD_JVEL:
        rc = jvel_check(&c->p, cmd->u.jvel.qd, why, sizeof(why));
        break;
    case CMD_CVEL: {
        cvel_cmd cc;
        memcpy(cc.twist, cmd->u.cvel.twist, sizeof(cc.twist));
        cc.frame = cmd->u.cvel.frame == CMD_FRAME_TCP ? CVEL_FRAME_TCP : CVEL_FRAME_BASE;
        rc = cvel_check(&c->p, &cc, why, sizeof(why));
        break;
    }
    case CMD_PTP: {
        ptp_cmd pc;
        int prof = cmd->u.ptp.has_profile != 0;
        rc = ptp_check(&c->p, cmd->u.ptp.q, prof ? cmd->u.ptp.vmax : NULL,
                       prof ? cmd->u.ptp.amax : NULL, &pc, why, sizeof(why));
        break;
    }
    case CMD_LIN: {
        lin_cmd lc;
        kin_pose target;
        if (!kin_all_finite(cmd->u.lin.p, 3) || !kin_all_finite(cmd->u.lin.R, 9))
            return refuse(c, cmd, fail, ERR_NOT_FINITE, "LIN: target not finite");
        memcpy(target.p.v, cmd->u.lin.p, sizeof(target.p.v));
        memcpy(target.R.m, cmd->u.lin.R, sizeof(target.R.m));
        rc = lin_check(&c->p, &js, &target, &lc, why, sizeof(why));
        if (rc == CTL_OK) { /* the planned time law goes with the command */
            lin_out = *cmd;
            lin_out.u.lin.T = lc.T;
            lin_out.u.lin.n_rate = (uint8_t)lc.n_rate;
            memcpy(lin_out.u.lin.rate, lc.rate, sizeof(lin_out.u.lin.rate));
            push = &lin_out;
        }
        break;
    }
    case CMD_GVF: {
        gvf_params gp;
        gvf_params_default(&gp);
        int detail = 0;
        rc = gvf_check(&c->p, &gp, &cmd->u.gvf, &js, &detail, why, sizeof(why));
        break;
    }
    case CMD_TRK:
        /* no arguments; the cycle checks what tracking needs (registration,
         * HPL-NAV, the patient in view) against its own state (runtime.c) */
        break;
    case CMD_SET:
        if (!kin_all_finite(cmd->u.set.v, 12))
            return refuse(c, cmd, fail, ERR_NOT_FINITE, "SET: value not finite");
        if (cmd->u.set.var == VAR_TCP) {
            for (int i = 0; i < 3; i++)
                if (fabs(cmd->u.set.v[i]) > 1.0)
                    return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET tcp: offset above 1000 mm");
        } else if (cmd->u.set.var == VAR_TOOL) {
            if (cmd->u.set.v[0] < 0.0 || cmd->u.set.v[0] > 20.0)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET tool: mass outside [0, 20] kg");
        } else if (cmd->u.set.var == VAR_HAND) {
            const double *v = cmd->u.set.v;
            if (!(rt->hal->caps & HAL_CAP_SIM))
                return refuse(c, cmd, fail, ERR_NOT_AVAILABLE,
                              "SET hand: only on a simulated plant (this HAL drives real hardware)");
            if (v[0] != 0.0 && v[0] != 1.0)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET hand: mode is 0 (off) or 1 (wrench)");
            if (v[7] < 0.0 || v[7] > 3.0 || v[7] != floor(v[7]))
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET hand: switches is 0..3 (bit 0, bit 1)");
            if (sqrt(v[1] * v[1] + v[2] * v[2] + v[3] * v[3]) > CPM_HAND_MAX_FORCE ||
                sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6]) > CPM_HAND_MAX_TORQUE)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET hand: above 200 N or 20 N m");
        } else if (cmd->u.set.var == VAR_PATIENT) {
            const double *v = cmd->u.set.v;
            if (!rt->hal->api->sim_patient)
                return refuse(c, cmd, fail, ERR_NOT_AVAILABLE,
                              "SET patient: only on a simulated plant with a patient (mujoco)");
            double n3 = sqrt(v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
            if (v[0] != floor(v[0]) || v[0] < HAL_PATIENT_STILL || v[0] > HAL_PATIENT_POSE)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT,
                              "SET patient: op is 0 still, 1 breathe, 2 drift, 3 shift, 4 pose");
            if (v[0] == HAL_PATIENT_BREATHE &&
                (v[1] < 0.0 || v[1] > 0.1 || v[2] < 0.0 || v[2] > 5.0 || (v[1] > 0.0 && v[2] == 0.0)))
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT,
                              "SET patient breathe: amplitude 0..100 mm at 0 < f <= 5 Hz");
            if (v[0] == HAL_PATIENT_DRIFT && n3 > 0.1)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET patient drift: above 100 mm/s");
            if (v[0] == HAL_PATIENT_SHIFT && n3 > 1.0)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET patient shift: above 1000 mm");
            if (v[0] == HAL_PATIENT_POSE && n3 > 3.0)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET patient pose: farther than 3 m");
        } else if (cmd->u.set.var == VAR_POINTER) {
            const double *v = cmd->u.set.v;
            if (!rt->hal->api->sim_set_pointer)
                return refuse(c, cmd, fail, ERR_NOT_AVAILABLE,
                              "SET pointer: only on a simulated plant with a pointer (mujoco)");
            if (sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) > 3.0)
                return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET pointer: farther than 3 m");
        } else if (cmd->u.set.var != VAR_IK) {
            return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "SET: unknown variable");
        }
        break;
    case CMD_GET:
        if (cmd->u.get.var <= VAR_NONE || cmd->u.get.var >= VAR__COUNT ||
            cmd->u.get.var == VAR_TOOL || cmd->u.get.var == VAR_IK || cmd->u.get.var == VAR_HAND ||
            cmd->u.get.var == VAR_PATIENT || cmd->u.get.var == VAR_POINTER)
            return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "GET: unknown variable");
        break;
    case CMD_INIT: {
        const double *tcp = cmd->u.config.tcp;
        if (isfinite(tcp[0]) || isfinite(tcp[3])) {
            if (!kin_all_finite(tcp, 6))
                return refuse(c, cmd, fail, ERR_NOT_FINITE, "INIT: tcp not finite");
            for (int i = 0; i < 3; i++)
                if (fabs(tcp[i]) > 1.0)
                    return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "INIT: tcp offset above 1000 mm");
        }
        if (isfinite(cmd->u.config.tool_mass) &&
            (cmd->u.config.tool_mass < 0.0 || cmd->u.config.tool_mass > 20.0))
            return refuse(c, cmd, fail, ERR_BAD_ARGUMENT, "INIT: tool mass outside [0, 20] kg");
        break;
    }
    default:
        break;
    }
    if (rc != CTL_OK)
        return refuse(c, cmd, fail, from_ctl(rc), why[0] ? why : ctl_error_str(rc));

    if (!spsc_push(c->out, push))
        return refuse(c, cmd, fail, ERR_BUSY, "command queue full: retry");

    /* The prepare half of parameter changes (see cpm.h). */
    if (cmd->kind == CMD_SET && cmd->u.set.var == VAR_TCP)
        pa10_kin_set_tcp(&c->p.kin, cmd->u.set.v[0], cmd->u.set.v[1], cmd->u.set.v[2],
                         cmd->u.set.v[3], cmd->u.set.v[4], cmd->u.set.v[5]);
    if (cmd->kind == CMD_SET && cmd->u.set.var == VAR_IK)
        c->p.ik_cvel = c->p.ik_lin = cmd->u.set.v[0] != 0.0 ? CTL_IK_ADJOINT : CTL_IK_DLS;
    if (cmd->kind == CMD_INIT && isfinite(cmd->u.config.tcp[0])) {
        const double *tcp = cmd->u.config.tcp;
        pa10_kin_set_tcp(&c->p.kin, tcp[0], tcp[1], tcp[2], tcp[3], tcp[4], tcp[5]);
    }
    c->accepted++;
    return ERR_NONE;
}
