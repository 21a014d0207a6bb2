/*
 * hpl_nav.c - see hpl_nav.h.
 */
#include "hpl_nav.h"

#include <string.h>

void hpl_nav_init(hpl_nav *n)
{
    memset(n, 0, sizeof(*n));
    n->supported = 1;
}

int hpl_nav_exec(hpl_nav *n, hal_instance *hal, uint64_t now_ns)
{
    if (!n->supported)
        return 0;
    hal_nav_frame f;
    int rc = hal_nav_read(hal, &f);
    if (rc == HAL_ENOTSUP) {
        n->supported = 0;
        return 0;
    }
    if (rc == HAL_ENODATA)
        return 0;
    if (rc != HAL_OK)
        return -1;
    n->last = f;
    n->frames++;
    n->last_rx_ns = now_ns;
    n->latency = now_ns >= f.stamp_ns ? (double)(now_ns - f.stamp_ns) * 1e-9 : 0.0;
    return 0;
}
