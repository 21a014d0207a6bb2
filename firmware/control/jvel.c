/*
 * jvel.c - joint velocity controller (thesis 4.5.1). See jvel.h.
 */
#include "control/jvel.h"

#include <math.h>
#include <string.h>

#include "control/safety.h"

int jvel_check(const ctl_params *p, const double qd[CTL_NJ], char *why, size_t why_len)
{
    if (!p || !qd)
        return ctl_reject(why, why_len, CTL_E_INVAL, "JVEL: missing argument");
    for (int i = 0; i < CTL_NJ; i++)
        if (!isfinite(qd[i]))
            return ctl_reject(why, why_len, CTL_E_NOT_FINITE,
                              "JVEL: joint %s velocity is not finite", ctl_joint_name(i));
    for (int i = 0; i < CTL_NJ; i++)
        if (fabs(qd[i]) > p->qd_max[i])
            return ctl_reject(why, why_len, CTL_E_VEL_LIMIT,
                              "JVEL: joint %s velocity %.2f deg/s above its limit %.2f deg/s",
                              ctl_joint_name(i), qd[i] / CTL_DEG, p->qd_max[i] / CTL_DEG);
    return CTL_OK;
}

void jvel_start(jvel_state *s, const double qd[CTL_NJ])
{
    memcpy(s->qd_set, qd, sizeof s->qd_set);
    memcpy(s->qd_last, qd, sizeof s->qd_last);
    s->t_set = 0.0;
    s->stale = 0;
}

void jvel_set(jvel_state *s, const double qd[CTL_NJ], double t)
{
    memcpy(s->qd_set, qd, sizeof s->qd_set);
    s->t_set = t;
}

int jvel_is_stale(const jvel_state *s)
{
    return s->stale;
}

int jvel_step(jvel_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
              double qd_cmd[CTL_NJ], int *done)
{
    *done = 0;
    if (!ctl_finite(js->q, CTL_NJ) || !isfinite(t)) {
        memset(qd_cmd, 0, CTL_NJ * sizeof qd_cmd[0]);
        memset(s->qd_last, 0, sizeof s->qd_last);
        return CTL_E_NOT_FINITE;
    }
    double v[CTL_NJ];
    if (t - s->t_set > p->cmd_timeout) {
        /* Lost host: ramp the last output, not the set point, so the ramp
         * starts where the arm is and never steps up first. */
        s->stale = 1;
        safety_ramp_to_zero(p, s->qd_last, v);
    } else {
        s->stale = 0;
        memcpy(v, s->qd_set, sizeof v);
    }
    /* Fig. 4.12: the position limits are checked before forwarding. */
    safety_joint_limit_brake(p, js->q, v, v);
    memcpy(s->qd_last, v, sizeof v);
    memcpy(qd_cmd, v, sizeof v);
    return CTL_OK;
}
