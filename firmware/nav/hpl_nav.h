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
    double latency;                 /* arrival minus capture time [s] */
    uint8_t supported;
} hpl_nav;

void hpl_nav_init(hpl_nav *n);
/* Returns 0 (also when nothing new or not supported), -1 on a HAL error. */
int hpl_nav_exec(hpl_nav *n, hal_instance *hal, uint64_t now_ns);

#ifdef __cplusplus
}
#endif

#endif
