/* svc_notify.c - systemd readiness and watchdog datagrams (svc_notify.h). */
#include "comm/svc_notify.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void seterr(char *err, size_t errlen, const char *msg, const char *arg)
{
    if (err && errlen)
        snprintf(err, errlen, "%s%s%s", msg, arg ? ": " : "", arg ? arg : "");
}

int svc_notify_open(svc_notify *n, const char *notify_socket, const char *watchdog_usec,
                    const char *watchdog_pid, pid_t self, char *err, size_t errlen)
{
    memset(n, 0, sizeof(*n));
    n->fd = -1;
    if (!notify_socket || !*notify_socket)
        return 0;
    size_t len = strlen(notify_socket);
    if ((notify_socket[0] != '/' && notify_socket[0] != '@') || len < 2 ||
        len >= sizeof(n->addr.sun_path)) {
        seterr(err, errlen, "NOTIFY_SOCKET is not a socket path or abstract name", notify_socket);
        return -1;
    }
    double interval = 0.0;
    if (watchdog_usec && *watchdog_usec) {
        char *end = NULL;
        errno = 0;
        unsigned long long us = strtoull(watchdog_usec, &end, 10);
        if (errno || *end || end == watchdog_usec || us == 0) {
            seterr(err, errlen, "WATCHDOG_USEC is not a positive integer", watchdog_usec);
            return -1;
        }
        interval = (double)us * 1e-6;
        if (watchdog_pid && *watchdog_pid) {
            char *pend = NULL;
            long pid = strtol(watchdog_pid, &pend, 10);
            if (*pend || pend == watchdog_pid || pid != (long)self)
                interval = 0.0; /* meant for another process */
        }
    }
    n->addr.sun_family = AF_UNIX;
    memcpy(n->addr.sun_path, notify_socket, len);
    if (notify_socket[0] == '@')
        n->addr.sun_path[0] = '\0'; /* abstract namespace: no terminating NUL */
    n->addrlen = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + len +
                             (notify_socket[0] == '@' ? 0 : 1));
    n->fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (n->fd < 0) {
        seterr(err, errlen, "cannot open a datagram socket", strerror(errno));
        return -1;
    }
    n->interval_s = interval;
    return 0;
}

int svc_notify_send(svc_notify *n, const char *msg)
{
    if (n->fd < 0)
        return 0;
    ssize_t r = sendto(n->fd, msg, strlen(msg), MSG_DONTWAIT | MSG_NOSIGNAL,
                       (const struct sockaddr *)&n->addr, n->addrlen);
    if (r < 0 || (size_t)r != strlen(msg)) {
        n->send_errors++;
        return -1;
    }
    return 0;
}

int svc_watchdog_enabled(const svc_notify *n)
{
    return n->fd >= 0 && n->interval_s > 0.0;
}

int svc_watchdog_poll(svc_notify *n, double now, uint64_t tick, int comm_expected,
                      int comm_alive, uint64_t comm_beat)
{
    if (!svc_watchdog_enabled(n))
        return 0;
    if (!n->have_prev) {
        /* the first look: nothing to compare with yet; the interval counts
         * from here (READY=1 was just sent) */
        n->have_prev = 1;
        n->last_tick = tick;
        n->last_beat = comm_beat;
        n->last_ping_t = now;
        return 0;
    }
    if (tick != n->last_tick)
        n->cycle_moved = 1;
    /* a restarted child starts its beat from 0: any change while alive counts */
    if (comm_alive && comm_beat != n->last_beat)
        n->comm_moved = 1;
    n->last_tick = tick;
    n->last_beat = comm_beat;
    if (now - n->last_ping_t < 0.5 * n->interval_s)
        return 0;
    if (!n->cycle_moved || (comm_expected && !n->comm_moved)) {
        n->withheld++;
        return 2;
    }
    n->cycle_moved = 0;
    n->comm_moved = 0;
    n->last_ping_t = now;
    if (svc_notify_send(n, "WATCHDOG=1") != 0)
        return -1;
    n->pings++;
    return 1;
}

void svc_notify_close(svc_notify *n)
{
    if (n->fd >= 0)
        close(n->fd);
    n->fd = -1;
}
