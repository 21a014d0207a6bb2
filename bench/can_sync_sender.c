/*
 * can_sync_sender - the jitter reference for the CAN benchmark: sends one
 * 1-byte frame (a SYNC with counter, COB-ID 0x080 by default) every period
 * at absolute deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)),
 * from a SCHED_FIFO thread if allowed, and nothing else; after a stall it
 * skips to the next future deadline, as modicasd's executive does. What candump sees
 * of its period is the floor that modicasd's SYNC can be compared with.
 *
 *   can_sync_sender --can IFACE --rate HZ --count N [--id ID] [--priority P]
 *
 * Exit codes: 0; 1 a system call failed; 2 usage.
 */
#include <errno.h>
#include <getopt.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "can_io.h"

static void ts_add(struct timespec *t, long ns)
{
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        { "can", required_argument, 0, 'c' },   { "rate", required_argument, 0, 'r' },
        { "count", required_argument, 0, 'n' }, { "id", required_argument, 0, 'i' },
        { "priority", required_argument, 0, 'p' }, { "help", no_argument, 0, 'h' },
        { 0, 0, 0, 0 },
    };
    const char *iface = NULL;
    double rate = 0;
    long count = 0;
    unsigned id = 0x080;
    int prio = 80;
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'c': iface = optarg; break;
        case 'r': rate = strtod(optarg, NULL); break;
        case 'n': count = strtol(optarg, NULL, 0); break;
        case 'i': id = (unsigned)strtoul(optarg, NULL, 0); break;
        case 'p': prio = atoi(optarg); break;
        case 'h':
            printf("usage: can_sync_sender --can IFACE --rate HZ --count N [--id ID] [--priority P]\n");
            return 0;
        default: return 2;
        }
    }
    if (!iface || !(rate >= 1 && rate <= 10000) || count < 1 || id > 0x7FF) {
        fprintf(stderr, "usage: can_sync_sender --can IFACE --rate HZ(1..10000) --count N [--id ID]\n");
        return 2;
    }
    char err[200];
    can_port port;
    if (can_port_open(&port, NULL, iface, 0, NULL, 0, 0, err, sizeof(err)) != 0) {
        fprintf(stderr, "can_sync_sender: %s\n", err);
        return 1;
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        fprintf(stderr, "can_sync_sender: mlockall: %s (continuing)\n", strerror(errno));
    struct sched_param sp = { .sched_priority = prio };
    if (prio > 0 && sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
        fprintf(stderr, "can_sync_sender: SCHED_FIFO %d: %s (continuing)\n", prio, strerror(errno));
    long period_ns = (long)(1e9 / rate + 0.5);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    ts_add(&next, period_ns);
    can_msg m;
    memset(&m, 0, sizeof(m));
    m.id = id;
    m.len = 1;
    uint8_t counter = 0;
    long errors = 0;
    for (long k = 0; k < count; k++) {
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
        }
        counter = (uint8_t)(counter >= 240 ? 1 : counter + 1);
        m.data[0] = counter;
        if (can_port_send(&port, &m) != 0)
            errors++;
        /* as modicasd's executive: the next deadline, and after a stall no
         * burst to catch up but the next one in the future */
        ts_add(&next, period_ns);
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        while (now.tv_sec > next.tv_sec || (now.tv_sec == next.tv_sec && now.tv_nsec > next.tv_nsec))
            ts_add(&next, period_ns);
    }
    can_port_close(&port);
    if (errors)
        fprintf(stderr, "can_sync_sender: %ld frames could not be sent\n", errors);
    return 0;
}
