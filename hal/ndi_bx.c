/*
 * ndi_bx.c - see ndi_bx.h.
 */
#include "ndi_bx.h"

#include <stdio.h>
#include <string.h>

_Static_assert(sizeof(float) == 4, "BX floats are IEEE 754 binary32");

uint16_t ndi_crc16(uint16_t crc, const void *data, size_t n)
{
    const uint8_t *p = data;
    for (size_t i = 0; i < n; i++) {
        crc ^= p[i];
        for (int b = 0; b < 8; b++)
            crc = (uint16_t)((crc & 1u) ? (crc >> 1) ^ 0xA001u : crc >> 1);
    }
    return crc;
}

/* ---- little-endian helpers -------------------------------------------------------- */

static uint16_t rd16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static float rdf(const uint8_t *p)
{
    uint32_t u = rd32(p);
    float f;
    memcpy(&f, &u, 4);
    return f;
}
static void wr16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static void wr32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}
static void wrf(uint8_t *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    wr32(p, u);
}

/* ---- BX ------------------------------------------------------------------------------ */

int ndi_bx_size(const uint8_t *buf, size_t n, size_t *total)
{
    if (n < NDI_BX_HEADER)
        return NDI_E_SHORT;
    if (rd16(buf) != NDI_BX_MAGIC)
        return NDI_E_MAGIC;
    if (ndi_crc16(0, buf, 4) != rd16(buf + 4))
        return NDI_E_HDR_CRC;
    size_t body = rd16(buf + 2);
    if (body > NDI_BX_MAX_BYTES - NDI_BX_HEADER - 2 || body < 3)
        return NDI_E_MALFORMED;
    *total = NDI_BX_HEADER + body + 2;
    return NDI_OK;
}

int ndi_bx_parse(const uint8_t *buf, size_t n, ndi_bx_reply *r)
{
    size_t total;
    int rc = ndi_bx_size(buf, n, &total);
    if (rc != NDI_OK)
        return rc;
    if (n < total)
        return NDI_E_SHORT;
    if (n > total)
        return NDI_E_MALFORMED;
    const uint8_t *body = buf + NDI_BX_HEADER;
    size_t blen = total - NDI_BX_HEADER - 2;
    if (ndi_crc16(0, body, blen) != rd16(buf + total - 2))
        return NDI_E_BODY_CRC;
    memset(r, 0, sizeof(*r));
    size_t k = 0;
    r->n = body[k++];
    if (r->n > NDI_BX_MAX_HANDLES)
        return NDI_E_MALFORMED;
    for (unsigned i = 0; i < r->n; i++) {
        ndi_bx_handle *h = &r->h[i];
        if (k + 2 > blen)
            return NDI_E_MALFORMED;
        h->handle = body[k++];
        h->status = body[k++];
        if (h->status == NDI_HANDLE_DISABLED)
            continue;
        if (h->status == NDI_HANDLE_VALID) {
            if (k + 32 > blen)
                return NDI_E_MALFORMED;
            for (int j = 0; j < 4; j++)
                h->q[j] = rdf(body + k + 4 * j);
            for (int j = 0; j < 3; j++)
                h->t[j] = rdf(body + k + 16 + 4 * j);
            h->rms = rdf(body + k + 28);
            k += 32;
        } else if (h->status != NDI_HANDLE_MISSING) {
            return NDI_E_MALFORMED;
        }
        if (k + 8 > blen)
            return NDI_E_MALFORMED;
        h->port_status = rd32(body + k);
        h->frame_number = rd32(body + k + 4);
        k += 8;
    }
    if (k + 2 != blen)
        return NDI_E_MALFORMED;
    r->system_status = rd16(body + k);
    return NDI_OK;
}

int ndi_bx_encode(const ndi_bx_reply *r, uint8_t *out, size_t cap, size_t *len)
{
    if (r->n > NDI_BX_MAX_HANDLES)
        return NDI_E_MALFORMED;
    uint8_t tmp[NDI_BX_MAX_BYTES];
    uint8_t *body = tmp + NDI_BX_HEADER;
    size_t k = 0;
    body[k++] = r->n;
    for (unsigned i = 0; i < r->n; i++) {
        const ndi_bx_handle *h = &r->h[i];
        body[k++] = h->handle;
        body[k++] = h->status;
        if (h->status == NDI_HANDLE_DISABLED)
            continue;
        if (h->status == NDI_HANDLE_VALID) {
            for (int j = 0; j < 4; j++)
                wrf(body + k + 4 * j, h->q[j]);
            for (int j = 0; j < 3; j++)
                wrf(body + k + 16 + 4 * j, h->t[j]);
            wrf(body + k + 28, h->rms);
            k += 32;
        } else if (h->status != NDI_HANDLE_MISSING) {
            return NDI_E_MALFORMED;
        }
        wr32(body + k, h->port_status);
        wr32(body + k + 4, h->frame_number);
        k += 8;
    }
    wr16(body + k, r->system_status);
    k += 2;
    size_t total = NDI_BX_HEADER + k + 2;
    if (total > cap)
        return NDI_E_SPACE;
    wr16(tmp, NDI_BX_MAGIC);
    wr16(tmp + 2, (uint16_t)k);
    wr16(tmp + 4, ndi_crc16(0, tmp, 4));
    wr16(body + k, ndi_crc16(0, body, k));
    memcpy(out, tmp, total);
    *len = total;
    return NDI_OK;
}

/* ---- ASCII ----------------------------------------------------------------------------- */

static int hexval(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    return -1;
}

static int hex4(const char *s, uint16_t *v)
{
    unsigned x = 0;
    for (int i = 0; i < 4; i++) {
        int d = hexval(s[i]);
        if (d < 0)
            return -1;
        x = x << 4 | (unsigned)d;
    }
    *v = (uint16_t)x;
    return 0;
}

size_t ndi_cmd_format(char *out, size_t cap, const char *name, const char *args)
{
    int n = snprintf(out, cap, "%s:%s", name, args ? args : "");
    if (n < 0 || (size_t)n + 6 > cap)
        return 0;
    uint16_t crc = ndi_crc16(0, out, (size_t)n);
    snprintf(out + n, cap - (size_t)n, "%04X\r", crc);
    return (size_t)n + 5;
}

int ndi_cmd_parse(char *line, char **name, char **args)
{
    size_t n = strlen(line);
    size_t sep = strcspn(line, ": ");
    if (sep == 0 || sep > 8)
        return NDI_ERR_INVALID_COMMAND;
    for (size_t i = 0; i < sep; i++)
        if (!((line[i] >= 'A' && line[i] <= 'Z') || (line[i] >= '0' && line[i] <= '9')))
            return NDI_ERR_INVALID_COMMAND;
    if (line[sep] == ':') {
        uint16_t want;
        if (n < sep + 5 || hex4(line + n - 4, &want) != 0)
            return NDI_ERR_BAD_CRC;
        if (ndi_crc16(0, line, n - 4) != want)
            return NDI_ERR_BAD_CRC;
        line[n - 4] = '\0';
    }
    if (line[sep] == '\0') {
        *args = line + sep;
    } else {
        line[sep] = '\0';
        *args = line + sep + 1;
    }
    *name = line;
    return 0;
}

size_t ndi_reply_format(char *out, size_t cap, const char *payload)
{
    size_t n = strlen(payload);
    if (n + 6 > cap)
        return 0;
    memcpy(out, payload, n);
    snprintf(out + n, cap - n, "%04X\r", ndi_crc16(0, payload, n));
    return n + 5;
}

int ndi_reply_check(const char *line, size_t n, size_t *payload_len)
{
    uint16_t want;
    if (n < 4 || hex4(line + n - 4, &want) != 0)
        return NDI_E_MALFORMED;
    if (ndi_crc16(0, line, n - 4) != want)
        return NDI_E_BODY_CRC;
    *payload_len = n - 4;
    return NDI_OK;
}

int ndi_reply_error(const char *payload, size_t n)
{
    if (n < 5 || memcmp(payload, "ERROR", 5) != 0)
        return 0;
    if (n != 7)
        return -1;
    int a = hexval(payload[5]), b = hexval(payload[6]);
    if (a < 0 || b < 0 || (a == 0 && b == 0))
        return -1;
    return a * 16 + b;
}

const char *ndi_error_text(int code)
{
    switch (code) {
    case NDI_ERR_INVALID_COMMAND: return "invalid command";
    case NDI_ERR_TOO_LONG: return "command too long";
    case 0x03: return "command too short";
    case NDI_ERR_BAD_CRC: return "invalid CRC calculated for command";
    case 0x05: return "time-out on command execution";
    case NDI_ERR_PARAMS: return "incorrect number of command parameters";
    case NDI_ERR_BAD_HANDLE: return "invalid port handle selected";
    case 0x09: return "invalid tracking priority selected";
    case NDI_ERR_BAD_MODE: return "command is invalid while in the current operating mode";
    case NDI_ERR_NO_TOOL: return "no tool is assigned to the selected port handle";
    case NDI_ERR_NOT_INITIALIZED: return "selected port handle not initialized";
    case NDI_ERR_NOT_ENABLED: return "selected port handle not enabled";
    case NDI_ERR_SYSTEM_NOT_INIT: return "system not initialized";
    case 0x11: return "unable to stop tracking";
    case NDI_ERR_START_TRACKING: return "unable to start tracking";
    case 0x13: return "unable to initialize the tool";
    case 0x15: return "unable to initialize the measurement system";
    case NDI_ERR_OUT_OF_RANGE: return "command parameter out of range";
    case NDI_ERR_NO_HANDLES: return "all handles have been allocated";
    case NDI_ERR_TOOL_FILE: return "tool definition file error";
    default: return "unknown error code";
    }
}

const char *ndi_strstatus(int status)
{
    switch (status) {
    case NDI_OK: return "ok";
    case NDI_E_SHORT: return "reply incomplete";
    case NDI_E_MAGIC: return "no BX start sequence";
    case NDI_E_HDR_CRC: return "BX header CRC mismatch";
    case NDI_E_BODY_CRC: return "CRC mismatch";
    case NDI_E_MALFORMED: return "malformed reply";
    case NDI_E_SPACE: return "buffer too small";
    default: return "unknown";
    }
}
