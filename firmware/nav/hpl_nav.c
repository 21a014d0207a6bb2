/*
 * hpl_nav.c - see hpl_nav.h.
 */
#include "hpl_nav.h"

#include <math.h>
#include <string.h>

void hpl_nav_init(hpl_nav *n, double timeout_s)
{
    memset(n, 0, sizeof(*n));
    n->supported = 1;
    n->timeout_ns = timeout_s > 0 ? (uint64_t)llround(timeout_s * 1e9) : 0;
}

int hpl_nav_exec(hpl_nav *n, hal_instance *hal, uint64_t now_ns)
{
    if (!n->supported)
        return 0;
    if (!hal) { /* no navigation instance (--nav none, an arm without one) */
        n->supported = 0;
        return 0;
    }
    hal_nav_frame f;
    int rc = hal_nav_read(hal, &f);
    if (rc == HAL_ENOTSUP) {
        n->supported = 0;
        return 0;
    }
    if (!n->started) {
        n->started = 1;
        n->start_ns = now_ns;
    }
    if (rc == HAL_ENODATA) {
        uint64_t since = n->frames ? n->last_rx_ns : n->start_ns;
        if (n->timeout_ns && now_ns >= since && now_ns - since >= n->timeout_ns)
            return HPL_NAV_E_TIMEOUT;
        return 0;
    }
    if (rc != HAL_OK)
        return HPL_NAV_E_HAL;
    n->last = f;
    n->frames++;
    n->last_rx_ns = now_ns;
    n->latency = now_ns >= f.stamp_ns ? (double)(now_ns - f.stamp_ns) * 1e-9 : 0.0;
    return 0;
}
