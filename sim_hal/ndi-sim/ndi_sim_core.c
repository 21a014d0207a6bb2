/*
 * ndi_sim_core.c - see ndi_sim_core.h.
 */
#include "ndi_sim_core.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TRUTH_MAGIC 0x5442524Du
#define TRUTH_VERSION 1u
#define TRUTH_HEADER 16u
#define TRUTH_RECORD 64u

static const double two_pi = 6.283185307179586;

int ndi_sim_tool_index(const char *name)
{
    if (strcmp(name, "robot") == 0)
        return 0;
    if (strcmp(name, "patient") == 0)
        return 1;
    if (strcmp(name, "pointer") == 0)
        return 2;
    return -1;
}

void ndi_sim_init(ndi_sim *s, const ndi_sim_config *cfg)
{
    memset(s, 0, sizeof(*s));
    s->cfg = *cfg;
}

void ndi_sim_reset_session(ndi_sim *s)
{
    s->initialized = s->tracking = 0;
    s->n_handles = 0;
    memset(s->handle_loaded, 0, sizeof(s->handle_loaded));
    memset(s->handle_init, 0, sizeof(s->handle_init));
    memset(s->handle_enabled, 0, sizeof(s->handle_enabled));
    s->bx_count = 0;
}

void ndi_sim_script(int b, double t, double p[3], double q[4])
{
    double a;
    switch (b) {
    case 0: /* robot: a 50 mm circle at 0.2 Hz, yawing +-0.3 rad at 0.1 Hz */
        p[0] = 50.0 * cos(two_pi * 0.2 * t);
        p[1] = 50.0 * sin(two_pi * 0.2 * t);
        p[2] = -1500.0;
        a = 0.3 * sin(two_pi * 0.1 * t);
        q[0] = cos(a / 2);
        q[1] = 0.0;
        q[2] = 0.0;
        q[3] = sin(a / 2);
        break;
    case 1: /* patient: breathing 5 mm amplitude along y at 0.2 Hz, turned 30 deg about x */
        p[0] = 100.0;
        p[1] = -50.0 + 5.0 * sin(two_pi * 0.2 * t);
        p[2] = -1400.0;
        q[0] = cos(15.0 * M_PI / 180.0);
        q[1] = sin(15.0 * M_PI / 180.0);
        q[2] = 0.0;
        q[3] = 0.0;
        break;
    default: /* pointer: 30 mm along x at 0.5 Hz, tilting +-0.5 rad about y */
        p[0] = -100.0 + 30.0 * sin(two_pi * 0.5 * t);
        p[1] = 50.0;
        p[2] = -1300.0;
        a = 0.5 * sin(two_pi * 0.5 * t);
        q[0] = cos(a / 2);
        q[1] = 0.0;
        q[2] = sin(a / 2);
        q[3] = 0.0;
        break;
    }
}

/* ---- noise: a counter-based generator (splitmix64), Box-Muller ------------------- */

static uint64_t mix(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

static double gauss(uint64_t seed, uint64_t frame, int tool, int axis)
{
    uint64_t k = mix(seed ^ mix(frame * 8 + (uint64_t)tool) ^ mix((uint64_t)axis + 1000));
    double u1 = ((double)(mix(k) >> 11) + 0.5) / 9007199254740992.0;
    double u2 = ((double)(mix(k + 1) >> 11) + 0.5) / 9007199254740992.0;
    return sqrt(-2.0 * log(u1)) * cos(two_pi * u2);
}

/* ---- ground truth -------------------------------------------------------------------- */

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static double rdd(const uint8_t *p)
{
    uint64_t u = 0;
    for (int i = 7; i >= 0; i--)
        u = u << 8 | p[i];
    double d;
    memcpy(&d, &u, 8);
    return d;
}

int ndi_sim_truth_datagram(ndi_sim *s, const uint8_t *buf, size_t n, uint64_t now_ns)
{
    if (n < TRUTH_HEADER || rd32(buf) != TRUTH_MAGIC || (buf[4] | buf[5] << 8) != TRUTH_VERSION)
        return -1;
    unsigned cnt = (unsigned)(buf[6] | buf[7] << 8);
    if (n != TRUTH_HEADER + TRUTH_RECORD * (size_t)cnt)
        return -1;
    ndi_sim_truth *t = &s->truth[s->truth_count % NDI_SIM_TRUTH_RING];
    memset(t, 0, sizeof(*t));
    t->recv_ns = now_ns;
    for (unsigned r = 0; r < cnt; r++) {
        const uint8_t *rec = buf + TRUTH_HEADER + TRUTH_RECORD * r;
        uint32_t idx = rd32(rec);
        if (idx > 2)
            continue;
        t->visible[idx] = rd32(rec + 4) != 0;
        for (int i = 0; i < 3; i++)
            t->p[idx][i] = rdd(rec + 8 + 8 * i);
        for (int i = 0; i < 4; i++)
            t->q[idx][i] = rdd(rec + 32 + 8 * i);
    }
    s->truth_count++;
    return 0;
}

/* ---- replies --------------------------------------------------------------------------- */

static size_t ascii(char *payload, uint8_t *out, size_t cap)
{
    return ndi_reply_format((char *)out, cap, payload);
}

static size_t error_reply(ndi_sim *s, int code, uint8_t *out, size_t cap)
{
    char p[16];
    snprintf(p, sizeof(p), "ERROR%02X", code);
    s->errors++;
    return ascii(p, out, cap);
}

static int fail_code(const char *name)
{
    if (strcmp(name, "INIT") == 0)
        return 0x15;
    if (strcmp(name, "PINIT") == 0)
        return 0x13;
    if (strcmp(name, "PVWR") == 0)
        return NDI_ERR_TOOL_FILE;
    if (strcmp(name, "TSTART") == 0)
        return NDI_ERR_START_TRACKING;
    if (strcmp(name, "PHRQ") == 0)
        return NDI_ERR_NO_HANDLES;
    return NDI_ERR_BAD_MODE;
}

static int parse_handle(const char *a, int *k)
{
    char *end;
    char hx[3] = { a[0], a[0] ? a[1] : 0, 0 };
    long h = strtol(hx, &end, 16);
    if (strlen(hx) != 2 || *end)
        return -1;
    *k = (int)h - 0x0A;
    return 0;
}

static size_t bx_reply(ndi_sim *s, uint64_t now_ns, uint8_t *out, size_t cap)
{
    const ndi_sim_config *c = &s->cfg;
    double t = (double)now_ns * 1e-9;
    uint32_t frame = 0;
    const ndi_sim_truth *tr = NULL;
    double t_cap = 0.0;
    if (c->backend_mujoco) {
        uint64_t lat = (uint64_t)llround(c->latency * 1e9);
        uint64_t oldest = s->truth_count > NDI_SIM_TRUTH_RING ? s->truth_count - NDI_SIM_TRUTH_RING : 0;
        for (uint64_t k = s->truth_count; k > oldest; k--) {
            const ndi_sim_truth *x = &s->truth[(k - 1) % NDI_SIM_TRUTH_RING];
            if (x->recv_ns + lat <= now_ns) {
                tr = x;
                frame = (uint32_t)k;
                break;
            }
        }
    } else {
        double k = floor((t - c->latency) * c->rate);
        if (k < 0)
            k = 0;
        frame = (uint32_t)k + 1;
        t_cap = k / c->rate;
    }
    ndi_bx_reply r;
    memset(&r, 0, sizeof(r));
    r.n = (uint8_t)s->n_handles;
    double sigma = c->noise_mm / sqrt(3.0);
    for (int k = 0; k < s->n_handles; k++) {
        ndi_bx_handle *h = &r.h[k];
        h->handle = (uint8_t)(0x0A + k);
        if (!s->handle_enabled[k]) {
            h->status = NDI_HANDLE_DISABLED;
            continue;
        }
        h->port_status = NDI_PORT_OCCUPIED | NDI_PORT_INITIALIZED | NDI_PORT_ENABLED;
        h->frame_number = frame;
        int b = k < c->n_tools ? c->tool_index[k] : -1;
        int seen = b >= 0 && !c->missing[b] && frame > 0;
        if (b >= 0 && c->out_of_volume[b]) {
            h->port_status |= NDI_PORT_OUT_OF_VOLUME;
            seen = 0;
        }
        double p[3], q[4];
        if (seen && c->backend_mujoco) {
            seen = tr && tr->visible[b];
            if (seen) {
                for (int i = 0; i < 3; i++)
                    p[i] = tr->p[b][i] * 1e3;
                memcpy(q, tr->q[b], sizeof(q));
            }
        } else if (seen) {
            ndi_sim_script(b, t_cap, p, q);
        }
        if (!seen) {
            h->status = NDI_HANDLE_MISSING;
            continue;
        }
        h->status = NDI_HANDLE_VALID;
        for (int i = 0; i < 3; i++)
            h->t[i] = (float)(p[i] + sigma * gauss(c->seed, frame, b, i));
        for (int i = 0; i < 4; i++)
            h->q[i] = (float)q[i];
        h->rms = (float)c->noise_mm;
    }
    size_t len = 0;
    if (ndi_bx_encode(&r, out, cap, &len) != NDI_OK)
        return 0;
    s->bx_count++;
    s->bx_total++;
    if (c->bad_crc_every > 0 && s->bx_total % (uint64_t)c->bad_crc_every == 0) {
        out[len / 2] ^= 0x10; /* a body byte changed, its CRC kept: the CRC no longer matches */
        s->bad_crc_sent++;
    }
    return len;
}

static size_t phsr_reply(ndi_sim *s, const char *args, uint8_t *out, size_t cap)
{
    int opt = args[0] ? (int)strtol(args, NULL, 16) : 0;
    char p[NDI_LINE_MAX];
    int n = 0, k = 2;
    for (int i = 0; i < s->n_handles; i++) {
        int pick;
        switch (opt) {
        case 0: pick = 1; break;
        case 1: pick = 0; break; /* nothing to free in a simulated camera */
        case 2: pick = s->handle_loaded[i] && !s->handle_init[i]; break;
        case 3: pick = s->handle_init[i] && !s->handle_enabled[i]; break;
        case 4: pick = s->handle_enabled[i]; break;
        default: pick = 0;
        }
        if (!pick)
            continue;
        unsigned st = 0x001 | (s->handle_init[i] ? 0x010 : 0) | (s->handle_enabled[i] ? 0x020 : 0);
        k += snprintf(p + k, sizeof(p) - (size_t)k, "%02X%03X", 0x0A + i, st);
        n++;
    }
    char cnt[8];
    snprintf(cnt, sizeof(cnt), "%02X", (unsigned)n & 0xFFu);
    p[0] = cnt[0];
    p[1] = cnt[1];
    p[k] = '\0';
    return ascii(p, out, cap);
}

size_t ndi_sim_handle(ndi_sim *s, char *line, uint64_t now_ns, uint8_t *out, size_t cap)
{
    char *name, *args;
    s->commands++;
    int e = ndi_cmd_parse(line, &name, &args);
    if (e)
        return error_reply(s, e, out, cap);
    if (s->cfg.fail_cmd[0] && strcmp(name, s->cfg.fail_cmd) == 0)
        return error_reply(s, fail_code(name), out, cap);
    char ok[] = "OKAY";
    int k;
    if (strcmp(name, "INIT") == 0) {
        ndi_sim_reset_session(s);
        s->initialized = 1;
        return ascii(ok, out, cap);
    }
    if (!s->initialized)
        return error_reply(s, NDI_ERR_SYSTEM_NOT_INIT, out, cap);
    if (strcmp(name, "PHSR") == 0)
        return phsr_reply(s, args, out, cap);
    if (strcmp(name, "PHF") == 0) {
        if (parse_handle(args, &k) || k < 0 || k >= s->n_handles)
            return error_reply(s, NDI_ERR_BAD_HANDLE, out, cap);
        return ascii(ok, out, cap);
    }
    if (strcmp(name, "PHRQ") == 0) {
        if (s->tracking)
            return error_reply(s, NDI_ERR_BAD_MODE, out, cap);
        if (s->n_handles >= NDI_SIM_MAX_TOOLS)
            return error_reply(s, NDI_ERR_NO_HANDLES, out, cap);
        char p[8];
        snprintf(p, sizeof(p), "%02X", (unsigned)(0x0A + s->n_handles++) & 0xFFu);
        return ascii(p, out, cap);
    }
    if (strcmp(name, "PVWR") == 0) {
        if (strlen(args) != 2 + 4 + 128)
            return error_reply(s, NDI_ERR_PARAMS, out, cap);
        if (parse_handle(args, &k) || k < 0 || k >= s->n_handles)
            return error_reply(s, NDI_ERR_BAD_HANDLE, out, cap);
        for (const char *c = args + 2; *c; c++)
            if (!((*c >= '0' && *c <= '9') || (*c >= 'A' && *c <= 'F') || (*c >= 'a' && *c <= 'f')))
                return error_reply(s, NDI_ERR_TOOL_FILE, out, cap);
        s->handle_loaded[k] = 1; /* any tool definition file is accepted */
        return ascii(ok, out, cap);
    }
    if (strcmp(name, "PINIT") == 0) {
        if (parse_handle(args, &k) || k < 0 || k >= s->n_handles)
            return error_reply(s, NDI_ERR_BAD_HANDLE, out, cap);
        if (!s->handle_loaded[k])
            return error_reply(s, NDI_ERR_NO_TOOL, out, cap);
        s->handle_init[k] = 1;
        return ascii(ok, out, cap);
    }
    if (strcmp(name, "PENA") == 0) {
        if (strlen(args) != 3 || parse_handle(args, &k) || k < 0 || k >= s->n_handles)
            return error_reply(s, NDI_ERR_BAD_HANDLE, out, cap);
        if (args[2] != 'S' && args[2] != 'D' && args[2] != 'B')
            return error_reply(s, 0x09, out, cap);
        if (!s->handle_init[k])
            return error_reply(s, NDI_ERR_NOT_INITIALIZED, out, cap);
        s->handle_enabled[k] = 1;
        return ascii(ok, out, cap);
    }
    if (strcmp(name, "TSTART") == 0) {
        s->tracking = 1;
        return ascii(ok, out, cap);
    }
    if (strcmp(name, "TSTOP") == 0) {
        s->tracking = 0;
        return ascii(ok, out, cap);
    }
    if (strcmp(name, "BX") == 0) {
        if (!s->tracking)
            return error_reply(s, NDI_ERR_BAD_MODE, out, cap);
        if (args[0] && strtol(args, NULL, 16) != 0x0001)
            return error_reply(s, NDI_ERR_OUT_OF_RANGE, out, cap);
        if (s->cfg.bx_error_every > 0 && (s->bx_total + 1) % (uint64_t)s->cfg.bx_error_every == 0) {
            s->bx_total++;
            return error_reply(s, NDI_ERR_BAD_MODE, out, cap);
        }
        return bx_reply(s, now_ns, out, cap);
    }
    return error_reply(s, NDI_ERR_INVALID_COMMAND, out, cap);
}
