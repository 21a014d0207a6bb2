/*
 * hal_module.c - the entry point of a loadable HAL module (hal_<name>.so):
 * linked into each module beside its instance's object, never into a
 * program. It hands the loader (hal_module_load, hal_registry.h) the
 * module's own "modicas_hal" section and the sizes it was built with.
 * The module is linked with -fvisibility=hidden: this is its one export.
 */
#include "hal_registry.h"

extern hal_instance *const __start_modicas_hal[] __attribute__((weak, visibility("hidden")));
extern hal_instance *const __stop_modicas_hal[] __attribute__((weak, visibility("hidden")));

__attribute__((visibility("default"))) const hal_module_info *modicas_hal_module(void);

const hal_module_info *modicas_hal_module(void)
{
    static hal_module_info info = { HAL_MODULE_ABI, sizeof(hal_instance), sizeof(hal_api),
                                    sizeof(hal_options), NULL, 0 };
    hal_instance *const *first = __start_modicas_hal, *const *end = __stop_modicas_hal;
    if (first && end > first) {
        info.instances = first;
        info.n = (size_t)(end - first);
    }
    return &info;
}
