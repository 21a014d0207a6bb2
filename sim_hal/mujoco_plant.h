/*
 * mujoco_plant.h - the "mujoco" HAL instance: the PA10-6C, its wrist
 * force/torque sensor, the navigation camera and the surgeon's hand,
 * simulated in-process with MuJoCo (sim_hal/models/pa10_6c.xml).
 *
 * Everything the firmware uses goes through hal.h; docs/plant.md describes
 * the model behind each service (servo, brakes, watchdog, sensors, hand,
 * camera, rendering). This header adds only the accessor and two
 * simulation-only hooks that hal.h has no slot for.
 */
#ifndef MODICAS_MUJOCO_PLANT_H
#define MODICAS_MUJOCO_PLANT_H

#include <stdint.h>

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The one instance: name "mujoco", caps ROBOT | FTS | NAV | SIM | RENDER. */
hal_instance *hal_mujoco_instance(void);

/* Moves the patient (the mocap body "patient") to p [m] with orientation
 * q (w, x, y, z; normalised here), world frame. Real-time safe.
 * HAL_OK, HAL_EINVAL (not this instance, non-finite, zero quaternion),
 * HAL_ESTATE (not open). */
int mujoco_plant_set_patient(hal_instance *inst, const double p[3], const double q[4]);

/* The enabling switches of the last hal_sim_set_hand() (hal_hand's
 * switch_pressed); the FT samples carry them too (hal_fts_sample.switches,
 * taken with each sample). HAL_OK, HAL_EINVAL, HAL_ESTATE. */
int mujoco_plant_hand_switches(hal_instance *inst, uint8_t *pressed);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_MUJOCO_PLANT_H */
