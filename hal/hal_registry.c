/*
 * hal_registry.c - the instances linked into the program (the linker
 * section "modicas_hal") and the loader of HAL modules (see hal_registry.h).
 * It names no instance.
 */
#include "hal_registry.h"

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* The linker defines these for a section whose name is a C identifier when
 * some object has it; weak, so that a program with no instance links too
 * (both are then 0). Hidden: a module's own are not the program's. */
extern hal_instance *const __start_modicas_hal[] __attribute__((weak, visibility("hidden")));
extern hal_instance *const __stop_modicas_hal[] __attribute__((weak, visibility("hidden")));

hal_instance *const *hal_registry_linked(size_t *n)
{
    static hal_instance *const none[1] = { NULL };
    hal_instance *const *first = __start_modicas_hal, *const *end = __stop_modicas_hal;
    if (!first || !end || end <= first) {
        *n = 0;
        return none;
    }
    *n = (size_t)(end - first);
    return first;
}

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

static int name_ok(const char *s)
{
    if (!s)
        return 0;
    size_t n = strlen(s);
    if (n < 1 || n > 31)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= '0' && s[i] <= '9') || s[i] == '_'))
            return 0;
    return 1;
}

int hal_registry_check(hal_instance *const *list, size_t n, char *err, size_t errlen)
{
    for (size_t i = 0; i < n; i++) {
        const hal_instance *h = list[i];
        if (!h)
            return fail(err, errlen, "entry %zu is NULL", i);
        if (!name_ok(h->name))
            return fail(err, errlen, "entry %zu: '%s' is not a HAL name ([a-z0-9_], 1..31)", i,
                        h->name ? h->name : "(null)");
        if (!h->api || !h->api->open || !h->api->close)
            return fail(err, errlen, "hal '%s': no api, or no open/close slot", h->name);
        for (size_t j = 0; j < i; j++)
            if (strcmp(list[j]->name, h->name) == 0)
                return fail(err, errlen, "hal '%s' is registered twice (entries %zu and %zu)",
                            h->name, j, i);
    }
    return 0;
}

int hal_module_load(const char *path, const char *name, hal_instance **out, char *err,
                    size_t errlen)
{
    *out = NULL;
    if (access(path, F_OK) != 0) {
        fail(err, errlen, "%s: no such file", path);
        return HAL_ENOENT;
    }
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fail(err, errlen, "%s", dlerror());
        return HAL_EMODULE;
    }
    /* From here on the module stays loaded, even if refused: its
     * constructors (if any) have run; unloading buys nothing. */
    hal_module_entry_fn entry;
    *(void **)&entry = dlsym(h, HAL_MODULE_ENTRY);
    if (!entry) {
        fail(err, errlen, "%s: not a modicas HAL module (no %s)", path, HAL_MODULE_ENTRY);
        return HAL_EMODULE;
    }
    const hal_module_info *mi = entry();
    if (!mi || mi->abi != HAL_MODULE_ABI || mi->sizeof_instance != sizeof(hal_instance) ||
        mi->sizeof_api != sizeof(hal_api) || mi->sizeof_options != sizeof(hal_options)) {
        fail(err, errlen, "%s: built for another HAL ABI (module %u, program %u): rebuild it",
             path, mi ? mi->abi : 0u, (unsigned)HAL_MODULE_ABI);
        return HAL_EMODULE;
    }
    if (mi->n != 1) {
        fail(err, errlen, "%s: holds %zu instances, a module holds exactly one", path, mi->n);
        return HAL_EMODULE;
    }
    char why[160];
    if (hal_registry_check(mi->instances, 1, why, sizeof why) != 0) {
        fail(err, errlen, "%s: %s", path, why);
        return HAL_EMODULE;
    }
    hal_instance *inst = mi->instances[0];
    if (name && strcmp(inst->name, name) != 0) {
        fail(err, errlen, "%s: holds the instance '%s', not '%s'", path, inst->name, name);
        return HAL_EMODULE;
    }
    size_t nl;
    hal_instance *const *linked = hal_registry_linked(&nl);
    for (size_t i = 0; i < nl; i++)
        if (strcmp(linked[i]->name, inst->name) == 0) {
            fail(err, errlen, "%s: its instance '%s' is linked into the program already", path,
                 inst->name);
            return HAL_EMODULE;
        }
    *out = inst;
    return HAL_OK;
}
