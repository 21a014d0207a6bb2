/*
 * hal_path.c - the module and model directories relative to the executable
 * (see hal_path.h).
 */
#include "hal_path.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int fail(char *err, size_t errlen, const char *fmt, ...)
{
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return -1;
}

int hal_path_exe_dir(char *buf, size_t len, char *err, size_t errlen)
{
    if (!buf || len < 2)
        return fail(err, errlen, "no room for the executable's directory");
    ssize_t n = readlink("/proc/self/exe", buf, len - 1);
    if (n < 0)
        return fail(err, errlen, "/proc/self/exe: %s", strerror(errno));
    if ((size_t)n >= len - 1)
        return fail(err, errlen, "/proc/self/exe: path longer than %zu bytes", len - 2);
    buf[n] = '\0';
    char *slash = strrchr(buf, '/');
    if (!slash)
        return fail(err, errlen, "/proc/self/exe: '%s' is not an absolute path", buf);
    if (slash == buf)
        slash[1] = '\0'; /* the executable is in / */
    else
        *slash = '\0';
    return 0;
}

/* $var if set and not empty, else <exe dir>/rel. */
static int env_or_exe_rel(const char *var, const char *rel, char *buf, size_t len, char *err,
                          size_t errlen)
{
    const char *e = getenv(var);
    if (e && *e) {
        if (strlen(e) >= len)
            return fail(err, errlen, "$%s is longer than %zu bytes", var, len - 1);
        strcpy(buf, e);
        return 0;
    }
    if (hal_path_exe_dir(buf, len, err, errlen) != 0)
        return -1;
    /* "../" goes up from the executable's directory here, so that the path
     * reads /usr/lib/modicas, not /usr/bin/../lib/modicas */
    while (strncmp(rel, "../", 3) == 0) {
        char *slash = strrchr(buf, '/');
        if (!slash || slash == buf)
            break; /* at the root: keep the rest as it is */
        *slash = '\0';
        rel += 3;
    }
    size_t used = strlen(buf);
    if (used + 1 + strlen(rel) >= len)
        return fail(err, errlen, "the path %s/%s is longer than %zu bytes", buf, rel, len - 1);
    buf[used] = '/';
    strcpy(buf + used + 1, rel);
    return 0;
}

int hal_path_module_dir(char *buf, size_t len, char *err, size_t errlen)
{
    return env_or_exe_rel("MODICAS_HAL_DIR", "../lib/modicas", buf, len, err, errlen);
}

int hal_path_model_dir(char *buf, size_t len, char *err, size_t errlen)
{
    return env_or_exe_rel("MODICAS_MODEL_DIR", "../share/modicas/models", buf, len, err, errlen);
}

int hal_path_model(const char *file, char *buf, size_t len, char *err, size_t errlen)
{
    if (!file || !*file)
        return fail(err, errlen, "no model file name");
    if (hal_path_model_dir(buf, len, err, errlen) != 0)
        return -1;
    size_t used = strlen(buf);
    if (used + 1 + strlen(file) >= len)
        return fail(err, errlen, "the path %s/%s is longer than %zu bytes", buf, file, len - 1);
    buf[used] = '/';
    strcpy(buf + used + 1, file);
    return 0;
}
