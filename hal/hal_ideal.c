/*
 * hal_ideal.c - the `ideal` HAL instance: a kinematic integrator.
 *
 * What it is for: the fastest tests and the compute-time benchmarks. The arm
 * follows its velocity set points exactly (q += qd * dt per sim_step), within
 * the joint ranges of the data sheet; it keeps the PA10's semantics: servo-ON
 * and brakes in every command, a joint moves only with the servo on and its
 * brake released, and the drive watchdog stops and brakes after
 * HAL_WATCHDOG_CYCLES control periods without a command.
 *
 * The force/torque sensor reports, with the sign convention of both
 * simulated sensors (docs/fts.md), raw = the wrench the tool side applies
 * to the sensor, in the sensor frame, the moment about the sensor origin,
 * [N, N m] (calibration identity): the static weight of the tool
 * (hal_options tool_mass at tool_com, flange frame; g = 9.81 m/s^2 down the
 * base z, as in the MuJoCo model; no inertial terms: this arm has no
 * dynamics) plus the hand's wrench (HAL_HAND_WRENCH) moved from the TCP to
 * the sensor. So the controller's gravity compensation sees the tool it is
 * configured for, as on the plant (a weightless ideal tool turned the
 * configured mass into a phantom push whenever the flange turned away from
 * the pose of the tare). The geometry is the MuJoCo model's default tool:
 * sensor origin 30 mm, TCP 100 mm along the flange z, axes parallel to the
 * flange (the defaults of [fts] sensor_mm and [tool] tcp_mm), so that
 * guidance can be tested without physics and both instances read alike. The enabling
 * switches come with every sample (hal_hand.switch_pressed). There is no
 * navigation system: nav_read is not supported (the selector warns).
 *
 * State: one static instance (the Zephyr "data" block); nothing allocates.
 */
#include <math.h>
#include <string.h>

#include "hal.h"
#include "hal_registry.h"
#include "pa10_kin.h"

static const double ideal_limit_deg[HAL_NJ] = HAL_PA10_RANGE_DEG;
/* the model's default tool (sim_hal/models/pa10_6c.xml), along the flange z [m] */
static const double ideal_sensor_z = 0.03, ideal_tcp_z = 0.10;

typedef struct {
    double q[HAL_NJ], qd[HAL_NJ];
    hal_robot_command cmd;
    int missed;                 /* control periods without a write */
    int wrote;                  /* a write arrived since the last step */
    uint32_t latched;           /* HAL_DRV_WATCHDOG / HAL_DRV_FAULT */
    double t;                   /* plant time [s] */
    hal_hand hand;
    uint32_t fts_seq, fts_seq_read;
    int inject_read_errors;     /* reads still to fail */
    int inject_fts_stale;       /* periods still without a new FT sample */
    int inject_fts_nan;
    int inject_lost_writes;     /* writes still to lose */
    int inject_fault_joint;     /* -1: none */
    pa10_kin_params kin;
    double tool_mass;           /* [kg] */
    double tool_com[3];         /* [m] flange frame */
} ideal_data;

static ideal_data ideal_state;

static int ideal_open(hal_instance *inst, const hal_options *opt)
{
    ideal_data *d = inst->data;
    memset(d, 0, sizeof(*d));
    for (int i = 0; i < HAL_NJ; i++) {
        if (!isfinite(opt->q0[i]))
            return HAL_EINVAL;
        d->q[i] = opt->q0[i];
    }
    if (!(opt->tool_mass >= 0.0) || !isfinite(opt->tool_mass))
        return HAL_EINVAL;
    for (int i = 0; i < 3; i++)
        if (!isfinite(opt->tool_com[i]))
            return HAL_EINVAL;
    d->tool_mass = opt->tool_mass;
    memcpy(d->tool_com, opt->tool_com, sizeof(d->tool_com));
    pa10_kin_params_default(&d->kin);
    d->inject_fault_joint = -1;
    return HAL_OK;
}

static void ideal_close(hal_instance *inst)
{
    ideal_data *d = inst->data;
    d->cmd.servo_on = 0;
    memset(d->cmd.brake_release, 0, sizeof(d->cmd.brake_release));
}

static int ideal_robot_read(hal_instance *inst, hal_robot_state *st)
{
    ideal_data *d = inst->data;
    if (d->inject_read_errors > 0) {
        d->inject_read_errors--;
        return HAL_EIO;
    }
    memset(st, 0, sizeof(*st));
    for (int i = 0; i < HAL_NJ; i++) {
        st->q[i] = d->q[i];
        st->qd[i] = d->qd[i];
        /* the fault bit belongs to the joint that has it; the stop (servo
         * off, brakes) to all of them */
        uint32_t bits = d->latched & ~(uint32_t)HAL_DRV_FAULT;
        if (d->cmd.servo_on && !d->latched)
            bits |= HAL_DRV_SERVO_ON;
        if (!d->cmd.brake_release[i] || d->latched)
            bits |= HAL_DRV_BRAKE_ON;
        if (fabs(d->q[i]) >= ideal_limit_deg[i] * M_PI / 180.0)
            bits |= HAL_DRV_LIMIT;
        if (i == d->inject_fault_joint)
            bits |= HAL_DRV_FAULT;
        st->drive[i] = bits;
    }
    st->stamp_ns = (uint64_t)llround(d->t * 1e9);
    return HAL_OK;
}

static int ideal_robot_write(hal_instance *inst, const hal_robot_command *c)
{
    ideal_data *d = inst->data;
    if (d->inject_lost_writes > 0) {
        d->inject_lost_writes--;
        return HAL_OK; /* lost on the way: the drive never sees it */
    }
    d->cmd = *c;
    d->wrote = 1;
    return HAL_OK;
}

static int ideal_clear_fault(hal_instance *inst)
{
    ideal_data *d = inst->data;
    d->latched = 0;
    d->missed = 0;
    d->inject_fault_joint = -1;
    return HAL_OK;
}

static int ideal_sim_step(hal_instance *inst, double dt)
{
    ideal_data *d = inst->data;
    /* The drive's watchdog: the PA10 stops and brakes after 3 missed cycles. */
    if (d->wrote) {
        d->missed = 0;
    } else if (++d->missed >= HAL_WATCHDOG_CYCLES) {
        d->latched |= HAL_DRV_WATCHDOG;
    }
    d->wrote = 0;
    for (int i = 0; i < HAL_NJ; i++) {
        int moves = d->cmd.servo_on && d->cmd.brake_release[i] && !d->latched;
        double v = moves ? d->cmd.qd[i] : 0.0;
        double lim = ideal_limit_deg[i] * M_PI / 180.0;
        double qn = d->q[i] + v * dt;
        if (qn > lim) { qn = lim; v = 0.0; }
        if (qn < -lim) { qn = -lim; v = 0.0; }
        d->q[i] = qn;
        d->qd[i] = v;
    }
    d->t += dt;
    if (d->inject_fts_stale > 0)
        d->inject_fts_stale--;
    else
        d->fts_seq++;
    return HAL_OK;
}

static int ideal_fts_read(hal_instance *inst, hal_fts_sample *s)
{
    ideal_data *d = inst->data;
    memset(s, 0, sizeof(*s));
    s->seq = d->fts_seq;
    s->stamp_ns = (uint64_t)llround(d->t * 1e9);
    s->switches = d->hand.switch_pressed;
    /* the flange's orientation, only when a weight or a hand needs it */
    const int hand = d->hand.mode == HAL_HAND_WRENCH;
    pa10_fk fk;
    if ((d->tool_mass > 0.0 || hand) && pa10_fk_compute(&d->kin, d->q, &fk) != KIN_OK)
        return HAL_EIO;
    const kin_mat3 *R = &fk.base_T_ee.R;
    if (d->tool_mass > 0.0) {
        /* the tool's weight m g (base -z) at its centre of mass, in the
         * sensor (= flange) axes; moment about the sensor origin */
        const kin_vec3 w = { { 0.0, 0.0, -d->tool_mass * 9.81 } };
        const kin_vec3 c = { { d->tool_com[0], d->tool_com[1], d->tool_com[2] - ideal_sensor_z } };
        kin_vec3 fw, mw;
        kin_m3_mul_tv(R, &w, &fw);
        kin_v3_cross(&c, &fw, &mw);
        for (int i = 0; i < 3; i++) {
            s->raw[i] = fw.v[i];
            s->raw[i + 3] = mw.v[i];
        }
    }
    if (hand) {
        /* the base-frame hand wrench at the TCP, seen by the sensor: the
         * moment about the sensor origin (T + r x F, r from the sensor to
         * the TCP), both rotated into the sensor (= flange) axes */
        kin_vec3 f = { { d->hand.wrench[0], d->hand.wrench[1], d->hand.wrench[2] } };
        kin_vec3 m = { { d->hand.wrench[3], d->hand.wrench[4], d->hand.wrench[5] } };
        kin_vec3 z = { { R->m[0][2], R->m[1][2], R->m[2][2] } }, r, rxf, ms, fl, ml;
        kin_v3_scale(&z, ideal_tcp_z - ideal_sensor_z, &r);
        kin_v3_cross(&r, &f, &rxf);
        kin_v3_add(&m, &rxf, &ms);
        kin_m3_mul_tv(R, &f, &fl);
        kin_m3_mul_tv(R, &ms, &ml);
        for (int i = 0; i < 3; i++) {
            s->raw[i] += fl.v[i];
            s->raw[i + 3] += ml.v[i];
        }
    }
    if (d->inject_fts_nan) {
        d->inject_fts_nan = 0;
        s->raw[0] = NAN;
    }
    s->status = HAL_FTS_VALID;
    int fresh = d->fts_seq != d->fts_seq_read;
    d->fts_seq_read = d->fts_seq;
    if (!fresh) {
        s->status |= HAL_FTS_STALE;
        return HAL_ENODATA;
    }
    return HAL_OK;
}

static int ideal_set_hand(hal_instance *inst, const hal_hand *h)
{
    ideal_data *d = inst->data;
    d->hand = *h;
    return HAL_OK;
}

static int ideal_true_wrench(hal_instance *inst, double w[6])
{
    ideal_data *d = inst->data;
    for (int i = 0; i < 6; i++)
        w[i] = d->hand.mode == HAL_HAND_WRENCH ? d->hand.wrench[i] : 0.0;
    return HAL_OK;
}

static int ideal_inject(hal_instance *inst, hal_inject_kind kind, int arg)
{
    ideal_data *d = inst->data;
    switch (kind) {
    case HAL_INJECT_DRIVE_FAULT:
        if (arg < 0 || arg >= HAL_NJ)
            return HAL_EINVAL;
        d->inject_fault_joint = arg;
        d->latched |= HAL_DRV_FAULT; /* the drive stops and brakes */
        return HAL_OK;
    case HAL_INJECT_READ_ERROR: d->inject_read_errors = arg; return HAL_OK;
    case HAL_INJECT_FTS_STALE: d->inject_fts_stale = arg; return HAL_OK;
    case HAL_INJECT_FTS_NAN: d->inject_fts_nan = 1; return HAL_OK;
    case HAL_INJECT_STOP_WRITES: d->inject_lost_writes = arg; return HAL_OK;
    default: return HAL_EINVAL;
    }
}

static const hal_api ideal_api = {
    .open = ideal_open,
    .close = ideal_close,
    .robot_read = ideal_robot_read,
    .robot_write = ideal_robot_write,
    .robot_clear_fault = ideal_clear_fault,
    .fts_read = ideal_fts_read,
    .nav_read = NULL,
    .sim_step = ideal_sim_step,
    .sim_set_hand = ideal_set_hand,
    .sim_true_wrench = ideal_true_wrench,
    .render_png = NULL,
    .sim_inject = ideal_inject,
};

static hal_instance ideal_instance = {
    .name = "ideal",
    .description = "kinematic integrator (q += qd dt), for the fastest tests",
    .caps = HAL_CAP_ROBOT | HAL_CAP_FTS | HAL_CAP_SIM,
    .api = &ideal_api,
    .data = &ideal_state,
    .opened = 0,
};

HAL_INSTANCE_REGISTER(ideal, ideal_instance);
