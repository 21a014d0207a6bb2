/*
 * fts_tool.h - the tool's dead load as HPL-FTS compensates it (thesis 5.1:
 * "online gravity compensation ... based on J. Heindl's approach [48]") and
 * the two small files HPL-FTS reads at start-up: the per-tool calibration
 * (written by `modicas calibrate-tool`, docs/fts.md) and the sensor's 6x6
 * calibration matrix.
 *
 * Sign convention (docs/fts.md, both HAL instances): the sensor measures the
 * wrench the TOOL SIDE applies to it, in the sensor frame, the moment about
 * the sensor origin. At rest that is the tool's weight, pointing down:
 *
 *   w_sensor = bias + [ m g_s ; c_s x (m g_s) ] + hand wrench at the sensor
 *
 * with g_s the gravity vector in the sensor frame [m/s^2], m the tool mass
 * [kg] and c_s its centre of mass in the sensor frame [m]. Inertial forces
 * of the tool (m a, from moving the arm) are not modelled: the compensation
 * is static, as Heindl's.
 *
 * Frames: the tool's centre of mass is given in the flange frame (like the
 * [tool] com_mm key); the sensor frame in the flange frame is ee_T_sensor.
 *
 * Files (INI; '#' or ';' start comments; units in the key names):
 *
 *   [tool]                          per-tool calibration
 *   name = drill-guide              (optional, <= 31 characters)
 *   mass_kg = 0.812
 *   com_mm = 1.2 -0.4 74.9          centre of mass, flange frame
 *   bias_n = 0.31 -0.12 0.05        sensor bias at calibration, sensor frame (optional)
 *   bias_nm = 0.001 0.002 -0.0005   (optional, with bias_n)
 *   (further keys written by calibrate-tool - residual_n, residual_nm,
 *    samples, poses, sd_mass_kg, sd_com_mm - are read and ignored)
 *
 *   [sensor]                        6x6 calibration matrix: wrench = C raw
 *   row1 = c11 c12 c13 c14 c15 c16
 *   ...
 *   row6 = c61 ... c66
 *
 * Parsing and formatting work on strings (pure, usable by the host tools);
 * fts_*_load_file() read a file into a stack buffer at start-up (not
 * real-time). Every function that can fail returns an fts_tool_status and,
 * where it takes one, a message "name:line: what is wrong" in err.
 */
#ifndef MODICAS_FTS_TOOL_H
#define MODICAS_FTS_TOOL_H

#include <stddef.h>

#include "kin/kin_math.h"
#include "kin/pa10_kin.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FTS_TOOL_NAME_LEN 32
#define FTS_FILE_MAX 8192       /* longest file read [bytes] */
#define FTS_TOOL_MASS_MAX 20.0  /* [kg], the range of the [tool] mass_kg key */

enum fts_tool_status {
    FTS_TOOL_OK = 0,
    FTS_TOOL_EINVAL = -1,       /* bad argument or value */
    FTS_TOOL_EPARSE = -2,       /* syntax error, unknown key, missing key */
    FTS_TOOL_EIO = -3,          /* cannot read the file, or it is too long */
    FTS_TOOL_ESPACE = -4        /* output buffer too small */
};

typedef struct {
    char name[FTS_TOOL_NAME_LEN];
    double mass;                /* [kg] >= 0 */
    double com[3];              /* centre of mass, flange frame [m] */
    double bias[6];             /* sensor bias at calibration [N, N m], sensor frame */
    int has_bias;               /* bias[] is a measured value */
} fts_tool;

/* A tool without load: mass 0, no bias. */
void fts_tool_zero(fts_tool *t);

/* Gravity vector in the sensor frame, g_s = (base_R_ee ee_R_sensor)^T g_base. */
void fts_gravity_in_sensor(const kin_mat3 *base_R_ee, const kin_pose *ee_T_sensor,
                           const double g_base[3], double g_s[3]);

/* Centre of mass in the sensor frame: c_s = ee_R_s^T (c_ee - ee_p_s). */
void fts_tool_com_sensor(const fts_tool *t, const kin_pose *ee_T_sensor, double c_s[3]);

/* The tool's static load on the sensor, [m g_s ; c_s x m g_s] (sensor frame,
 * moment about the sensor origin), without the bias. */
void fts_tool_load(double mass, const double c_s[3], const double g_s[3], double w[6]);

/* INI text of the tool file (see the header). FTS_TOOL_OK, FTS_TOOL_EINVAL
 * (non-finite values, a name with ';', '#' or a line break), FTS_TOOL_ESPACE
 * (buf then holds a truncated text). `extra` (may be NULL) is appended
 * verbatim at the end (further keys, one per line). */
int fts_tool_format(const fts_tool *t, const char *extra, char *buf, size_t len);
/* Parses a tool file's text. name: for messages. FTS_TOOL_OK,
 * FTS_TOOL_EPARSE, FTS_TOOL_EINVAL (mass outside [0, 20] kg, non-finite).
 * t is written only on success. */
int fts_tool_parse(const char *text, const char *name, fts_tool *t, char *err, size_t errlen);
int fts_tool_load_file(const char *path, fts_tool *t, char *err, size_t errlen);

/* Parses the sensor calibration matrix ([sensor] row1..row6, all six
 * required). FTS_TOOL_OK, FTS_TOOL_EPARSE, FTS_TOOL_EINVAL (non-finite,
 * singular: |det C| < 1e-12). C is written only on success. */
int fts_calib_parse(const char *text, const char *name, double C[6][6], char *err, size_t errlen);
int fts_calib_load_file(const char *path, double C[6][6], char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
