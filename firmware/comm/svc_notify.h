/*
 * svc_notify.h - modicasd as a systemd service: readiness and the watchdog
 * (issue 12 section 4; docs/deployment.md "The service").
 *
 * The protocol is systemd's notification datagram (sd_notify(3), "the
 * protocol is stable": one AF_UNIX SOCK_DGRAM message of newline-separated
 * VAR=VALUE to the socket named by $NOTIFY_SOCKET, '@' for the abstract
 * namespace). It is implemented here in a few lines instead of linking
 * libsystemd into the real-time binary (sd_notify(3) documents the protocol
 * for exactly this; nothing else of libsystemd is used).
 *
 * Contract:
 *   - Without a socket (NOTIFY_SOCKET unset or empty: not started by
 *     systemd) every call is a no-op that returns 0.
 *   - The environment is passed in by the caller (no getenv here).
 *   - Called from the non-real-time side only (modicasd's supervisor loop,
 *     the thread that also watches the comm process); never from
 *     runtime_cycle(). Sending never blocks (MSG_DONTWAIT).
 *   - The watchdog (svc_watchdog_poll) says WATCHDOG=1 only when, since the
 *     last ping, the real-time cycle advanced (its published tick changed)
 *     AND, when a comm process is expected, its beat changed while it was
 *     alive. A stalled cycle, a hung or restarting comm side (SIGSTOP, a
 *     hang in libddsc, a back-off after crashes) or a hung supervisor
 *     itself all end the pings, and systemd's WatchdogSec= then stops and
 *     restarts the service (Restart=on-failure), which comes back in
 *     INITIALIZATION with the brakes on.
 *   - Pings go at half the interval systemd asks for (WATCHDOG_USEC),
 *     as sd_watchdog_enabled(3) recommends; WATCHDOG_PID, if set, must be
 *     this process, or the watchdog is off (the comm child inherits the
 *     environment and never pings: NotifyAccess=main).
 */
#ifndef MODICAS_SVC_NOTIFY_H
#define MODICAS_SVC_NOTIFY_H

#include <stddef.h>
#include <stdint.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/un.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int fd;                         /* -1: no socket, every call a no-op */
    struct sockaddr_un addr;
    socklen_t addrlen;
    double interval_s;              /* WATCHDOG_USEC [s]; 0: no watchdog */
    double last_ping_t;             /* [s] caller's clock */
    uint64_t last_tick, last_beat;  /* values seen at the previous poll */
    int have_prev;                  /* last_tick/last_beat are set */
    int cycle_moved, comm_moved;    /* progress since the last ping */
    uint64_t pings;                 /* WATCHDOG=1 sent */
    uint64_t withheld;              /* polls that were due but lacked progress */
    uint64_t send_errors;
} svc_notify;

/* Opens the socket named by notify_socket (NULL or "": a no-op instance)
 * and reads the watchdog interval from watchdog_usec (NULL: none) if
 * watchdog_pid is NULL or equals self. 0, or -1 with err (a name too long,
 * a bad WATCHDOG_USEC, no socket); on -1 the instance is a no-op one. */
int svc_notify_open(svc_notify *n, const char *notify_socket, const char *watchdog_usec,
                    const char *watchdog_pid, pid_t self, char *err, size_t errlen);

/* Sends one message (e.g. "READY=1\nSTATUS=..."). 0 sent (or no-op), -1 on
 * a send error (counted; the caller may go on: systemd is then blind). */
int svc_notify_send(svc_notify *n, const char *msg);

/* Whether the watchdog is on (a socket and an interval). */
int svc_watchdog_enabled(const svc_notify *n);

/* One turn of the supervisor: now [s] (monotonic), the cycle's published
 * tick, comm_expected (DDS on: a comm process should run), comm_alive (a
 * child exists and is ready) and its beat. Returns 1 if it pinged, 0 if
 * not due (or no watchdog), 2 if due but withheld for lack of progress,
 * -1 on a send error. */
int svc_watchdog_poll(svc_notify *n, double now, uint64_t tick, int comm_expected,
                      int comm_alive, uint64_t comm_beat);

void svc_notify_close(svc_notify *n);

#ifdef __cplusplus
}
#endif

#endif
