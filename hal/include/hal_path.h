/*
 * hal_path.h - where a program finds the loadable HAL modules and the plant's
 * models, relative to its own executable (no path of the source tree is
 * built into a binary).
 *
 *   modules: $MODICAS_HAL_DIR, else <exe dir>/../lib/modicas
 *            (build/lib/modicas/ in the build tree, /usr/lib/modicas/ installed)
 *   models:  $MODICAS_MODEL_DIR, else <exe dir>/../share/modicas/models
 *            (build/share/modicas/models/, /usr/share/modicas/models/)
 *
 * <exe dir> is the directory of /proc/self/exe (symbolic links resolved);
 * a leading "../" is applied to it as text (/usr/bin/../lib -> /usr/lib).
 * An empty variable counts as unset. The directories need not exist: the
 * caller opens what it needs and reports the path it tried. `[hal] model`
 * (hal_options.model_path) still names a model file directly.
 *
 * Not real-time (reads /proc and the environment); no state, no allocation.
 * Each returns 0 with the NUL-terminated path in buf, or -1 (buf too small,
 * /proc/self/exe unreadable) with why in err (err may be NULL).
 */
#ifndef MODICAS_HAL_PATH_H
#define MODICAS_HAL_PATH_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The directory of the running executable, without a trailing '/'. */
int hal_path_exe_dir(char *buf, size_t len, char *err, size_t errlen);
/* The module directory (see above). */
int hal_path_module_dir(char *buf, size_t len, char *err, size_t errlen);
/* The model directory (see above). */
int hal_path_model_dir(char *buf, size_t len, char *err, size_t errlen);
/* <model directory>/file. */
int hal_path_model(const char *file, char *buf, size_t len, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
