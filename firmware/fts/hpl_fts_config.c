/*
 * hpl_fts_config.c - see hpl_fts_config.h.
 */
#include "hpl_fts_config.h"

#include <stdio.h>
#include <string.h>

int hpl_fts_params_from_config(const modicas_config *cfg, double period, hpl_fts_params *p,
                               char *err, size_t errlen)
{
    char why[256];
    hpl_fts_params_default(p, period);
    if (cfg->fts_calib_file[0] &&
        fts_calib_load_file(cfg->fts_calib_file, p->calib, why, sizeof(why)) != FTS_TOOL_OK) {
        snprintf(err, errlen, "[fts] calibration_file: %s", why);
        return -1;
    }
    kin_pose_from_xyz_rpy(cfg->fts_sensor[0], cfg->fts_sensor[1], cfg->fts_sensor[2],
                          cfg->fts_sensor[3], cfg->fts_sensor[4], cfg->fts_sensor[5], &p->ee_T_sensor);
    fts_tool_zero(&p->tool);
    if (cfg->fts_tool_file[0]) {
        if (fts_tool_load_file(cfg->fts_tool_file, &p->tool, why, sizeof(why)) != FTS_TOOL_OK) {
            snprintf(err, errlen, "[fts] tool_file: %s", why);
            return -1;
        }
    } else {
        snprintf(p->tool.name, sizeof(p->tool.name), "config");
        p->tool.mass = cfg->tool_mass;
        memcpy(p->tool.com, cfg->tool_com, sizeof(p->tool.com));
    }
    p->mean_samples = cfg->fts_mean_samples;
    p->filter_order = cfg->fts_filter_order;
    p->cutoff_hz = cfg->fts_cutoff_hz;
    p->tare_s = cfg->fts_tare_time;
    p->bias_tau_s = cfg->fts_bias_tau;
    p->bias_gate_f = cfg->fts_bias_gate_f;
    p->bias_gate_t = cfg->fts_bias_gate_t;
    p->overload_f = cfg->fts_overload_f;
    p->overload_t = cfg->fts_overload_t;
    p->range_f = cfg->fts_range_f;
    p->range_t = cfg->fts_range_t;
    p->stale_s = cfg->fts_stale_time;
    if (hpl_fts_params_check(p, why, sizeof(why)) != HPL_FTS_OK) {
        snprintf(err, errlen, "[fts] %s", why);
        return -1;
    }
    return 0;
}
