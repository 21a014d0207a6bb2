/*
 * hal_registry.c - the selector's table of instances (see hal_registry.h).
 * Built on first use (not in the cycle); after that it is constant.
 */
#include "hal_registry.h"

#include <stddef.h>

hal_instance *const *hal_registry(void)
{
    static hal_instance *list[4];
    if (!list[0]) {
        list[0] = hal_ideal_instance();
        list[1] = hal_mujoco_instance();
        list[2] = hal_pa10_can_instance();
        list[3] = NULL;
    }
    return list;
}
