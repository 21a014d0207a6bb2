/*
 * hpl_nav.h - HPL-NAV, the navigation system task loop (thesis 4.3.3).
 *
 * Reads rigid-body frames when the camera has a new one, keeps the latest
 * pose of each body with its validity, age and the system's latency. The
 * patient-tracking controller (TRK) and the encoder/camera redundancy check
 * build on it in a later issue; here the loop only acquires.
 *
 * An instance without a navigation system (HAL_ENOTSUP) leaves the loop
 * idle; that is reported once by the selector, not as a fault.
 */
#ifndef MODICAS_HPL_NAV_H
#define MODICAS_HPL_NAV_H

#include <stdint.h>

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    hal_nav_frame last;             /* latest frame */
    uint64_t frames;
    uint64_t last_rx_ns;            /* executive time when it arrived */
    uint64_t start_ns;              /* executive time of the loop's first run */
    uint64_t timeout_ns;            /* no frame for this long: HPL_NAV_E_TIMEOUT (0: off) */
    double latency;                 /* arrival minus capture time [s] */
    uint8_t supported;
    uint8_t started;
} hpl_nav;

#define HPL_NAV_E_HAL (-1)          /* the HAL could not be read */
#define HPL_NAV_E_TIMEOUT (-2)      /* the camera sent no frame for timeout_ns */

/* timeout_s: a camera that sends no frame for this long (from the loop's
 * start, or since the last frame) is lost; 0 turns the check off. */
void hpl_nav_init(hpl_nav *n, double timeout_s);
/* hal: the navigation instance, NULL for none (the loop stays idle).
 * Returns 0 (also when nothing new or not supported), HPL_NAV_E_HAL on a HAL
 * error, HPL_NAV_E_TIMEOUT when the camera is silent for the timeout. */
int hpl_nav_exec(hpl_nav *n, hal_instance *hal, uint64_t now_ns);

#ifdef __cplusplus
}
#endif

#endif
