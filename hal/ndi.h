/*
 * ndi.h - the `ndi` HAL instance: an NDI optical tracker (Polaris Vega) over
 * TCP, the Combined API subset of docs/ndi.md. Capability HAL_CAP_NAV only.
 *
 * hal_open (not real-time) connects to hal_options.nav_addr (HOST[:PORT],
 * default port 8765; NULL: 127.0.0.1:8765), and runs the start-up: INIT;
 * PHSR 01 and PHF for every handle to be freed; for each tool to load, in
 * hal_nav_index order (hal_options.nav_tool_files; all NULL: a 64-byte stub
 * for ROBOT, PATIENT and POINTER, which ndi-sim accepts), PHRQ, PVWR in
 * 64-byte chunks; PHSR 02 and PINIT for each; PHSR 03 and PENA (D) for each;
 * TSTART. Any ERROR reply, CRC error or silence (2 s) fails the open
 * (HAL_EIO, reason on stderr and in ndi_stats.last_error_text).
 *
 * Then a reader thread (never the cycle) sends `BX:0001` at twice the camera
 * rate (hal_options.nav_rate_hz), parses each reply (ndi_bx.h) and publishes
 * the frame through a seqlock when its frame number is new. Handle i of the
 * load order is body i of hal_nav_frame. A reply with a CRC error, a
 * malformed one or an ERROR reply is counted and dropped. A dropped
 * connection or 1 s without a reply: the socket is closed (frames stop, so
 * HPL-NAV's timeout raises FAULT_NAV) and the thread reconnects every 250 ms
 * with the whole start-up. hal_close stops the thread, which sends TSTOP.
 *
 * nav_read (real-time: no lock, no allocation, no system call) copies the
 * newest frame; HAL_ENODATA if it was read already. Positions [m], RMS [m],
 * the quaternion as sent (w x y z) normalised; stamp_ns: when the reply
 * arrived, CLOCK_MONOTONIC since hal_open (BX carries no capture time).
 */
#ifndef MODICAS_NDI_H
#define MODICAS_NDI_H

#include <stdint.h>

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NDI_DEFAULT_PORT "8765"

typedef struct {
    uint64_t frames;            /* frames published (new frame numbers) */
    uint64_t bx_replies;        /* BX replies that parsed */
    uint64_t crc_errors;        /* replies dropped for a CRC mismatch (header, body, ASCII) */
    uint64_t malformed;         /* replies dropped as malformed */
    uint64_t error_replies;     /* ERRORxx replies (start-up and BX) */
    uint64_t timeouts;          /* no reply within 1 s */
    uint64_t connects;          /* successful start-ups (the first one included) */
    uint64_t disconnects;       /* connections lost or dropped */
    int last_error;             /* code of the last ERROR reply (0: none) */
    int connected;              /* tracking now */
    char last_error_text[128];  /* the last problem, for messages */
} ndi_stats;

/* Counters of an open or closed `ndi` instance (the last run's after close).
 * HAL_OK; HAL_EINVAL if inst is not the ndi instance. Not real-time. */
int ndi_hal_stats(const hal_instance *inst, ndi_stats *out);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_NDI_H */
