/*
 * can_load - reads a candump log (candump -L: "(SEC.USEC) IFACE ID#DATA",
 * CAN FD "ID##F DATA") and says, as one JSON object on stdout, what one
 * control cycle puts on the bus: frames per cycle by kind, bits per cycle
 * (classic CAN and CAN FD, worst-case and without stuff bits, from
 * hal/can_budget.h), the bus load at 200/250/500/1000/2000 Hz, and the period
 * statistics of the cycle-marking frame (the SYNC, 0x080) from the kernel
 * time stamps: p50/p99/max of |period - median|.
 *
 *   can_load [--sync-id ID] [--fd-rate BPS]... [--period S] [--skip-first N]
 *            [--skip-last N] LOGFILE
 *
 * Cycles counted: between the first and the last SYNC of the log (minus
 * --skip-first/--skip-last SYNCs: modicasd's start-up SYNC, the SYNCs of its
 * close), so that start-up (SDO, NMT) stays out of the per-cycle figures.
 * Bits per cycle are those of the cyclic frames (SYNC, RPDO, TPDO);
 * heartbeats, EMCY, SDO and NMT are background load, reported per second
 * of capture. Jitter: |period - nominal| with --period, else |period -
 * median|.
 * Exit codes: 0; 1 file unreadable or fewer than 3 SYNCs; 2 usage.
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_budget.h"
#include "can_msg.h"

#include "bench_util.h"

#define MAX_FRAMES 2000000
#define MAX_RATES 4

typedef struct {
    double t;
    uint32_t id;
    uint8_t len, fd;
} frame;

enum { K_SYNC, K_RPDO, K_TPDO, K_EMCY, K_HB, K_SDO, K_NMT, K_OTHER, K__N };
static const char *const kind_name[K__N] = { "sync", "rpdo", "tpdo", "emcy", "heartbeat", "sdo",
                                             "nmt", "other" };

static frame *frames;

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* "(1700000000.123456) vcan0 080#01" or "... 200##1AABB..". 0 or -1. */
static int parse_line(const char *line, frame *f)
{
    double t;
    char iface[32], rest[400];
    if (sscanf(line, " (%lf) %31s %399s", &t, iface, rest) != 3)
        return -1;
    char *hash = strchr(rest, '#');
    if (!hash)
        return -1;
    *hash = '\0';
    char *end = NULL;
    unsigned long id = strtoul(rest, &end, 16);
    if (end == rest || *end)
        return -1;
    const char *d = hash + 1;
    f->t = t;
    f->id = (uint32_t)id;
    f->fd = 0;
    if (*d == '#') {
        f->fd = 1;
        d += 2; /* flags nibble */
    } else if (*d == 'R') {
        f->len = 0;
        return 0;
    }
    size_t n = 0;
    while (hexval(d[0]) >= 0 && hexval(d[1]) >= 0) {
        n++;
        d += 2;
    }
    f->len = (uint8_t)(n > 64 ? 64 : n);
    return 0;
}

static int classify(uint32_t id, uint32_t sync_id)
{
    if (id == sync_id) return K_SYNC;
    if (id == 0) return K_NMT;
    uint32_t fn = id & 0x780;
    if (fn == 0x080) return K_EMCY;
    if (fn == 0x180 || fn == 0x280 || fn == 0x380 || fn == 0x480) return K_TPDO;
    if (fn == 0x200 || fn == 0x300 || fn == 0x400 || fn == 0x500) return K_RPDO;
    if (fn == 0x580 || fn == 0x600) return K_SDO;
    if (fn == 0x700) return K_HB;
    return K_OTHER;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        { "sync-id", required_argument, 0, 's' },
        { "fd-rate", required_argument, 0, 'f' },
        { "period", required_argument, 0, 'p' },
        { "skip-first", required_argument, 0, 'a' },
        { "skip-last", required_argument, 0, 'z' },
        { "help", no_argument, 0, 'h' },
        { 0, 0, 0, 0 },
    };
    uint32_t sync_id = 0x080;
    double nominal = 0;
    long skip_first = 0, skip_last = 0;
    double fd_rates[MAX_RATES];
    int nfd = 0;
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 's': sync_id = (uint32_t)strtoul(optarg, NULL, 0); break;
        case 'f':
            if (nfd < MAX_RATES)
                fd_rates[nfd++] = strtod(optarg, NULL);
            break;
        case 'p': nominal = strtod(optarg, NULL); break;
        case 'a': skip_first = strtol(optarg, NULL, 0); break;
        case 'z': skip_last = strtol(optarg, NULL, 0); break;
        case 'h':
            printf("usage: can_load [--sync-id ID] [--fd-rate BPS]... [--period S] [--skip-first N] "
                   "[--skip-last N] CANDUMP_LOG\n");
            return 0;
        default: return 2;
        }
    }
    if (nfd == 0) {
        fd_rates[nfd++] = 5e6;
        fd_rates[nfd++] = 8e6;
    }
    if (optind != argc - 1) {
        fprintf(stderr, "usage: can_load [--sync-id ID] [--fd-rate BPS]... CANDUMP_LOG\n");
        return 2;
    }
    FILE *in = fopen(argv[optind], "r");
    if (!in) {
        fprintf(stderr, "can_load: %s: %s\n", argv[optind], strerror(errno));
        return 1;
    }
    frames = malloc(sizeof(frame) * MAX_FRAMES);
    if (!frames) {
        fprintf(stderr, "can_load: out of memory\n");
        fclose(in);
        return 1;
    }
    size_t n = 0;
    char line[512];
    while (n < MAX_FRAMES && fgets(line, sizeof(line), in))
        if (parse_line(line, &frames[n]) == 0)
            n++;
    fclose(in);
    size_t nall = 0;
    for (size_t i = 0; i < n; i++)
        if (frames[i].id == sync_id)
            nall++;
    long first = -1, last = -1;
    size_t nsync = 0, seen = 0;
    for (size_t i = 0; i < n; i++) {
        if (frames[i].id != sync_id)
            continue;
        seen++;
        if ((long)seen <= skip_first || (long)(nall - seen) < skip_last)
            continue;
        if (first < 0) first = (long)i;
        last = (long)i;
        nsync++;
    }
    if (nsync < 3) {
        fprintf(stderr, "can_load: %s: %zu SYNC frames (0x%03x), need at least 3\n", argv[optind],
                nsync, sync_id);
        free(frames);
        return 1;
    }
    double count[K__N] = { 0 };
    double bits_classic_worst = 0, bits_classic_plain = 0;
    double t_fd_worst[MAX_RATES] = { 0 }, t_fd_plain[MAX_RATES] = { 0 };
    double fd_nominal_bits = 0, fd_data_bits = 0; /* worst case; classic frames count as nominal */
    double t_as_classic = 0;
    int any_fd = 0;
    double *periods = malloc(sizeof(double) * nsync);
    size_t np = 0;
    double prev = -1;
    double bg_bits = 0;
    for (long i = first; i < last; i++) {
        const frame *f = &frames[i];
        int k = classify(f->id, sync_id);
        count[k] += 1;
        if (k != K_SYNC && k != K_RPDO && k != K_TPDO) {
            /* background: classic frames on either bus */
            bg_bits += can_classic_bits(f->len > 8 ? 8 : f->len, 1);
            continue;
        }
        if (f->fd) {
            unsigned nb, db;
            can_fd_bits(f->len, 1, &nb, &db);
            fd_nominal_bits += nb;
            fd_data_bits += db;
            any_fd = 1;
            for (int r = 0; r < nfd; r++) {
                t_fd_worst[r] += can_fd_time(f->len, 1e6, fd_rates[r], 1);
                t_fd_plain[r] += can_fd_time(f->len, 1e6, fd_rates[r], 0);
            }
            /* an FD frame longer than 8 bytes has no classic equivalent: count
             * the frames it would take */
            unsigned left = f->len;
            do {
                unsigned k = left > 8 ? 8 : left;
                bits_classic_worst += can_classic_bits(k, 1);
                bits_classic_plain += can_classic_bits(k, 0);
                left -= k;
            } while (left > 0);
        } else {
            fd_nominal_bits += can_classic_bits(f->len, 1);
            bits_classic_worst += can_classic_bits(f->len, 1);
            bits_classic_plain += can_classic_bits(f->len, 0);
            for (int r = 0; r < nfd; r++) {
                t_fd_worst[r] += can_classic_time(f->len, 1e6, 1);
                t_fd_plain[r] += can_classic_time(f->len, 1e6, 0);
            }
        }
    }
    (void)t_as_classic;
    for (long i = first; i <= last; i++) {
        if (frames[i].id != sync_id)
            continue;
        if (prev >= 0)
            periods[np++] = frames[i].t - prev;
        prev = frames[i].t;
    }
    double cycles = (double)(nsync - 1);
    double *sorted = malloc(sizeof(double) * np);
    memcpy(sorted, periods, sizeof(double) * np);
    qsort(sorted, np, sizeof(double), bench_cmp_double);
    double median = bench_pct_sorted(sorted, np, 0.5);
    double ref = nominal > 0 ? nominal : median;
    for (size_t i = 0; i < np; i++)
        sorted[i] = fabs(periods[i] - ref);
    qsort(sorted, np, sizeof(double), bench_cmp_double);

    printf("{\"sync_id\": %u, \"cycles\": %.0f, \"frames_total\": %zu, ", sync_id, cycles, n);
    printf("\"frames_per_cycle\": {");
    double total = 0;
    for (int k = 0; k < K__N; k++) {
        printf("%s\"%s\": %.4f", k ? ", " : "", kind_name[k], count[k] / cycles);
        total += count[k];
    }
    printf(", \"all\": %.4f}, ", total / cycles);
    double span = frames[last].t - frames[first].t;
    printf("\"has_fd_frames\": %s, ", any_fd ? "true" : "false");
    printf("\"capture_s\": %.6f, \"background\": {\"heartbeats_per_s\": %.2f, \"bits_per_s_worst\": "
           "%.0f}, ",
           span, span > 0 ? count[K_HB] / span : 0.0, span > 0 ? bg_bits / span : 0.0);
    printf("\"classic_1mbit\": {\"bits_per_cycle_worst\": %.1f, \"bits_per_cycle_no_stuff\": %.1f, "
           "\"load_percent_worst\": {",
           bits_classic_worst / cycles, bits_classic_plain / cycles);
    static const double rates[5] = { 200, 250, 500, 1000, 2000 };
    for (int r = 0; r < 5; r++)
        printf("%s\"%.0f\": %.2f", r ? ", " : "", rates[r],
               100.0 * bits_classic_worst / cycles * rates[r] / 1e6);
    printf("}, \"max_rate_hz_at_50_percent\": %.0f}, ", 0.5 * 1e6 / (bits_classic_worst / cycles));
    /* bits of the cyclic frames as sent (FD frames in FD, classic ones
     * classic): nominal-rate and data-rate bits, worst case */
    printf("\"as_sent\": {\"nominal_bits_per_cycle_worst\": %.1f, \"data_bits_per_cycle_worst\": "
           "%.1f}, ",
           fd_nominal_bits / cycles, fd_data_bits / cycles);
    printf("\"can_fd\": [");
    for (int f = 0; f < nfd; f++) {
        double tw = t_fd_worst[f] / cycles, tp = t_fd_plain[f] / cycles;
        printf("%s{\"nominal_bps\": 1000000, \"data_bps\": %.0f, \"bus_time_per_cycle_us_worst\": "
               "%.2f, \"bus_time_per_cycle_us_no_stuff\": %.2f, \"load_percent_worst\": {",
               f ? ", " : "", fd_rates[f], tw * 1e6, tp * 1e6);
        for (int r = 0; r < 5; r++)
            printf("%s\"%.0f\": %.2f", r ? ", " : "", rates[r], 100.0 * tw * rates[r]);
        printf("}, \"max_rate_hz_at_50_percent\": %.0f}", 0.5 / tw);
    }
    printf("], ");
    printf("\"period_s\": {\"nominal\": %.9f, \"median\": %.9f, \"mean\": %.9f}, ", nominal,
           median, span / cycles);
    printf("\"jitter_s\": {\"p50\": %.9f, \"p99\": %.9f, \"max\": %.9f}}\n",
           bench_pct_sorted(sorted, np, 0.5), bench_pct_sorted(sorted, np, 0.99),
           np ? sorted[np - 1] : 0.0);
    free(sorted);
    free(periods);
    free(frames);
    return 0;
}
