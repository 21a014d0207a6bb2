/*
 * hal_registry.h - the list of HAL instances the selector knows.
 *
 * Each instance file exports one function returning its statically defined
 * descriptor. Adding an instance: write its file, add its getter here and in
 * hal_registry.c. The registry is the only place that knows all instances.
 */
#ifndef MODICAS_HAL_REGISTRY_H
#define MODICAS_HAL_REGISTRY_H

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* NULL-terminated array of all instances. */
hal_instance *const *hal_registry(void);

hal_instance *hal_ideal_instance(void);   /* hal/hal_ideal.c */
hal_instance *hal_mujoco_instance(void);  /* sim_hal/mujoco_plant.c */
hal_instance *hal_pa10_can_instance(void); /* hal/pa10_can.c */

#ifdef __cplusplus
}
#endif

#endif
