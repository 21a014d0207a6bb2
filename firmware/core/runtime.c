/*
 * runtime.c - state machine, task manager and one cycle of the executive.
 * See runtime.h for the state diagram and the guarantees.
 */
#include "runtime.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "flagnames.h"
#include "core/runtime_check.h"
#include "core/runtime_params.h"
#include "fts/hpl_fts_config.h"

/* Consecutive failed robot reads that make a fault fatal: one lost frame
 * is a recoverable fault (the drives hold by their watchdog), a dead
 * interface is not. */
#define RT_READ_FAIL_FATAL 10

/* ---- small helpers ------------------------------------------------------------ */

static void post_ack(modicas_runtime *rt, ack_kind kind, const command *c, cmd_error code,
                     const char *reason)
{
    ack a;
    memset(&a, 0, sizeof(a));
    a.kind = kind;
    a.cmd = c ? c->kind : CMD_NONE;
    a.seq = c ? c->seq : 0;
    a.host = c ? c->host : 0;
    a.code = code;
    a.tick = rt->tick;
    if (reason) {
        size_t n = strlen(reason);
        if (n >= sizeof(a.reason))
            n = sizeof(a.reason) - 1;
        memcpy(a.reason, reason, n);
        a.reason[n] = '\0';
    }
    /* The ack ring is large; if a host stopped reading it, the oldest acks
     * go first rather than the cycle waiting. */
    spsc_push_overwrite(&rt->ack_q, &a);
}

static void post_ack_data(modicas_runtime *rt, const command *c, const double *d, int n)
{
    ack a;
    memset(&a, 0, sizeof(a));
    a.kind = ACK_CMD_DONE;
    a.cmd = c->kind;
    a.seq = c->seq;
    a.host = c->host;
    a.tick = rt->tick;
    a.ndata = (uint8_t)n;
    for (int i = 0; i < n && i < ACK_MAX_DATA; i++)
        a.data[i] = d[i];
    spsc_push_overwrite(&rt->ack_q, &a);
}

static void set_reason(modicas_runtime *rt, const char *s)
{
    size_t n = strlen(s);
    if (n >= sizeof(rt->fault_reason))
        n = sizeof(rt->fault_reason) - 1;
    memcpy(rt->fault_reason, s, n);
    rt->fault_reason[n] = '\0';
}

static int brakes_all_released(const modicas_runtime *rt)
{
    for (int i = 0; i < 6; i++)
        if (!rt->brake_release[i])
            return 0;
    return 1;
}

static uint8_t brake_mask(const modicas_runtime *rt)
{
    uint8_t m = 0;
    for (int i = 0; i < 6; i++)
        if (rt->brake_release[i])
            m |= (uint8_t)(1u << i);
    return m;
}

const char *runtime_fault_string(uint32_t faults, char *buf, size_t len)
{
    static const flag_name names[] = {
#define MODICAS_FAULT_BIT(name, bit, text) { FAULT_##name, #name },
#include "telemetry_bits.def"
    };
    return flag_names_str(faults, names, sizeof(names) / sizeof(names[0]), buf, len);
}

/* ---- snapshot (seqlock) ---------------------------------------------------------- */

static void snapshot_publish(modicas_runtime *rt)
{
    runtime_snapshot snap;
    memset(&snap, 0, sizeof(snap)); /* the padding too: the words are copied */
    runtime_snapshot *d = &snap;
    d->state = rt->state;
    d->substate = rt->rob.sub;
    d->faults = rt->faults;
    d->owner = rt->owner;
    d->brakes_released = brake_mask(rt);
    d->servo_on = rt->out.servo_on;
    memcpy(d->q, rt->robot.q, sizeof(d->q));
    memcpy(d->qd, rt->robot.qd, sizeof(d->qd));
    memcpy(d->tcp_p, rt->fk.base_T_tcp.p.v, sizeof(d->tcp_p));
    memcpy(d->tcp_R, rt->fk.base_T_tcp.R.m, sizeof(d->tcp_R));
    memcpy(d->wrench, rt->fts.out.wrench_tcp, sizeof(d->wrench));
    d->tick = rt->tick;
    d->t = rt->t;
    snapshot_lock_write(&rt->snap, &snap);
}

void runtime_snapshot_read(modicas_runtime *rt, runtime_snapshot *out)
{
    snapshot_lock_read(&rt->snap, out);
}

void snapshot_lock_read(snapshot_lock *l, runtime_snapshot *out)
{
    union {
        runtime_snapshot s;
        uint64_t w[RT_SNAP_WORDS];
    } u;
    for (;;) {
        uint32_t s1 = atomic_load_explicit(&l->seq, memory_order_acquire);
        if (s1 & 1u)
            continue;
        for (size_t i = 0; i < RT_SNAP_WORDS; i++)
            u.w[i] = atomic_load_explicit(&l->data[i], memory_order_relaxed);
        atomic_thread_fence(memory_order_acquire);
        uint32_t s2 = atomic_load_explicit(&l->seq, memory_order_relaxed);
        if (s1 == s2) {
            *out = u.s;
            return;
        }
    }
}

void snapshot_lock_write(snapshot_lock *l, const runtime_snapshot *in)
{
    union {
        runtime_snapshot s;
        uint64_t w[RT_SNAP_WORDS];
    } u;
    memset(&u, 0, sizeof(u));
    u.s = *in;
    uint32_t s = atomic_load_explicit(&l->seq, memory_order_relaxed);
    atomic_store_explicit(&l->seq, s + 1, memory_order_relaxed);
    atomic_thread_fence(memory_order_release);
    for (size_t i = 0; i < RT_SNAP_WORDS; i++)
        atomic_store_explicit(&l->data[i], u.w[i], memory_order_relaxed);
    atomic_store_explicit(&l->seq, s + 2, memory_order_release);
}

/* ---- queues ------------------------------------------------------------------------ */

int runtime_submit(modicas_runtime *rt, const command *c)
{
    return spsc_push(&rt->cmd_q, c);
}

int runtime_pop_ack(modicas_runtime *rt, ack *a)
{
    return spsc_pop(&rt->ack_q, a);
}

int runtime_post_ack(modicas_runtime *rt, const ack *a)
{
    /* The parser's CMD-FAIL shares the ring with the cycle's acks only in
     * --clock sim, where both run in one thread; with threads, the comm
     * side reports its own refusals directly (firmware/comm). */
    spsc_push_overwrite(&rt->ack_q, a);
    return 1;
}

int runtime_pop_telemetry(modicas_runtime *rt, telemetry_sample *s)
{
    return spsc_pop(&rt->tel_q, s);
}

int runtime_submit_sim(modicas_runtime *rt, const rt_sim_event *e)
{
    return spsc_push(&rt->sim_q, e);
}

int runtime_pop_sim_refusal(modicas_runtime *rt, rt_sim_event *e)
{
    return spsc_pop(&rt->sim_refused_q, e);
}

/* The simulated pointer's tip at pose (x y z [m], roll pitch yaw [rad],
 * base frame). A HAL status. */
static int runtime_sim_pointer(hal_instance *hal, const double pose[6])
{
    kin_mat3 R;
    kin_quat q;
    kin_rpy_to_rot(pose[3], pose[4], pose[5], &R);
    kin_rot_to_quat(&R, &q);
    const double qv[4] = { q.w, q.x, q.y, q.z };
    return hal_sim_set_pointer(hal, pose, qv);
}

/* Step 1 of the cycle: the simulated world's events (runtime.h), all that
 * are queued (the queue holds no more than RT_SIM_QUEUE), in their order. */
static void take_sim_events(modicas_runtime *rt)
{
    rt_sim_event e;
    for (int k = 0; k < RT_SIM_QUEUE && spsc_pop(&rt->sim_q, &e); k++) {
        int rc = HAL_EINVAL;
        if (e.kind == RT_SIM_HAND)
            rc = hal_sim_set_hand(rt->hal, &e.hand);
        else if (e.kind == RT_SIM_FAULT)
            rc = hal_sim_inject(rt->hal, e.fault, e.fault_arg);
        else if (e.kind == RT_SIM_PATIENT)
            rc = hal_sim_patient(rt->hal, &e.patient);
        else if (e.kind == RT_SIM_POINTER)
            rc = runtime_sim_pointer(rt->hal, e.pointer);
        if (rc != HAL_OK) {
            e.rc = rc;
            (void)spsc_push(&rt->sim_refused_q, &e); /* full: dropped (runtime.h) */
        }
    }
}

/* ---- start-up ----------------------------------------------------------------------- */

/* The navigation instance (docs/ndi.md): [hal] nav "" takes the arm's if it
 * has a navigation system, "none" none, another name opens that instance
 * with the arm's options plus the tracker's address and tool files. */
static void nav_check_init_from_cfg(modicas_runtime *rt);

static int open_nav(modicas_runtime *rt, const hal_options *arm, char *err, size_t errlen)
{
    const char *name = rt->cfg.nav;
    rt->nav_hal = NULL;
    if (name[0] == '\0') {
        if (rt->hal->caps & HAL_CAP_NAV)
            rt->nav_hal = rt->hal;
        return 0;
    }
    if (strcmp(name, "none") == 0)
        return 0;
    if (strcmp(name, rt->hal->name) == 0) {
        rt->nav_hal = rt->hal;
        return 0;
    }
    char why[160] = "";
    hal_instance *n = NULL;
    if (hal_lookup(name, &n, why, sizeof(why)) != HAL_OK) {
        snprintf(err, errlen, "navigation instance '%s': %s", name, why[0] ? why : "not found");
        return -1;
    }
    if (!(n->caps & HAL_CAP_NAV)) {
        snprintf(err, errlen, "navigation instance '%s' has no navigation system", name);
        return -1;
    }
    hal_options o = *arm;
    o.nav_addr = rt->cfg.nav_addr[0] ? rt->cfg.nav_addr : NULL;
    for (int b = 0; b < 3; b++)
        o.nav_tool_files[b] = rt->cfg.nav_tool[b][0] ? rt->cfg.nav_tool[b] : NULL;
    int rc = hal_open(n, &o);
    if (rc != HAL_OK) {
        snprintf(err, errlen, "navigation instance '%s': open failed: %s", name, hal_strerror(rc));
        return -1;
    }
    rt->nav_hal = n;
    return 0;
}

int runtime_open(modicas_runtime *rt, const modicas_config *cfg, char *err, size_t errlen)
{
    memset(rt, 0, sizeof(*rt));
    rt->cfg = *cfg;
    rt->state = SYS_INIT;
    rt->dt = 1.0 / cfg->rate_hz;
    runtime_kin_from_config(cfg, &rt->kin);

    spsc_init(&rt->cmd_q, rt->cmd_store, sizeof(command), RT_CMD_QUEUE);
    spsc_init(&rt->ack_q, rt->ack_store, sizeof(ack), RT_ACK_QUEUE);
    spsc_init(&rt->tel_q, rt->tel_store, sizeof(telemetry_sample), RT_TEL_QUEUE);
    spsc_init(&rt->sim_q, rt->sim_store, sizeof(rt_sim_event), RT_SIM_QUEUE);
    spsc_init(&rt->sim_refused_q, rt->sim_refused_store, sizeof(rt_sim_event),
              RT_SIM_REFUSED_QUEUE);
    atomic_init(&rt->snap.seq, 0);
    for (size_t i = 0; i < RT_SNAP_WORDS; i++)
        atomic_init(&rt->snap.data[i], 0);

    rt->task[TASK_TCL_ROB] = (task_loop){ "TCL-ROB", 1, 0, 1, 0 };
    rt->task[TASK_HPL_FTS] = (task_loop){ "HPL-FTS", (uint8_t)cfg->loop_fts, 0,
                                          (uint32_t)cfg->fts_divider, 0 };
    rt->task[TASK_HPL_NAV] = (task_loop){ "HPL-NAV", (uint8_t)cfg->loop_nav, 0,
                                          (uint32_t)cfg->nav_divider, 0 };

    rt->hal = hal_find(cfg->hal);
    if (!rt->hal) {
        char names[160] = "";
        for (const char *const *n = hal_names(); *n; n++) {
            strncat(names, *n, sizeof(names) - strlen(names) - 2);
            strncat(names, " ", sizeof(names) - strlen(names) - 1);
        }
        snprintf(err, errlen, "no HAL instance named '%s' (known: %s)", cfg->hal, names);
        rt->state = SYS_EXIT;
        return -1;
    }
    hal_options o;
    hal_options_default(&o);
    o.control_period = rt->dt;
    memcpy(o.q0, cfg->q0, sizeof(o.q0));
    o.seed = cfg->seed;
    o.model_path = cfg->model[0] ? rt->cfg.model : NULL;
    o.can_iface = rt->cfg.can_iface;
    o.nav_truth_udp = rt->cfg.nav_truth_udp[0] ? rt->cfg.nav_truth_udp : NULL;
    o.fts_noise_sigma = cfg->fts_noise_sigma;
    o.fts_bias_drift = cfg->fts_bias_drift;
    o.nav_rate_hz = cfg->nav_rate_hz;
    o.nav_noise_sigma = cfg->nav_noise_sigma;
    o.nav_latency = cfg->nav_latency;
    o.tool_mass = cfg->tool_mass;
    memcpy(o.tool_com, cfg->tool_com, sizeof(o.tool_com));
    if (cfg->sim_tool_mass >= 0.0) { /* [sim] tool_mass_kg: a plant with another tool */
        o.tool_mass = cfg->sim_tool_mass;
        memcpy(o.tool_com, cfg->sim_tool_com, sizeof(o.tool_com));
    }
    int rc = hal_open(rt->hal, &o);
    if (rc != HAL_OK) {
        snprintf(err, errlen, "hal '%s': open failed: %s", rt->hal->name, hal_strerror(rc));
        rt->state = SYS_EXIT;
        return -1;
    }
    rc = hal_robot_read(rt->hal, &rt->robot);
    if (rc != HAL_OK || pa10_fk_compute(&rt->kin, rt->robot.q, &rt->fk) != KIN_OK) {
        snprintf(err, errlen, "hal '%s': first read of the arm failed: %s", rt->hal->name,
                 hal_strerror(rc));
        hal_close(rt->hal);
        rt->state = SYS_EXIT;
        return -1;
    }
    ctl_params cp;
    runtime_ctl_from_config(cfg, &rt->kin, rt->dt, &cp);
    char why[160];
    if (ctl_params_check(&cp, why, sizeof(why)) != CTL_OK) {
        snprintf(err, errlen, "configuration: %s", why);
        hal_close(rt->hal);
        rt->state = SYS_EXIT;
        return -1;
    }
    tcl_rob_init(&rt->rob, &cp, rt->cfg.hold_kp, rt->robot.q);
    tcl_rob_off(&rt->rob);
    hpl_fts_params fp;
    if (hpl_fts_params_from_config(cfg, rt->dt * cfg->fts_divider, &fp, why, sizeof(why)) != 0) {
        snprintf(err, errlen, "configuration: %s", why);
        hal_close(rt->hal);
        rt->state = SYS_EXIT;
        return -1;
    }
    (void)hpl_fts_init(&rt->fts, &fp); /* checked by hpl_fts_params_from_config() */
    nav_registration_clear(&rt->nav_reg);
    if (cfg->nav_registration_file[0]) {
        char rwhy[256];
        if (nav_registration_load_file(cfg->nav_registration_file, &rt->nav_reg, rwhy, sizeof(rwhy)) !=
            NAV_REG_OK) {
            snprintf(err, errlen, "configuration: [nav] registration: %s", rwhy);
            hal_close(rt->hal);
            rt->state = SYS_EXIT;
            return -1;
        }
    }
    if (open_nav(rt, &o, err, errlen) != 0) {
        hal_close(rt->hal);
        rt->state = SYS_EXIT;
        return -1;
    }
    hpl_nav_init(&rt->nav, rt->cfg.nav_timeout);
    nav_check_init_from_cfg(rt);
    /* Hardware is up and the defaults are set: the initialization state is
     * done; wait for a host in the configuration state. */
    rt->state = SYS_CONFIG;
    snapshot_publish(rt);
    return 0;
}

void runtime_close(modicas_runtime *rt)
{
    if (rt->closed)
        return;
    if (rt->hal && rt->hal->opened) {
        hal_robot_command off;
        memset(&off, 0, sizeof(off));
        hal_robot_write(rt->hal, &off);
        hal_close(rt->hal);
    }
    if (rt->nav_hal && rt->nav_hal != rt->hal)
        hal_close(rt->nav_hal);
    rt->nav_hal = NULL;
    rt->closed = 1;
    rt->state = SYS_EXIT;
}

/* ---- the task manager ------------------------------------------------------------------ */

static int tasks_start(modicas_runtime *rt, char *why, size_t why_len)
{
    /* Initialization stages, in priority order; TCL-ROB last so that it
     * starts from the freshest state. */
    if (rt->task[TASK_HPL_FTS].enabled) {
        hpl_fts_restart(&rt->fts);
        rt->task[TASK_HPL_FTS].running = 1;
    }
    if (rt->task[TASK_HPL_NAV].enabled) {
        hpl_nav_init(&rt->nav, rt->cfg.nav_timeout);
        rt->nav_chk.bad_run = 0; /* the (stamp, q) ring is kept: it runs in every state */
        rt->task[TASK_HPL_NAV].running = 1;
    }
    ctl_params cp = rt->rob.p;
    cp.kin = rt->kin;
    tcl_rob_init(&rt->rob, &cp, rt->cfg.hold_kp, rt->robot.q);
    rt->task[TASK_TCL_ROB].running = 1;
    (void)why;
    (void)why_len;
    return 0;
}

static void tasks_stop(modicas_runtime *rt)
{
    /* Termination stages: every loop ends when one ends (4.3.2). */
    for (int i = 0; i < TASK__COUNT; i++)
        rt->task[i].running = 0;
    tcl_rob_off(&rt->rob);
}

/* ---- faults ------------------------------------------------------------------------------- */

/* The redundancy check's parameters from [nav] (config.c checked them). */
static void nav_check_init_from_cfg(modicas_runtime *rt)
{
    nav_check_params p = { rt->cfg.nav_mismatch_pos, rt->cfg.nav_mismatch_ang,
                           rt->cfg.nav_mismatch_latency, rt->cfg.nav_mismatch_frames };
    if (nav_check_init(&rt->nav_chk, &p) != NAV_CHECK_OK)
        nav_check_init(&rt->nav_chk, NULL); /* defaults (p is range-checked by config.c) */
}

/* Latches a fault. Recoverable: ramp to zero, then wait. Fatal: exit now. */
static void raise_fault(modicas_runtime *rt, uint32_t bits, const char *reason)
{
    int first = (rt->faults == 0);
    rt->faults |= bits;
    if (first)
        set_reason(rt, reason);
    /* Tell the host at once (an unsolicited CMD-FAIL, seq 0). */
    post_ack(rt, ACK_CMD_FAIL, NULL, ERR_FAULT_ACTIVE, reason);
    if (rt->state == SYS_RUNNING) {
        uint32_t seq = rt->rob.active_wait ? rt->rob.active_seq : 0;
        cmd_kind kind = (cmd_kind)rt->rob.active_kind;
        tcl_rob_ramp(&rt->rob);
        if (seq) {
            command c;
            memset(&c, 0, sizeof(c));
            c.seq = seq;
            c.kind = kind;
            post_ack(rt, ACK_TSK_DONE, &c, ERR_FAULT_ACTIVE, reason);
        }
        rt->stop_requested = 1;
    }
    if (bits & FAULT_FATAL)
        rt->exit_requested = 1;
}

static void leave_running(modicas_runtime *rt)
{
    tasks_stop(rt);
    /* Brakes on before anything else may move the arm. */
    memset(rt->brake_release, 0, sizeof(rt->brake_release));
    rt->stop_requested = 0;
    rt->state = rt->exit_requested ? SYS_EXIT : SYS_WAIT;
}

/* ---- commands ------------------------------------------------------------------------------ */

static void apply_config(modicas_runtime *rt, const command *c)
{
    const double *tcp = c->u.config.tcp;
    if (isfinite(tcp[0])) {
        for (int i = 0; i < 6; i++)
            rt->cfg.tcp[i] = tcp[i];
        pa10_kin_set_tcp(&rt->kin, tcp[0], tcp[1], tcp[2], tcp[3], tcp[4], tcp[5]);
        rt->rob.p.kin = rt->kin;
    }
    if (isfinite(c->u.config.tool_mass))
        rt->cfg.tool_mass = c->u.config.tool_mass;
    if (isfinite(c->u.config.tool_com[0]))
        memcpy(rt->cfg.tool_com, c->u.config.tool_com, sizeof(rt->cfg.tool_com));
    (void)hpl_fts_set_tool(&rt->fts, c->u.config.tool_mass, c->u.config.tool_com); /* NaN: keep */
    if (c->u.config.loops) {
        rt->task[TASK_HPL_FTS].enabled = (c->u.config.loops >> 1) & 1u;
        rt->task[TASK_HPL_NAV].enabled = (c->u.config.loops >> 2) & 1u;
    }
}

static void do_get(modicas_runtime *rt, const command *c)
{
    double d[ACK_MAX_DATA];
    int n = 0;
    switch (c->u.get.var) {
    case VAR_JOINTS:
        for (int i = 0; i < 6; i++)
            d[n++] = rt->robot.q[i];
        break;
    case VAR_TCP: {
        for (int i = 0; i < 3; i++)
            d[n++] = rt->fk.base_T_tcp.p.v[i];
        double r, p, y;
        kin_rot_to_rpy(&rt->fk.base_T_tcp.R, &r, &p, &y);
        d[n++] = r;
        d[n++] = p;
        d[n++] = y;
        break;
    }
    case VAR_STATE:
        d[n++] = rt->state;
        d[n++] = rt->rob.sub;
        d[n++] = rt->faults;
        d[n++] = brake_mask(rt);
        d[n++] = rt->out.servo_on;
        break;
    case VAR_WRENCH:
        for (int i = 0; i < 6; i++)
            d[n++] = rt->fts.out.wrench_tcp[i];
        break;
    case VAR_TIMING:
        /* tick, time [s], overruns, last and max lateness [s], last and max
         * compute time [s] */
        d[n++] = (double)rt->tick;
        d[n++] = rt->t;
        d[n++] = (double)rt->overruns;
        d[n++] = rt->late_last;
        d[n++] = rt->late_max;
        d[n++] = rt->compute_last;
        d[n++] = rt->compute_max;
        break;
    default:
        post_ack(rt, ACK_CMD_FAIL, c, ERR_BAD_ARGUMENT, "GET: unknown variable");
        return;
    }
    post_ack_data(rt, c, d, n);
}

static void do_set(modicas_runtime *rt, const command *c)
{
    switch (c->u.set.var) {
    case VAR_IK:
        rt->cfg.ik = c->u.set.v[0] != 0.0 ? IK_ADJOINT : IK_DLS;
        rt->rob.p.ik_cvel = rt->rob.p.ik_lin =
            rt->cfg.ik == IK_ADJOINT ? CTL_IK_ADJOINT : CTL_IK_DLS;
        break;
    case VAR_TCP:
        if (rt->state == SYS_RUNNING && !tcl_rob_standing(&rt->rob)) {
            post_ack(rt, ACK_CMD_FAIL, c, ERR_WRONG_STATE, "SET tcp: only while the arm holds");
            return;
        }
        for (int i = 0; i < 6; i++)
            rt->cfg.tcp[i] = c->u.set.v[i];
        pa10_kin_set_tcp(&rt->kin, c->u.set.v[0], c->u.set.v[1], c->u.set.v[2],
                         c->u.set.v[3], c->u.set.v[4], c->u.set.v[5]);
        rt->rob.p.kin = rt->kin;
        break;
    case VAR_TOOL:
        /* A new dead load makes the bias estimate wrong: it was measured as
         * reading minus the old dead load. So the tool changes only while the
         * arm holds, and HPL-FTS tares again (as at START: tare_s of quiet
         * samples, guidance input invalid meanwhile). */
        if (rt->state == SYS_RUNNING && !tcl_rob_standing(&rt->rob)) {
            post_ack(rt, ACK_CMD_FAIL, c, ERR_WRONG_STATE, "SET tool: only while the arm holds");
            return;
        }
        rt->cfg.tool_mass = c->u.set.v[0];
        for (int i = 0; i < 3; i++)
            rt->cfg.tool_com[i] = c->u.set.v[1 + i];
        (void)hpl_fts_set_tool(&rt->fts, rt->cfg.tool_mass, rt->cfg.tool_com);
        hpl_fts_restart(&rt->fts);
        break;
    case VAR_HAND: {
        /* The simulated surgeon (the CPM checked the HAL is a simulated
         * plant): taken here, in the cycle, so that the plant - stepped by
         * this same thread - never sees a half-written hand. */
        hal_hand h;
        memset(&h, 0, sizeof(h));
        h.mode = c->u.set.v[0] != 0.0 ? HAL_HAND_WRENCH : HAL_HAND_OFF;
        for (int i = 0; i < 6; i++)
            h.wrench[i] = c->u.set.v[1 + i];
        h.switch_pressed = (uint8_t)c->u.set.v[7];
        int rc = hal_sim_set_hand(rt->hal, &h);
        if (rc != HAL_OK) {
            post_ack(rt, ACK_CMD_FAIL, c, ERR_NOT_AVAILABLE, "SET hand: the HAL has no simulated hand");
            return;
        }
        break;
    }
    case VAR_PATIENT: {
        /* the simulated patient, in the cycle like the hand */
        hal_patient_cmd pc;
        pc.op = (hal_patient_op)(int)c->u.set.v[0];
        for (int i = 0; i < 6; i++)
            pc.v[i] = c->u.set.v[1 + i];
        int rc = hal_sim_patient(rt->hal, &pc);
        if (rc != HAL_OK) {
            post_ack(rt, ACK_CMD_FAIL, c, rc == HAL_EINVAL ? ERR_BAD_ARGUMENT : ERR_NOT_AVAILABLE,
                     rc == HAL_EINVAL ? "SET patient: refused by the plant"
                                      : "SET patient: the HAL has no simulated patient");
            return;
        }
        break;
    }
    case VAR_POINTER: {
        int rc = runtime_sim_pointer(rt->hal, c->u.set.v);
        if (rc != HAL_OK) {
            post_ack(rt, ACK_CMD_FAIL, c, rc == HAL_EINVAL ? ERR_BAD_ARGUMENT : ERR_NOT_AVAILABLE,
                     rc == HAL_EINVAL ? "SET pointer: refused by the plant"
                                      : "SET pointer: the HAL has no simulated pointer");
            return;
        }
        break;
    }
    default:
        post_ack(rt, ACK_CMD_FAIL, c, ERR_BAD_ARGUMENT, "SET: unknown variable");
        return;
    }
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
}

/* TSK-DONE (SUPERSEDED) for a waited task that a command ended (seq 0: none). */
static void post_task_ended(modicas_runtime *rt, uint32_t seq, cmd_kind kind, const char *why)
{
    if (!seq)
        return;
    command t;
    memset(&t, 0, sizeof(t));
    t.seq = seq;
    t.kind = kind;
    post_ack(rt, ACK_TSK_DONE, &t, ERR_SUPERSEDED, why);
}

static int moving(const modicas_runtime *rt)
{
    return rt->rob.sub != ROB_HOLD && rt->rob.sub != ROB_OFF;
}

/* One function per transition of the state machine (runtime.h's diagram)
 * and per command the cycle carries out. The gates in take_command() ran
 * before: the state takes the command (cmd_allowed), the host owns the
 * target, the running state is not ending. */

/* CONFIGURATION | WAIT -> WAIT: the host's configuration; it owns the target. */
static void cmd_init(modicas_runtime *rt, const command *c)
{
    apply_config(rt, c);
    rt->owner = c->host;
    rt->state = SYS_WAIT;
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
    post_ack(rt, ACK_INIT_DONE, c, ERR_NONE, NULL);
}

/* WAIT -> RUNNING: no latched fault, no emergency release; the task manager
 * starts the loops, servos on, brakes applied. */
static void cmd_start(modicas_runtime *rt, const command *c)
{
    if (rt->faults) {
        char why[96];
        snprintf(why, sizeof(why), "a fault is latched (%.60s): RESET first", rt->fault_reason);
        post_ack(rt, ACK_CMD_FAIL, c, ERR_FAULT_ACTIVE, why);
        return;
    }
    if (rt->emergency) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_BRAKES,
                 "brakes released in emergency mode: UNLOCK lock before START");
        return;
    }
    /* START with a configuration (the MDL's START_CFG): its task loops. */
    if (c->instance == CMD_INST_START_CFG)
        apply_config(rt, c);
    char why[96] = "";
    if (tasks_start(rt, why, sizeof(why)) != 0) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_HAL, why);
        return;
    }
    memset(rt->brake_release, 0, sizeof(rt->brake_release));
    rt->state = SYS_RUNNING;
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
}

/* RUNNING -> (ramp) -> WAIT: leave_running() once the arm stands. A task
 * the host waits for ends here too: its TSK-DONE says so (before, STOP and
 * EXIT dropped it and the host waited forever; found by the soak). */
static void cmd_stop(modicas_runtime *rt, const command *c)
{
    cmd_kind kind = (cmd_kind)rt->rob.active_kind;
    rt->stop_requested = 1;
    uint32_t seq = tcl_rob_ramp(&rt->rob);
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
    post_task_ended(rt, seq, kind, "stopped (STOP)");
}

/* RUNNING -> (ramp) -> EXIT; CONFIGURATION | WAIT -> EXIT at once. */
static void cmd_exit(modicas_runtime *rt, const command *c)
{
    cmd_kind kind = (cmd_kind)rt->rob.active_kind;
    uint32_t seq = 0;
    rt->exit_requested = 1;
    if (rt->state == SYS_RUNNING) {
        rt->stop_requested = 1;
        seq = tcl_rob_ramp(&rt->rob);
    } else {
        rt->state = SYS_EXIT;
    }
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
    post_task_ended(rt, seq, kind, "stopped (EXIT)");
}

/* RUNNING: the motion ramps to zero, then holds; RUNNING stays. */
static void cmd_abort(modicas_runtime *rt, const command *c)
{
    uint32_t seq = rt->rob.active_wait ? rt->rob.active_seq : 0;
    cmd_kind kind = (cmd_kind)rt->rob.active_kind;
    tcl_rob_ramp(&rt->rob);
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
    post_task_ended(rt, seq, kind, "aborted");
}

/* WAIT: clears a latched recoverable fault (if the drives report none). */
static void cmd_reset(modicas_runtime *rt, const command *c)
{
    int rc = hal_robot_clear_fault(rt->hal);
    if (rc != HAL_OK && rc != HAL_ENOTSUP) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_HAL, hal_strerror(rc));
        return;
    }
    if (rt->faults & FAULT_FATAL) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_FAULT_ACTIVE, "the fault is not recoverable");
        return;
    }
    rt->faults = 0;
    rt->fault_reason[0] = '\0';
    safety_reset(&rt->rob.safety);
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
}

/* WAIT: the emergency mode (brakes released, servos off, 4.3.1) on or off.
 * RUNNING: brakes released or applied; applying one needs the arm at rest;
 * TCL-ROB then holds where the brakes let go. */
static void cmd_unlock(modicas_runtime *rt, const command *c)
{
    int applying = 0;
    for (int i = 0; i < 6; i++)
        if (rt->brake_release[i] && !c->u.unlock.release[i])
            applying = 1;
    if (rt->state == SYS_RUNNING && applying && moving(rt)) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_WRONG_STATE,
                 "UNLOCK: stop the motion (ABORT) before applying brakes");
        return;
    }
    memcpy(rt->brake_release, c->u.unlock.release, sizeof(rt->brake_release));
    if (rt->state == SYS_WAIT)
        rt->emergency = brake_mask(rt) != 0;
    else if (rt->state == SYS_RUNNING)
        tcl_rob_init(&rt->rob, &rt->rob.p, rt->cfg.hold_kp, rt->robot.q);
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
}

/* RUNNING: JVEL, CVEL, PTP, LIN, GVF to TCL-ROB's state manager, with every
 * brake released; a task the host waited for that this one replaces ends
 * with TSK-DONE (SUPERSEDED). */
static void cmd_motion(modicas_runtime *rt, const command *c)
{
    if (!brakes_all_released(rt)) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_BRAKES, "motion needs every brake released (UNLOCK)");
        return;
    }
    if (rt->rob.active_wait && rt->rob.active_seq && rt->rob.active_seq != c->seq)
        post_task_ended(rt, rt->rob.active_seq, (cmd_kind)rt->rob.active_kind,
                        "replaced by a newer command");
    tcl_rob_request(&rt->rob, c);
    post_ack(rt, ACK_CMD_DONE, c, ERR_NONE, NULL);
}

/* RUNNING: TRK, patient tracking (control/trk.h), once it can start: a
 * registration, HPL-NAV running, the patient's marker in the newest frame. */
static void cmd_trk(modicas_runtime *rt, const command *c)
{
    const char *why = NULL;
    if (!rt->nav_reg.has_robot)
        why = "TRK: no registration of the camera to the robot ([nav] registration)";
    else if (!rt->task[TASK_HPL_NAV].running || !rt->nav.supported)
        why = "TRK: HPL-NAV is not running (no navigation system)";
    else if (!rt->nav.frames || !rt->nav.last.body[HAL_NAV_PATIENT].valid)
        why = "TRK: the patient's marker is not in view";
    if (why) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_NOT_AVAILABLE, why);
        return;
    }
    cmd_motion(rt, c);
}

/* TRK's input of this cycle: the registration and HPL-NAV's newest frame of
 * the patient's rigid body. */
static void set_nav_input(modicas_runtime *rt)
{
    trk_input in;
    memset(&in, 0, sizeof(in));
    in.base_T_cam = rt->nav_reg.base_T_cam;
    in.registered = (uint8_t)(rt->nav_reg.has_robot != 0);
    in.running = rt->task[TASK_HPL_NAV].running && rt->nav.supported;
    const hal_nav_body *b = &rt->nav.last.body[HAL_NAV_PATIENT];
    if (rt->nav.frames && rt->nav.last.n_bodies > HAL_NAV_PATIENT && b->valid) {
        kin_quat q = { b->q[0], b->q[1], b->q[2], b->q[3] };
        if (kin_quat_normalize(&q, &q) == KIN_OK) {
            kin_quat_to_rot(&q, &in.cam_T_mp.R);
            memcpy(in.cam_T_mp.p.v, b->p, sizeof(in.cam_T_mp.p.v));
            in.valid = 1;
        }
    }
    in.stamp_ns = rt->nav.last.stamp_ns;
    in.seq = rt->nav.last.seq;
    in.now_ns = rt->robot.stamp_ns;
    tcl_rob_set_nav_input(&rt->rob, &in);
}

/* The comm side (firmware/comm/comm_dds.c) found that the owning host's DDS
 * liveliness lease expired. In RUNNING that is a fault (motion ramps to
 * zero, then WAIT with the brakes on); elsewhere nothing moves, and the
 * owner stays, so the same host may come back. No acknowledgement of its
 * own (raise_fault tells hosts). */
static void on_host_lost(modicas_runtime *rt, const command *c)
{
    if (rt->state == SYS_RUNNING && rt->owner && c->host == rt->owner &&
        !(rt->faults & FAULT_HOST_LOST))
        raise_fault(rt, FAULT_HOST_LOST, "the commanding host was lost (liveliness lease)");
}

/* The comm supervisor (firmware/comm/comm_proc.c) found the comm process
 * dead or stalled. Latched in every state, because the hosts lost their way
 * in; in RUNNING motion ramps to zero and the brakes close, as for a lost
 * host. */
static void on_comm_lost(modicas_runtime *rt)
{
    if (rt->state != SYS_EXIT && !(rt->faults & FAULT_COMM_LOST))
        raise_fault(rt, FAULT_COMM_LOST, "the comm process (DDS, command parser) died or stalled");
}

/* The gates every host command passes, in this order: the state takes it
 * (Fig. 4.6), the host owns the target (GET: anyone), the running state is
 * not ending (GET, EXIT: still taken). 1: take it; 0: refused (acked). */
static int command_admitted(modicas_runtime *rt, const command *c)
{
    if (!cmd_allowed(rt->state, c->kind)) {
        char why[96];
        snprintf(why, sizeof(why), "%s is not accepted in state %s", cmd_name(c->kind),
                 sys_state_name(rt->state));
        post_ack(rt, ACK_CMD_FAIL, c, ERR_WRONG_STATE, why);
        return 0;
    }
    if (rt->owner && c->host != rt->owner && c->kind != CMD_GET) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_NOT_OWNER, "another host initialised this target");
        return 0;
    }
    if ((rt->stop_requested || rt->exit_requested) && c->kind != CMD_GET &&
        c->kind != CMD_EXIT) {
        post_ack(rt, ACK_CMD_FAIL, c, ERR_WRONG_STATE, "the running state is ending");
        return 0;
    }
    return 1;
}

typedef void (*command_fn)(modicas_runtime *rt, const command *c);

/* Who carries out each command of Table 4.1 (NULL: none; never admitted,
 * cmd_allowed() refuses it in every state). */
static const command_fn command_table[CMD__COUNT] = {
    [CMD_ABORT] = cmd_abort, [CMD_CVEL] = cmd_motion, [CMD_EXIT] = cmd_exit,
    [CMD_GET] = do_get,      [CMD_GVF] = cmd_motion,  [CMD_INIT] = cmd_init,
    [CMD_JVEL] = cmd_motion, [CMD_LIN] = cmd_motion,  [CMD_PTP] = cmd_motion,
    [CMD_RESET] = cmd_reset, [CMD_SET] = do_set,      [CMD_START] = cmd_start,
    [CMD_STOP] = cmd_stop,   [CMD_TRK] = cmd_trk,     [CMD_UNLOCK] = cmd_unlock,
};

/* The cycle takes one command (step 5 of the cycle). The parser checked it
 * against the state it saw; the state may have changed since (a fault), so
 * the state is checked again here. */
static void take_command(modicas_runtime *rt, const command *c)
{
    /* Not a host's command: the comm side's signals, through the same queue. */
    if (c->kind == CMD_INTERNAL_HOST_LOST) {
        on_host_lost(rt, c);
        return;
    }
    if (c->kind == CMD_INTERNAL_COMM_LOST) {
        on_comm_lost(rt);
        return;
    }
    rt->last_seq = c->seq;
    if (!command_admitted(rt, c))
        return;
    command_fn fn = (c->kind > CMD_NONE && c->kind < CMD__COUNT) ? command_table[c->kind] : NULL;
    if (fn)
        fn(rt, c);
    else
        post_ack(rt, ACK_CMD_FAIL, c, ERR_DECODE, "unknown command");
}

/* ---- one cycle ------------------------------------------------------------------------------ */

static void check_drives(modicas_runtime *rt)
{
    uint32_t any = 0;
    for (int i = 0; i < 6; i++)
        any |= rt->robot.drive[i];
    if (any & HAL_DRV_WATCHDOG) {
        if (!(rt->faults & FAULT_DRIVE_WATCHDOG))
            raise_fault(rt, FAULT_DRIVE_WATCHDOG, "drive watchdog: set points missed, drive braked");
    }
    if (any & HAL_DRV_FAULT) {
        if (!(rt->faults & FAULT_DRIVE)) {
            char why[64];
            int j = 0;
            while (j < 5 && !(rt->robot.drive[j] & HAL_DRV_FAULT))
                j++;
            snprintf(why, sizeof(why), "drive %s reports a fault", ctl_joint_name(j));
            raise_fault(rt, FAULT_DRIVE, why);
        }
    }
}

/* EXIT reached: servos off, brakes applied, now. The HAL stays open (a
 * snapshot may still be rendered); runtime_close() closes it. */
static void enter_exit(modicas_runtime *rt)
{
    hal_robot_command off;
    memset(&off, 0, sizeof(off));
    if (rt->hal && rt->hal->opened)
        hal_robot_write(rt->hal, &off);
    memset(rt->brake_release, 0, sizeof(rt->brake_release));
    rt->state = SYS_EXIT;
}

int runtime_cycle(modicas_runtime *rt)
{
    RT_ASSERT_STATE(rt, "cycle start");
    if (rt->state == SYS_EXIT) {
        enter_exit(rt);
        return 0;
    }

    /* 1. the scenario's HAND and FAULT lines, before the HAL is read */
    take_sim_events(rt);

    /* 2. read the HAL; on failure the last state stays in rt->robot and
     * the fault stops the motion (the drives brake by their watchdog) */
    int rc = hal_robot_read(rt->hal, &rt->robot);
    if (rc != HAL_OK) {
        if (!(rt->faults & FAULT_HAL_READ))
            raise_fault(rt, FAULT_HAL_READ, "robot read failed");
        if (++rt->read_failures >= RT_READ_FAIL_FATAL && !(rt->faults & FAULT_FATAL)) {
            raise_fault(rt, FAULT_FATAL, "robot read failed repeatedly: the interface is gone");
            rt->state = SYS_EXIT;
        }
    } else {
        rt->read_failures = 0;
    }
    if (pa10_fk_compute(&rt->kin, rt->robot.q, &rt->fk) != KIN_OK) {
        /* Non-finite joint angles from the drives: nothing is trustworthy. */
        raise_fault(rt, FAULT_FATAL | FAULT_HAL_READ, "joint angles not finite");
        rt->state = SYS_EXIT;
    }
    if (rt->state == SYS_RUNNING)
        check_drives(rt);
    nav_check_record(&rt->nav_chk, rt->robot.stamp_ns, rt->robot.q);

    /* 3.-4. the high-priority loops, in priority order, at their rates */
    if (rt->state == SYS_RUNNING) {
        task_loop *tf = &rt->task[TASK_HPL_FTS];
        if (tf->running && rt->tick % tf->divider == 0) {
            tf->cycles++;
            int f = hpl_fts_exec(&rt->fts, rt->hal, &rt->kin, &rt->fk);
            if (f != HPL_FTS_OK && !(rt->faults & FAULT_FTS)) {
                char why[112];
                hpl_fts_describe(&rt->fts, why, sizeof(why));
                raise_fault(rt, FAULT_FTS | FAULT_TASK, why);
            }
        }
        task_loop *tn = &rt->task[TASK_HPL_NAV];
        if (tn->running && rt->tick % tn->divider == 0) {
            tn->cycles++;
            int nr = hpl_nav_exec(&rt->nav, rt->nav_hal, rt->robot.stamp_ns);
            if (nr != 0 && !(rt->faults & FAULT_NAV))
                raise_fault(rt, FAULT_NAV | FAULT_TASK,
                            nr == HPL_NAV_E_TIMEOUT ? "navigation system: no camera frame within the timeout"
                                                    : "navigation system: read failed");
            /* encoder/camera redundancy: off without a [robot] registration */
            if (rt->nav.frames && rt->nav_reg.has_robot &&
                nav_check_frame(&rt->nav_chk, &rt->kin, &rt->nav_reg, &rt->nav.last) == NAV_CHECK_MISMATCH &&
                !(rt->faults & FAULT_NAV_MISMATCH))
                raise_fault(rt, FAULT_NAV_MISMATCH | FAULT_TASK, rt->nav_chk.reason);
        }
    }

    /* 5. commands handed over by the parser; a few per cycle so that a
     * burst cannot stretch one cycle */
    command c;
    for (int k = 0; k < 4 && spsc_pop(&rt->cmd_q, &c); k++) {
        take_command(rt, &c);
        RT_ASSERT_STATE(rt, "after a command");
    }

    /* 6.-7. TCL-ROB and the safety layer */
    double qd_cmd[6] = { 0 };
    rt->last_safety = 0;
    if (rt->state == SYS_RUNNING && rt->task[TASK_TCL_ROB].running) {
        rt->task[TASK_TCL_ROB].cycles++;
        ctl_joint_state js;
        memcpy(js.q, rt->robot.q, sizeof(js.q));
        memcpy(js.qd, rt->robot.qd, sizeof(js.qd));
        uint32_t done = 0;
        uint8_t done_kind = 0;
        /* guidance inputs from HPL-FTS (held at zero when it is not valid) */
        tcl_rob_set_guidance_input(&rt->rob, rt->fts.out.wrench_base, rt->fts.out.switches,
                                   rt->task[TASK_HPL_FTS].running && rt->fts.out.valid);
        set_nav_input(rt);
        rt->last_safety = tcl_rob_exec(&rt->rob, &js, &rt->fk, rt->t, qd_cmd, &done, &done_kind);
        if (rt->rob.ended_seq) {
            /* a task that ended by itself with an error (TRK's stop) */
            command t;
            memset(&t, 0, sizeof(t));
            t.seq = rt->rob.ended_seq;
            t.kind = (cmd_kind)rt->rob.ended_kind;
            post_ack(rt, ACK_TSK_DONE, &t, (cmd_error)rt->rob.ended_code, rt->rob.ended_reason);
        }
        if (rt->rob.nav_fault && !(rt->faults & FAULT_NAV))
            raise_fault(rt, FAULT_NAV | FAULT_TASK, rt->rob.nav_fault);
        if (done) {
            command t;
            memset(&t, 0, sizeof(t));
            t.seq = done;
            t.kind = (cmd_kind)done_kind;
            post_ack(rt, ACK_TSK_DONE, &t, ERR_NONE, NULL);
        }
        if (safety_is_fault(rt->last_safety) && !(rt->faults & FAULT_SAFETY)) {
            char why[128], flags[96];
            safety_flags_str(safety_faults(rt->last_safety), flags, sizeof(flags));
            snprintf(why, sizeof(why), "safety layer: %s", flags);
            raise_fault(rt, FAULT_SAFETY, why);
        }
        /* With any brake applied the arm only holds: nothing to command. */
        if (!brakes_all_released(rt))
            memset(qd_cmd, 0, sizeof(qd_cmd));
        if (rt->stop_requested && tcl_rob_stopped(&rt->rob))
            leave_running(rt);
        else if (rt->faults & (FAULT_DRIVE | FAULT_DRIVE_WATCHDOG | FAULT_HAL_READ))
            leave_running(rt); /* the drive already stopped and braked by itself */
    }

    /* 8. write the HAL: servo-ON and brakes in every command */
    memset(&rt->out, 0, sizeof(rt->out));
    if (rt->state == SYS_RUNNING) {
        rt->out.servo_on = 1;
        memcpy(rt->out.qd, qd_cmd, sizeof(qd_cmd));
        memcpy(rt->out.brake_release, rt->brake_release, sizeof(rt->out.brake_release));
    } else if (rt->state == SYS_WAIT && rt->emergency) {
        memcpy(rt->out.brake_release, rt->brake_release, sizeof(rt->out.brake_release));
    }
    if (rt->state != SYS_WAIT)
        rt->emergency = 0;
    rc = hal_robot_write(rt->hal, &rt->out);
    if (rc != HAL_OK && !(rt->faults & FAULT_HAL_WRITE))
        raise_fault(rt, FAULT_HAL_WRITE, "robot write failed");

    /* 9. publish */
    telemetry_sample s;
    memset(&s, 0, sizeof(s));
    s.tick = rt->tick;
    s.t = rt->t;
    s.state = (uint8_t)rt->state;
    s.substate = (uint8_t)rt->rob.sub;
    s.servo_on = rt->out.servo_on;
    s.brakes_released = brake_mask(rt);
    memcpy(s.q, rt->robot.q, sizeof(s.q));
    memcpy(s.qd, rt->robot.qd, sizeof(s.qd));
    memcpy(s.qd_cmd, rt->out.qd, sizeof(s.qd_cmd));
    memcpy(s.tcp_p, rt->fk.base_T_tcp.p.v, sizeof(s.tcp_p));
    /* the reference of the cycle just computed (its controller time) */
    tcl_rob_reference(&rt->rob, rt->t, s.q, s.tcp_p, s.q_ref, s.tcp_ref);
    kin_quat qq;
    kin_rot_to_quat(&rt->fk.base_T_tcp.R, &qq);
    s.tcp_q[0] = qq.w;
    s.tcp_q[1] = qq.x;
    s.tcp_q[2] = qq.y;
    s.tcp_q[3] = qq.z;
    memcpy(s.wrench, rt->fts.out.wrench_tcp, sizeof(s.wrench));
    memcpy(s.wrench_sensor, rt->fts.out.wrench_sensor, sizeof(s.wrench_sensor));
    s.faults = rt->faults;
    s.safety = rt->last_safety;
    for (int i = 0; i < 6; i++)
        s.drive_bits |= rt->robot.drive[i];
    s.last_seq = rt->last_seq;
    if (rt->rob.sub == ROB_GVF) {
        s.vf_e_pos = rt->rob.ginfo.e_pos;
        s.vf_e_ori = rt->rob.ginfo.e_ori;
        s.gvf_flags = rt->rob.ginfo.flags;
        s.gvf_comp = (uint8_t)(rt->rob.ginfo.comp_pos | (rt->rob.ginfo.comp_ori << 4));
    }
    s.switches = rt->fts.out.switches;
    if (rt->nav.frames > 0) {
        /* HPL-NAV's newest frame, for TEL_NAV (sent when nav_seq changes) */
        const hal_nav_frame *nf = &rt->nav.last;
        s.nav_seq = nf->seq;
        s.nav_frame = nf->frame_number;
        s.nav_stamp = (double)nf->stamp_ns * 1e-9;
        double *pp[3] = { s.robot_p, s.patient_p, s.pointer_p };
        double *qq[3] = { s.robot_q, s.patient_q, s.pointer_q };
        for (int b = 0; b < 3; b++) {
            const hal_nav_body *nb = &nf->body[b];
            s.nav_status[b] = nb->status;
            s.nav_rms[b] = nb->rms;
            if (nb->valid) {
                memcpy(pp[b], nb->p, sizeof(nb->p));
                memcpy(qq[b], nb->q, sizeof(nb->q));
            }
        }
    }
    spsc_push_overwrite(&rt->tel_q, &s);
    snapshot_publish(rt);

    rt->tick++;
    rt->t = (double)rt->tick * rt->dt;
    RT_ASSERT_STATE(rt, "cycle end");
    if (rt->state == SYS_EXIT) {
        enter_exit(rt);
        return 0;
    }
    return 1;
}

void runtime_note_timing(modicas_runtime *rt, double late, double compute, int overran)
{
    rt->late_last = late;
    rt->compute_last = compute;
    if (late > rt->late_max)
        rt->late_max = late;
    if (compute > rt->compute_max)
        rt->compute_max = compute;
    if (overran)
        rt->overruns++;
    if (!overran) {
        rt->overruns_in_row = 0;
        return;
    }
    if (++rt->overruns_in_row >= (uint32_t)rt->cfg.overrun_limit && !(rt->faults & FAULT_OVERRUN))
        raise_fault(rt, FAULT_OVERRUN, "the cycle overran its period repeatedly");
}
