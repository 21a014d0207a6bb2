/*
 * hal_registry.h - how HAL instances register themselves, and the list the
 * selector (hal_find, hal.h) searches.
 *
 * An instance registers where it is defined, with one line after its
 * descriptor (Zephyr's iterable sections):
 *
 *     static hal_instance ideal_instance = { .name = "ideal", ... };
 *     HAL_INSTANCE_REGISTER(ideal, ideal_instance);
 *
 * which puts a pointer to the descriptor into the linker section
 * "modicas_hal" and names it with the global symbol modicas_hal_<id>. The
 * linker collects the section of every object it links and brackets it with
 * __start_modicas_hal / __stop_modicas_hal; the registry is that array. No
 * file names every instance. Two consequences:
 *
 *   - an instance in a static library is linked only if something pulls its
 *     object in: the Makefile links every program with -Wl,-u,modicas_hal_<id>
 *     for each instance it is to have (HAL_LINKED / HAL_LINKED_SIM);
 *   - a loadable module (hal_<name>.so, hal/module/hal_module.c) has a
 *     section of its own with exactly one instance, called <name>; the
 *     module exports modicas_hal_module(), which hands it to the loader
 *     (hal_module_load), which checks the ABI and the name. hal_find() loads
 *     hal_<name>.so only for a name no linked instance has.
 *
 * Contract: the list is built by the linker (and by dlopen for a module) and
 * is constant while the cycle runs. Names are unique: a module whose
 * instance has the name of a linked one is refused. No state of its own:
 * the dynamic loader keeps the modules (dlopen of a loaded file returns it
 * again). hal_module_load may dlopen: never in the cycle.
 */
#ifndef MODICAS_HAL_REGISTRY_H
#define MODICAS_HAL_REGISTRY_H

#include <stddef.h>

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Registers the instance descriptor VAR (a hal_instance with static storage)
 * under the link symbol modicas_hal_ID. One line, at file scope, after VAR. */
#define HAL_INSTANCE_REGISTER(ID, VAR)                                              \
    hal_instance *const modicas_hal_##ID                                           \
        __attribute__((used, section("modicas_hal"), aligned(sizeof(void *)))) = &(VAR)

/* The instances linked into this program, in link order: *n of them.
 * Never NULL (an empty program gives n = 0). */
hal_instance *const *hal_registry_linked(size_t *n);

/* Checks a list of instances: each has a name of [a-z0-9_] (1..31 chars),
 * the mandatory slots (open, close), and no two share a name. 0, or -1 with
 * the first problem in err. */
int hal_registry_check(hal_instance *const *list, size_t n, char *err, size_t errlen);

/* ---- Loadable modules ------------------------------------------------------- */

/* Bumped whenever hal_instance, hal_api or hal_options change shape. */
#define HAL_MODULE_ABI 1

typedef struct {
    unsigned abi;                   /* HAL_MODULE_ABI of the module's build */
    size_t sizeof_instance, sizeof_api, sizeof_options;
    hal_instance *const *instances; /* the module's own section */
    size_t n;
} hal_module_info;

/* The one symbol a module exports (hal/module/hal_module.c). */
typedef const hal_module_info *(*hal_module_entry_fn)(void);
#define HAL_MODULE_ENTRY "modicas_hal_module"

/* Loads the module file path (dlopen, RTLD_NOW | RTLD_LOCAL; never closed:
 * its instance stays valid), checks its ABI, that it holds exactly one
 * instance, that the instance passes hal_registry_check, is called name
 * (name NULL: whatever it is called) and has no linked instance's name.
 * HAL_OK with *out; HAL_ENOENT (no such file) or HAL_EMODULE (it does not
 * load, is no modicas HAL module, another ABI, another name, a clash) with
 * why in err. Not real-time. */
int hal_module_load(const char *path, const char *name, hal_instance **out, char *err,
                    size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
