/*
 * hal.c - the HAL's public wrappers and the selector (thesis 4.4).
 * See hal.h. The wrappers check arguments and state, then call the slot;
 * a NULL optional slot answers HAL_ENOTSUP.
 */
#include "hal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hal_path.h"
#include "hal_registry.h"

void hal_options_default(hal_options *o)
{
    memset(o, 0, sizeof(*o));
    o->control_period = 0.001;
    o->seed = 1;
    o->fts_noise_sigma = 0.0;
    o->fts_bias_drift = 0.0;
    o->nav_rate_hz = 60.0;
    o->nav_noise_sigma = 0.0;      /* the plant's: no noise unless asked ([sim] nav_noise_mm) */
    o->nav_latency = 0.0;
    o->tool_mass = 0.0;
}

static int valid_name(const char *s)
{
    size_t n = s ? strlen(s) : 0;
    if (n < 1 || n > 31)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= '0' && s[i] <= '9') || s[i] == '_'))
            return 0;
    return 1;
}

int hal_lookup(const char *name, hal_instance **out, char *err, size_t errlen)
{
    char why[512];
    if (!err || !errlen) {
        err = why;
        errlen = sizeof why;
    }
    err[0] = '\0';
    *out = NULL;
    if (!valid_name(name)) {
        snprintf(err, errlen, "'%s' is not a HAL name ([a-z0-9_], 1..31 characters)",
                 name ? name : "");
        return HAL_EINVAL;
    }
    size_t n;
    hal_instance *const *list = hal_registry_linked(&n);
    for (size_t i = 0; i < n; i++)
        if (strcmp(list[i]->name, name) == 0) {
            *out = list[i];
            return HAL_OK;
        }
    char dir[448], path[512];
    if (hal_path_module_dir(dir, sizeof dir, err, errlen) != 0)
        return HAL_ENOENT;
    if ((size_t)snprintf(path, sizeof path, "%s/hal_%s.so", dir, name) >= sizeof path) {
        snprintf(err, errlen, "module path %s/hal_%s.so too long", dir, name);
        return HAL_ENOENT;
    }
    int rc = hal_module_load(path, name, out, err, errlen);
    if (rc == HAL_ENOENT)
        snprintf(err, errlen, "no HAL instance '%s' is linked in, and there is no module %s "
                 "(module directory: $MODICAS_HAL_DIR, else <exe dir>/../lib/modicas)", name, path);
    return rc;
}

hal_instance *hal_find(const char *name)
{
    hal_instance *h;
    return hal_lookup(name, &h, NULL, 0) == HAL_OK ? h : NULL;
}

const char *const *hal_names(void)
{
    static const char *names[16];
    size_t n, k = 0;
    hal_instance *const *list = hal_registry_linked(&n);
    for (size_t i = 0; i < n && k < 15; i++)
        names[k++] = list[i]->name;
    names[k] = NULL;
    return names;
}

int hal_missing_services(const hal_instance *inst, char *buf, int buflen)
{
    struct { const void *slot; const char *what; } s[] = {
        { (const void *)inst->api->robot_read, "robot: read joint state" },
        { (const void *)inst->api->robot_write, "robot: write set points" },
        { (const void *)inst->api->robot_clear_fault, "robot: clear drive faults" },
        { (const void *)inst->api->fts_read, "force/torque sensor" },
        { (const void *)inst->api->nav_read, "navigation system" },
        { (const void *)inst->api->sim_step, "simulated plant stepping" },
        { (const void *)inst->api->sim_set_hand, "simulated hand" },
        { (const void *)inst->api->render_png, "offscreen rendering" },
    };
    int count = 0, used = 0;
    if (buf && buflen > 0)
        buf[0] = '\0';
    for (size_t i = 0; i < sizeof(s) / sizeof(s[0]); i++) {
        if (s[i].slot)
            continue;
        count++;
        if (buf && used < buflen) {
            int w = snprintf(buf + used, (size_t)(buflen - used),
                             "hal '%s': service not supported: %s\n", inst->name, s[i].what);
            if (w > 0)
                used += w;
        }
    }
    return count;
}

int hal_open(hal_instance *inst, const hal_options *opt)
{
    if (!inst || !opt)
        return HAL_EINVAL;
    if (inst->opened)
        return HAL_ESTATE;
    int rc = inst->api->open(inst, opt);
    if (rc == HAL_OK)
        inst->opened = 1;
    return rc;
}

void hal_close(hal_instance *inst)
{
    if (!inst || !inst->opened)
        return;
    inst->api->close(inst);
    inst->opened = 0;
}

#define HAL_CALL(inst, slot, ...)                        \
    do {                                                 \
        if (!(inst))                                     \
            return HAL_EINVAL;                           \
        if (!(inst)->api->slot)                          \
            return HAL_ENOTSUP;                          \
        if (!(inst)->opened)                             \
            return HAL_ESTATE;                           \
        return (inst)->api->slot((inst), __VA_ARGS__);   \
    } while (0)

int hal_robot_read(hal_instance *inst, hal_robot_state *st)
{
    HAL_CALL(inst, robot_read, st);
}

int hal_robot_write(hal_instance *inst, const hal_robot_command *c)
{
    for (int i = 0; i < HAL_NJ; i++)
        if (!isfinite(c->qd[i]))
            return HAL_EINVAL;
    HAL_CALL(inst, robot_write, c);
}

int hal_robot_clear_fault(hal_instance *inst)
{
    if (!inst)
        return HAL_EINVAL;
    if (!inst->api->robot_clear_fault)
        return HAL_ENOTSUP;
    if (!inst->opened)
        return HAL_ESTATE;
    return inst->api->robot_clear_fault(inst);
}

int hal_fts_read(hal_instance *inst, hal_fts_sample *s)
{
    HAL_CALL(inst, fts_read, s);
}

int hal_nav_read(hal_instance *inst, hal_nav_frame *f)
{
    HAL_CALL(inst, nav_read, f);
}

int hal_sim_step(hal_instance *inst, double dt)
{
    if (!(dt > 0.0) || !isfinite(dt))
        return HAL_EINVAL;
    HAL_CALL(inst, sim_step, dt);
}

int hal_sim_set_hand(hal_instance *inst, const hal_hand *h)
{
    HAL_CALL(inst, sim_set_hand, h);
}

int hal_sim_true_wrench(hal_instance *inst, double w[6])
{
    HAL_CALL(inst, sim_true_wrench, w);
}

int hal_render_png(hal_instance *inst, const char *path, int w, int h)
{
    HAL_CALL(inst, render_png, path, w, h);
}

int hal_sim_inject(hal_instance *inst, hal_inject_kind kind, int arg)
{
    HAL_CALL(inst, sim_inject, kind, arg);
}

int hal_sim_patient(hal_instance *inst, const hal_patient_cmd *c)
{
    HAL_CALL(inst, sim_patient, c);
}

int hal_sim_set_pointer(hal_instance *inst, const double p[3], const double q[4])
{
    HAL_CALL(inst, sim_set_pointer, p, q);
}

const char *hal_strerror(int status)
{
    switch (status) {
    case HAL_OK: return "ok";
    case HAL_ENOTSUP: return "service not supported by this HAL instance";
    case HAL_EINVAL: return "invalid argument";
    case HAL_EIO: return "device input/output error";
    case HAL_ESTATE: return "HAL instance not open (or already open)";
    case HAL_ENODATA: return "no new data";
    case HAL_ENOENT: return "no such HAL instance or module";
    case HAL_EMODULE: return "the HAL module cannot be used";
    default: return "unknown HAL error";
    }
}
