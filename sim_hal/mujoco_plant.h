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

/* Puts the patient's rest pose (the mocap body "patient") at p [m] with
 * orientation q (w, x, y, z; normalised here), world frame; its shift and
 * drift so far start again from 0, breathing and drift go on (hal.h,
 * hal_sim_patient: the motion law). Real-time safe.
 * HAL_OK, HAL_EINVAL (not this instance, non-finite, zero quaternion),
 * HAL_ESTATE (not open). */
int mujoco_plant_set_patient(hal_instance *inst, const double p[3], const double q[4]);

/* Ground-truth datagrams ([hal] nav_truth_udp) sent and failed (a full
 * socket buffer, no route) so far. HAL_OK, HAL_EINVAL, HAL_ESTATE. */
int mujoco_plant_truth_stats(hal_instance *inst, uint64_t *sent, uint64_t *failed);

/* The current world pose of a body or site of the plant's own MuJoCo model,
 * by name (kind 0: body, 1: site): the oracle of the tests for the
 * patient's motion and the pointer. Not real-time (a name lookup).
 * HAL_OK, HAL_EINVAL (no such name), HAL_ESTATE. */
int mujoco_plant_pose(hal_instance *inst, int kind, const char *name, double p[3], double q[4]);

/* The enabling switches of the last hal_sim_set_hand() (hal_hand's
 * switch_pressed); the FT samples carry them too (hal_fts_sample.switches,
 * taken with each sample). HAL_OK, HAL_EINVAL, HAL_ESTATE. */
int mujoco_plant_hand_switches(hal_instance *inst, uint8_t *pressed);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_MUJOCO_PLANT_H */
