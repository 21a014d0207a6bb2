/*
 * tcl_rob.c - TCL-ROB and its state manager. See tcl_rob.h.
 */
#include "tcl_rob.h"

#include <math.h>
#include <string.h>

const char *rob_substate_name(rob_substate s)
{
    static const char *const names[ROB__COUNT] = {
        "OFF", "INIT", "HOLD", "JVEL", "CVEL", "PTP", "LIN", "GVF", "TRK", "RAMP",
    };
    return (s >= 0 && s < ROB__COUNT) ? names[s] : "?";
}

static rob_substate substate_of(cmd_kind k)
{
    switch (k) {
    case CMD_JVEL: return ROB_JVEL;
    case CMD_CVEL: return ROB_CVEL;
    case CMD_PTP: return ROB_PTP;
    case CMD_LIN: return ROB_LIN;
    case CMD_GVF: return ROB_GVF;
    case CMD_TRK: return ROB_TRK;
    default: return ROB_HOLD;
    }
}

void tcl_rob_init(tcl_rob *r, const ctl_params *p, double hold_kp, const double q[6])
{
    ctl_params keep = *p;
    memset(r, 0, sizeof(*r));
    r->p = keep;
    r->hold_kp = hold_kp;
    r->sub = ROB_HOLD;
    r->next = ROB_HOLD;
    memcpy(r->hold_q, q, sizeof(r->hold_q));
    safety_init(&r->safety, NULL);
    ptp_init(&r->ptp, &r->p);
    lin_init(&r->lin);
    gvf_params_default(&r->gp);
    gvf_init(&r->gvf);
    trk_ctl_init(&r->trk, &r->p.trk, r->p.trk_hold_fault);
}

void tcl_rob_set_nav_input(tcl_rob *r, const trk_input *in)
{
    r->nav_in = *in;
}

void tcl_rob_set_guidance_input(tcl_rob *r, const double wrench_base[6], unsigned switches,
                                int valid)
{
    memcpy(r->wrench, wrench_base, sizeof(r->wrench));
    r->switches = switches;
    r->wrench_valid = (uint8_t)(valid != 0);
}

void tcl_rob_off(tcl_rob *r)
{
    r->sub = ROB_OFF;
    r->next = ROB_OFF;
    r->pending_mode = ROB_PENDING_NONE;
    r->active_seq = 0;
    r->active_wait = 0;
    memset(r->qd_prev, 0, sizeof(r->qd_prev));
    safety_init(&r->safety, NULL);
}

int tcl_rob_stopped(const tcl_rob *r)
{
    return r->sub != ROB_RAMP && r->sub != ROB_INIT && r->stopped;
}

uint32_t tcl_rob_ramp(tcl_rob *r)
{
    uint32_t seq = r->active_wait ? r->active_seq : 0;
    r->active_seq = 0;
    r->active_wait = 0;
    r->pending_mode = ROB_PENDING_NONE;
    if (r->sub == ROB_OFF) {
        r->stopped = 1;
        return seq;
    }
    r->sub = ROB_RAMP;
    r->next = ROB_HOLD;
    r->stopped = 0;
    return seq;
}

static void ptp_cmd_of(const command *c, ptp_cmd *pc)
{
    memset(pc, 0, sizeof(*pc));
    memcpy(pc->q, c->u.ptp.q, sizeof(pc->q));
    pc->has_limits = c->u.ptp.has_profile != 0;
    if (pc->has_limits) {
        memcpy(pc->vmax, c->u.ptp.vmax, sizeof(pc->vmax));
        memcpy(pc->amax, c->u.ptp.amax, sizeof(pc->amax));
    }
}

static void lin_cmd_of(const command *c, lin_cmd *lc)
{
    memset(lc, 0, sizeof(*lc));
    memcpy(lc->target.p.v, c->u.lin.p, sizeof(lc->target.p.v));
    memcpy(lc->target.R.m, c->u.lin.R, sizeof(lc->target.R.m));
    lc->T = c->u.lin.T; /* the CPM's time law (lin.h) */
    lc->n_rate = c->u.lin.n_rate;
    memcpy(lc->rate, c->u.lin.rate, sizeof(lc->rate));
}

static void cvel_cmd_of(const command *c, cvel_cmd *cc)
{
    memcpy(cc->twist, c->u.cvel.twist, sizeof(cc->twist));
    cc->frame = c->u.cvel.frame == CMD_FRAME_TCP ? CVEL_FRAME_TCP : CVEL_FRAME_BASE;
}

/* ctl -> ctl: a command for the controller that is active (and nothing
 * else pending) re-plans it in place at the start of the next exec. */
static void update_in_place(tcl_rob *r, const command *c)
{
    r->pending = *c;
    r->pending_mode = ROB_PENDING_IN_PLACE;
}

/* any -> INIT: another controller (or a second command within one cycle)
 * starts through one INIT cycle. */
static void switch_via_init(tcl_rob *r, const command *c, rob_substate want)
{
    r->pending = *c;
    r->pending_mode = ROB_PENDING_SWITCH;
    r->next = want;
    r->sub = ROB_INIT;
}

void tcl_rob_request(tcl_rob *r, const command *c)
{
    rob_substate want = substate_of(c->kind);
    r->stopped = 0;
    if (want == r->sub && r->pending_mode == ROB_PENDING_NONE)
        update_in_place(r, c);
    else
        switch_via_init(r, c, want);
}

int tcl_rob_gvf_accel_limit(const ctl_params *p, const double qd_prev[6], double qd[6])
{
    double lim[6];
    int within = 1;
    for (int i = 0; i < 6; i++) {
        lim[i] = p->qdd_max[i] * p->dt;
        if (fabs(qd[i] - qd_prev[i]) > lim[i])
            within = 0;
    }
    if (within)
        return 0;
    /* qd = alpha qd_prev + beta qd_new: the fraction alpha of the last
     * motion that is left and the fraction beta of the new command that is
     * taken up, each one factor for all joints (both vectors keep the TCP on
     * their fixtures; a per-joint clamp, as in the safety layer, would bend
     * the path). Every joint's change must stay within qdd_max dt:
     *     -lim_i <= (alpha - 1) p_i + beta n_i <= lim_i,  alpha, beta in [0, 1],
     *     alpha + beta <= 1.
     * The last: the output is never beyond the new command. Without it the
     * smallest alpha came with beta = 1 and alpha > 0, the whole new command
     * plus part of the last motion: a normal component that a fixture's
     * braking envelope had cut went on at the old speed (the tube wall left
     * by 5 mm in the soak, docs/fixtures.md "The tube").
     * First the smallest alpha (what the new command no longer asks for -
     * the hand's push easing off, a stop, the lateral sliding that a switch
     * from a cone to a line ends - goes as fast as the joints can brake, not
     * at the pace at which the new command may speed up), then the largest
     * beta. alpha = 1, beta = 0 (no change) is always feasible. A 2-variable
     * linear program over 17 half-planes a alpha + b beta <= c, solved
     * exactly by its vertices (the optimum of a bounded LP is one). */
    double A[17], B[17], C[17];
    int m = 0;
    for (int i = 0; i < 6; i++) {
        A[m] = qd_prev[i];
        B[m] = qd[i];
        C[m++] = lim[i] + qd_prev[i];
        A[m] = -qd_prev[i];
        B[m] = -qd[i];
        C[m++] = lim[i] - qd_prev[i];
    }
    A[m] = -1.0; B[m] = 0.0; C[m++] = 0.0;   /* alpha >= 0 */
    A[m] = 1.0; B[m] = 0.0; C[m++] = 1.0;    /* alpha <= 1 */
    A[m] = 0.0; B[m] = -1.0; C[m++] = 0.0;   /* beta >= 0 */
    A[m] = 0.0; B[m] = 1.0; C[m++] = 1.0;    /* beta <= 1 */
    A[m] = 1.0; B[m] = 1.0; C[m++] = 1.0;    /* alpha + beta <= 1 */
    double best_a = 1.0, best_b = 0.0;
    for (int k = 0; k < m; k++) {
        for (int l = k + 1; l < m; l++) {
            const double det = A[k] * B[l] - A[l] * B[k];
            if (!(fabs(det) > 1e-14 * (fabs(A[k] * B[l]) + fabs(A[l] * B[k]))))
                continue;
            const double a = (C[k] * B[l] - C[l] * B[k]) / det;
            const double b = (A[k] * C[l] - A[l] * C[k]) / det;
            int ok = 1;
            for (int j = 0; j < m && ok; j++)
                if (A[j] * a + B[j] * b > C[j] + 1e-12 * (fabs(C[j]) + fabs(A[j]) + fabs(B[j]) + 1.0))
                    ok = 0;
            if (!ok)
                continue;
            if (a < best_a - 1e-12 || (a <= best_a + 1e-12 && b > best_b)) {
                best_a = a;
                best_b = b;
            }
        }
    }
    best_a = best_a < 0.0 ? 0.0 : (best_a > 1.0 ? 1.0 : best_a);
    best_b = best_b < 0.0 ? 0.0 : (best_b > 1.0 ? 1.0 : best_b);
    for (int i = 0; i < 6; i++)
        qd[i] = best_a * qd_prev[i] + best_b * qd[i];
    return 1;
}

/* Starts (INIT) or updates (in place) the controller of the pending command. */
static void start_pending(tcl_rob *r, const ctl_joint_state *js, const pa10_fk *fk, double t,
                          int in_place)
{
    const command *c = &r->pending;
    double tc = t - r->t_start; /* controller time */
    if (!in_place) {
        r->t_start = t;
        tc = 0.0;
    }
    switch (c->kind) {
    case CMD_JVEL:
        if (in_place)
            jvel_set(&r->jvel, c->u.jvel.qd, tc);
        else
            jvel_start(&r->jvel, c->u.jvel.qd);
        break;
    case CMD_CVEL: {
        cvel_cmd cc;
        cvel_cmd_of(c, &cc);
        if (in_place)
            cvel_set(&r->cvel, &cc, tc);
        else
            cvel_start(&r->cvel, &cc);
        break;
    }
    case CMD_PTP: {
        ptp_cmd pc;
        ptp_cmd_of(c, &pc);
        if (in_place)
            ptp_set(&r->ptp, &r->p, js, &pc, tc);
        else
            ptp_start(&r->ptp, &r->p, js, &pc);
        break;
    }
    case CMD_LIN: {
        lin_cmd lc;
        lin_cmd_of(c, &lc);
        if (in_place)
            lin_set(&r->lin, &r->p, js, &lc, tc);
        else
            lin_start(&r->lin, &r->p, js, &lc);
        break;
    }
    case CMD_GVF: {
        /* A fixture switch in place keeps the motion smooth (2.2.2, gvf.h). */
        int rc = in_place ? gvf_set(&r->gvf, &r->p, &r->gp, js, &c->u.gvf, tc)
                          : gvf_start(&r->gvf, &r->p, &r->gp, js, &c->u.gvf);
        if (!in_place) /* a hold of an earlier guidance is not this one's */
            r->gvf_holding = r->gvf_ramping = r->gvf_guided = 0;
        r->gvf_error = rc;
        /* A new session holds where it starts: the hold pose of an earlier
         * session (gvf_holding, hold_q) must not carry over, or the arm
         * drives back to it with nobody at the handle (found by the soak). */
        if (!in_place)
            r->gvf_holding = 0;
        break;
    }
    case CMD_TRK:
        /* TRK again while tracking: the relation is fixed anew from here */
        trk_ctl_init(&r->trk, &r->p.trk, r->p.trk_hold_fault);
        if (trk_ctl_start(&r->trk, &r->nav_in, fk) != TRK_CTL_OK) {
            /* the runtime checked readiness; the sample went away since */
            r->ended_seq = c->wait ? c->seq : 0;
            r->ended_kind = (uint8_t)CMD_TRK;
            r->ended_code = ERR_NOT_AVAILABLE;
            r->ended_reason = r->trk.reason;
            r->pending_mode = ROB_PENDING_NONE;
            r->next = ROB_HOLD;
            r->sub = ROB_HOLD;
            memcpy(r->hold_q, js->q, sizeof(r->hold_q));
            r->active_seq = 0;
            r->active_wait = 0;
            return;
        }
        break;
    default:
        break;
    }
    r->active_seq = c->seq;
    r->active_wait = c->wait;
    r->active_kind = (uint8_t)c->kind;
    r->pending_mode = ROB_PENDING_NONE;
    r->task_done = 0;
}

int tcl_rob_standing(const tcl_rob *r)
{
    return r->sub == ROB_OFF || r->sub == ROB_HOLD ||
           ((r->sub == ROB_PTP || r->sub == ROB_LIN) && r->task_done);
}

/* INIT -> next: the transition cycle. Starts the pending controller (if
 * any) from the measured state and holds the previous command for this one
 * cycle (the safety layer's acceleration limit makes the hand-over smooth). */
static void init_pass(tcl_rob *r, const ctl_joint_state *js, const pa10_fk *fk, double t,
                      double qd[6])
{
    if (r->pending_mode != ROB_PENDING_NONE)
        start_pending(r, js, fk, t, 0);
    if (r->sub == ROB_HOLD) {   /* the start was refused (TRK): hold */
        memcpy(qd, r->qd_prev, 6 * sizeof(double));
        return;
    }
    if (r->next == ROB_HOLD)
        memcpy(r->hold_q, js->q, sizeof(r->hold_q));
    r->sub = r->next;
    memcpy(qd, r->qd_prev, 6 * sizeof(double));
}

/* HOLD: position hold where the hold began, a P loop against drift. */
static void step_hold(const tcl_rob *r, const ctl_joint_state *js, double qd[6])
{
    for (int i = 0; i < 6; i++)
        qd[i] = r->hold_kp * (r->hold_q[i] - js->q[i]);
}

/* GVF released (or overloaded): first brake all joints together (the
 * velocity keeps its direction, so the TCP stays on the fixture to first
 * order, instead of each joint stopping at its own rate), then hold the
 * joints where the arm stopped. A zero set point alone would let the
 * drives' integrators unwind the hand's last push into a drift (plant.md).
 * Where it stopped is where the ramp's COMMANDS take it from the pose at
 * the release (hold_q follows them), not where the arm is measured when the
 * ramp ends: a hand that lets go of a push lets the drives' stored
 * counter-torque spring the arm the other way within milliseconds (1.7 mm
 * for 50 N across the demo's pose, docs/fixtures.md "A sudden push"), and a
 * hold taken from that pose kept the tool off the fixture by what it had
 * sprung during the ramp (0.17 mm). */
static void gvf_release(tcl_rob *r, const ctl_joint_state *js, double qd[6])
{
    if (!r->gvf_holding) {
        if (!r->gvf_ramping) {
            /* the pose of the last guided cycle: the release is seen one
             * cycle after the hand let go, and the arm has sprung for that
             * cycle already */
            memcpy(r->hold_q, r->gvf_guided ? r->gvf_q_guided : js->q, sizeof(r->hold_q));
            r->gvf_ramping = 1;
        }
        int stopped = safety_ramp_to_zero(&r->p, r->qd_prev, qd);
        for (int i = 0; i < 6; i++)
            r->hold_q[i] += qd[i] * r->p.dt;
        if (stopped) {
            r->gvf_holding = 1;
            r->gvf_ramping = 0;
        }
    }
    if (r->gvf_holding)
        step_hold(r, js, qd);
}

/* GVF: guidance moves the arm only with a valid wrench; a sensor that tares
 * or failed holds the arm (its fault is raised by HPL-FTS). */
static void step_gvf(tcl_rob *r, const ctl_joint_state *js, const pa10_fk *fk, double t,
                     double qd[6])
{
    static const double zero[6] = { 0 };
    int rc = gvf_step(&r->gvf, &r->p, &r->gp, js, fk, r->wrench_valid ? r->wrench : zero,
                      r->wrench_valid ? r->switches : 0u, t - r->t_start, qd, &r->ginfo);
    if (rc != CTL_OK) {
        /* non-finite wrench or state, inverse refused: end guidance into
         * hold, the cause kept for the runtime */
        r->gvf_error = rc;
        memset(qd, 0, 6 * sizeof(double));
        tcl_rob_ramp(r);
    } else if (r->ginfo.flags & (GVF_I_HOLD | GVF_I_OVERLOAD)) {
        gvf_release(r, js, qd);
    } else {
        r->gvf_holding = 0;
        r->gvf_ramping = 0;
        memcpy(r->gvf_q_guided, js->q, sizeof(r->gvf_q_guided));
        r->gvf_guided = 1;
        /* The admittance law has no inertia: a push can ask for a step in
         * velocity (tcl_rob_gvf_accel_limit). */
        tcl_rob_gvf_accel_limit(&r->p, r->qd_prev, qd);
    }
}

/* TRK: the tracking controller; a stop ramps to zero and ends the task with
 * its reason, a lost patient marker becomes FAULT_NAV (the runtime). */
static void step_trk(tcl_rob *r, const pa10_fk *fk, double qd[6])
{
    trk_ctl_result res = trk_ctl_step(&r->trk, &r->p, &r->nav_in, fk, qd);
    if (res == TRK_CTL_OK)
        return;
    memcpy(qd, r->qd_prev, 6 * sizeof(double)); /* the ramp starts from here */
    if (res == TRK_CTL_FAULT) {
        r->nav_fault = r->trk.reason;
        return; /* the runtime raises FAULT_NAV, which ramps */
    }
    uint32_t seq = tcl_rob_ramp(r);
    r->ended_seq = seq;
    r->ended_kind = (uint8_t)CMD_TRK;
    r->ended_code = r->trk.status == TRK_STOP_SPEED ? ERR_VEL_LIMIT
                                                     : ERR_WORKSPACE;
    r->ended_reason = r->trk.reason;
}

/* RAMP -> INIT -> HOLD: the ramp has brought the arm to a stand. */
static void step_ramp(tcl_rob *r, double qd[6])
{
    if (safety_ramp_to_zero(&r->p, r->qd_prev, qd)) {
        r->stopped = 1;
        r->sub = ROB_INIT;
        r->next = ROB_HOLD;
    }
}

/* A controller that reports its task done: PTP and LIN keep holding their
 * target until the next command (the target is where a hold would start);
 * a waited task gets its TSK-DONE through *done_seq. */
static void note_done(tcl_rob *r, uint32_t *done_seq, uint8_t *done_kind)
{
    if (r->sub == ROB_PTP || r->sub == ROB_LIN)
        r->task_done = 1;
    if (r->active_seq) {
        if (r->active_wait) {
            *done_seq = r->active_seq;
            *done_kind = r->active_kind;
        }
        r->active_seq = 0;
        r->active_wait = 0;
    }
}

/* One cycle of the active sub-state (not OFF, not INIT). */
static void step_substate(tcl_rob *r, const ctl_joint_state *js, const pa10_fk *fk, double t,
                          double qd[6], uint32_t *done_seq, uint8_t *done_kind)
{
    int done = 0;
    const double tc = t - r->t_start; /* controller time */
    switch (r->sub) {
    case ROB_HOLD: step_hold(r, js, qd); break;
    case ROB_JVEL: jvel_step(&r->jvel, &r->p, js, tc, qd, &done); break;
    case ROB_CVEL: cvel_step(&r->cvel, &r->p, js, tc, qd, &done); break;
    case ROB_PTP: ptp_step(&r->ptp, &r->p, js, tc, qd, &done); break;
    case ROB_LIN: lin_step(&r->lin, &r->p, js, tc, qd, &done); break;
    case ROB_GVF: step_gvf(r, js, fk, t, qd); break;
    case ROB_RAMP: step_ramp(r, qd); break;
    case ROB_TRK: step_trk(r, fk, qd); break;
    case ROB_OFF:
    case ROB_INIT:
    case ROB__COUNT:
        break;
    }
    if (done)
        note_done(r, done_seq, done_kind);
}

/* Every output through the safety layer; the cooperative TCP speed limit
 * applies in guidance only (safety.h). */
static uint32_t filter_output(tcl_rob *r, const ctl_joint_state *js, double qd[6],
                              double qd_out[6])
{
    safety_set_tcp_limit(&r->safety, r->sub == ROB_GVF ? r->p.v_max_coop : 0.0);
    uint32_t flags = 0;
    safety_filter(&r->safety, &r->p, js, qd, qd_out, &flags);
    memcpy(r->qd_prev, qd_out, sizeof(r->qd_prev));
    r->safety_flags = flags;
    return flags;
}

uint32_t tcl_rob_exec(tcl_rob *r, const ctl_joint_state *js, const pa10_fk *fk,
                      double t, double qd_out[6], uint32_t *done_seq, uint8_t *done_kind)
{
    double qd[6] = { 0 };
    *done_seq = 0;
    *done_kind = 0;
    r->ended_seq = 0;
    r->ended_reason = NULL;
    r->nav_fault = NULL;

    if (r->sub == ROB_OFF) {
        /* servos off: no controller, no safety state to advance */
        memset(qd_out, 0, 6 * sizeof(double));
        return 0;
    }
    if (r->sub == ROB_INIT) {
        init_pass(r, js, fk, t, qd);
    } else {
        if (r->pending_mode == ROB_PENDING_IN_PLACE)
            start_pending(r, js, fk, t, 1);
        step_substate(r, js, fk, t, qd, done_seq, done_kind);
    }
    return filter_output(r, js, qd, qd_out);
}

const char *rob_invariant_name(int inv)
{
    switch ((rob_invariant)inv) {
    case ROB_INV_OK: return "ok";
    case ROB_INV_SUB_RANGE: return "TCL-ROB sub-state out of range";
    case ROB_INV_NEXT_RANGE: return "TCL-ROB next sub-state out of range (or INIT)";
    case ROB_INV_PENDING_RANGE: return "TCL-ROB pending_mode out of range";
    case ROB_INV_SWITCH_NOT_IN_INIT:
        return "TCL-ROB: a switch pending outside INIT, or to another controller than its command's";
    case ROB_INV_IN_PLACE_OTHER_SUB:
        return "TCL-ROB: an in-place update pending for a controller that is not active";
    case ROB_INV_INIT_WITHOUT_TARGET: return "TCL-ROB: INIT with nothing pending leads elsewhere than HOLD";
    case ROB_INV_OFF_NOT_CLEAR: return "TCL-ROB: OFF with a command pending, a task active or a set point";
    case ROB_INV_RAMP_STOPPED: return "TCL-ROB: RAMP marked stopped";
    case ROB_INV_GVF_HOLD_AND_RAMP: return "TCL-ROB: guidance holding and braking at once";
    case ROB_INV__END: break;
    }
    return "?";
}

int tcl_rob_check(const tcl_rob *r)
{
    /* read as ints: a corrupted value need not be one of the enum's */
    const int sub = (int)r->sub, next = (int)r->next, pm = (int)r->pending_mode;
    if (sub < 0 || sub >= ROB__COUNT)
        return ROB_INV_SUB_RANGE;
    if (next < 0 || next >= ROB__COUNT || next == ROB_INIT)
        return ROB_INV_NEXT_RANGE;
    if (pm < ROB_PENDING_NONE || pm > ROB_PENDING_IN_PLACE)
        return ROB_INV_PENDING_RANGE;
    if (pm == ROB_PENDING_SWITCH &&
        (sub != ROB_INIT || next != (int)substate_of(r->pending.kind)))
        return ROB_INV_SWITCH_NOT_IN_INIT;
    if (pm == ROB_PENDING_IN_PLACE && sub != (int)substate_of(r->pending.kind))
        return ROB_INV_IN_PLACE_OTHER_SUB;
    if (sub == ROB_INIT && pm == ROB_PENDING_NONE && next != ROB_HOLD)
        return ROB_INV_INIT_WITHOUT_TARGET;
    if (sub == ROB_OFF) {
        if (pm != ROB_PENDING_NONE || r->active_seq || r->active_wait)
            return ROB_INV_OFF_NOT_CLEAR;
        for (int i = 0; i < 6; i++)
            if (r->qd_prev[i] != 0.0)
                return ROB_INV_OFF_NOT_CLEAR;
    }
    if (sub == ROB_RAMP && r->stopped)
        return ROB_INV_RAMP_STOPPED;
    if (r->gvf_holding && r->gvf_ramping)
        return ROB_INV_GVF_HOLD_AND_RAMP;
    return ROB_INV_OK;
}

void tcl_rob_reference(const tcl_rob *r, double t, const double q[6], const double tcp[3],
                       double q_ref[6], double tcp_ref[3])
{
    memcpy(q_ref, q, 6 * sizeof(double));
    memcpy(tcp_ref, tcp, 3 * sizeof(double));
    double tc = t - r->t_start;
    if (r->sub == ROB_PTP && r->ptp.active) {
        double qd_ref[6];
        ptp_reference(&r->ptp, tc - r->ptp.t_plan, q_ref, qd_ref);
    } else if (r->sub == ROB_LIN && r->lin.active) {
        kin_pose ref;
        kin_vec6 tw;
        lin_reference(&r->lin, tc - r->lin.t_plan, &ref, &tw);
        memcpy(tcp_ref, ref.p.v, 3 * sizeof(double));
    }
}
