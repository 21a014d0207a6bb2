/*
 * hpl_fts_config.h - HPL-FTS's parameters from modicasd's configuration
 * ([fts], [tool], the loop rate) and the two files it names: the sensor's
 * calibration matrix ([fts] calibration_file) and the per-tool calibration
 * ([fts] tool_file, written by `modicas calibrate-tool`; it replaces
 * [tool] mass_kg / com_mm for the compensation and gives the start bias).
 *
 * Start-up only (reads files); never called by the cycle.
 */
#ifndef MODICAS_HPL_FTS_CONFIG_H
#define MODICAS_HPL_FTS_CONFIG_H

#include <stddef.h>

#include "core/config.h"
#include "hpl_fts.h"

#ifdef __cplusplus
extern "C" {
#endif

/* period: HPL-FTS's period [s] (control period x [loops] hpl_fts_divider).
 * Returns 0, or -1 with "what: why" in err (a file that cannot be read or
 * parsed, or parameters hpl_fts_params_check() refuses). */
int hpl_fts_params_from_config(const modicas_config *cfg, double period, hpl_fts_params *p,
                               char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
