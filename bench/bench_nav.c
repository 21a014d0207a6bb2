/*
 * bench_nav - the BX decode time of the `ndi` instance's reader (not a
 * test): writes build/bench/nav.json (issue 11 section 8, its BX figures).
 *
 * A decode is what the reader does with a received BX reply before it
 * publishes the frame: ndi_bx_size (start sequence, header CRC) and
 * ndi_bx_parse (body CRC, every record). Replies as ndi-sim sends them:
 * every handle valid (the longest record). Per frame: 3 handles (robot,
 * patient, pointer); per handle: the slope between 1 and 16 handles. Each
 * figure is the median (and p99) of 2000 batches of 100 decodes, in CPU time
 * of this thread (CLOCK_THREAD_CPUTIME_ID: the figure holds on a machine
 * loaded by other work, where wall time would count the waits).
 *
 * usage: bench_nav --out FILE.json
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ndi_bx.h"

#include "bench_util.h"

#define BATCHES 2000
#define PER_BATCH 100

static double samples[BATCHES];

static double cpu_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static size_t make_reply(int n, uint8_t *out)
{
    ndi_bx_reply r;
    memset(&r, 0, sizeof(r));
    r.n = (uint8_t)n;
    for (int i = 0; i < n; i++) {
        ndi_bx_handle *h = &r.h[i];
        h->handle = (uint8_t)(0x0A + i);
        h->status = NDI_HANDLE_VALID;
        h->q[0] = 0.9f;
        h->q[1] = 0.1f * (float)i;
        h->q[2] = -0.2f;
        h->q[3] = 0.3f;
        h->t[0] = 100.f + (float)i;
        h->t[1] = -50.f;
        h->t[2] = -1500.f;
        h->rms = 0.25f;
        h->port_status = NDI_PORT_OCCUPIED | NDI_PORT_INITIALIZED | NDI_PORT_ENABLED;
        h->frame_number = 4711;
    }
    size_t len = 0;
    if (ndi_bx_encode(&r, out, NDI_BX_MAX_BYTES, &len) != NDI_OK) {
        fprintf(stderr, "bench_nav: encode failed\n");
        exit(1);
    }
    return len;
}

/* Median and p99 of one decode [s]. */
static void measure(int n, double *median, double *p99, size_t *bytes)
{
    uint8_t buf[NDI_BX_MAX_BYTES];
    size_t len = make_reply(n, buf);
    volatile uint32_t sink = 0;
    ndi_bx_reply r;
    for (int b = 0; b < BATCHES; b++) {
        double t0 = cpu_now_s();
        for (int k = 0; k < PER_BATCH; k++) {
            size_t total;
            if (ndi_bx_size(buf, len, &total) != NDI_OK || ndi_bx_parse(buf, total, &r) != NDI_OK) {
                fprintf(stderr, "bench_nav: decode failed\n");
                exit(1);
            }
            sink += r.h[n - 1].frame_number;
        }
        samples[b] = (cpu_now_s() - t0) / PER_BATCH;
    }
    (void)sink;
    qsort(samples, BATCHES, sizeof(double), bench_cmp_double);
    *median = bench_pct_sorted(samples, BATCHES, 0.5);
    *p99 = bench_pct_sorted(samples, BATCHES, 0.99);
    *bytes = len;
}

int main(int argc, char **argv)
{
    const char *out = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--out") == 0 && i + 1 < argc)
            out = argv[++i];
        else if (strcmp(argv[i], "--help") == 0) {
            printf("usage: bench_nav --out FILE.json\n"
                   "BX decode time (CRCs and parse) per frame of 3 handles and per handle.\n"
                   "Exit codes: 0 written, 1 failed, 2 usage.\n");
            return 0;
        } else {
            fprintf(stderr, "usage: bench_nav --out FILE.json\n");
            return 2;
        }
    }
    if (!out) {
        fprintf(stderr, "usage: bench_nav --out FILE.json\n");
        return 2;
    }
    double m1, p1, m3, p3, m16, p16;
    size_t b1, b3, b16;
    measure(1, &m1, &p1, &b1);
    measure(3, &m3, &p3, &b3);
    measure(16, &m16, &p16, &b16);
    double per_handle = (m16 - m1) / 15.0;
    FILE *f = fopen(out, "w");
    if (!f) {
        perror(out);
        return 1;
    }
    fprintf(f,
            "{\n  \"bx_decode\": {\n"
            "    \"what\": \"ndi_bx_size + ndi_bx_parse of one BX reply (header CRC, body CRC, records), every handle valid; CPU time of the decoding thread\",\n"
            "    \"frame_3_handles_s\": {\"median\": %.3e, \"p99\": %.3e, \"bytes\": %zu},\n"
            "    \"frame_1_handle_s\": {\"median\": %.3e, \"p99\": %.3e, \"bytes\": %zu},\n"
            "    \"frame_16_handles_s\": {\"median\": %.3e, \"p99\": %.3e, \"bytes\": %zu},\n"
            "    \"per_handle_s\": %.3e,\n"
            "    \"per_frame_fixed_s\": %.3e,\n"
            "    \"batches\": %d, \"decodes_per_batch\": %d\n  }\n}\n",
            m3, p3, b3, m1, p1, b1, m16, p16, b16, per_handle, m1 - per_handle,
            BATCHES, PER_BATCH);
    fclose(f);
    printf("bench_nav: BX decode %.0f ns per frame of 3 handles, %.0f ns per handle -> %s\n",
           m3 * 1e9, per_handle * 1e9, out);
    return 0;
}
