/*
 * fuzz_ndi_bx - the NDI byte level (hal/ndi_bx.h, docs/ndi.md): BX replies
 * and ASCII reply and command lines as a tracker or a client might send them.
 *
 * Properties besides "no crash": a BX reply that parses re-encodes to the
 * same bytes (the layout has one form) and ndi_bx_size agrees on its length;
 * a refused one is refused with one of the documented codes; an ASCII reply
 * that passes its CRC check has a payload of n - 4 bytes whose CRC is the
 * last four digits; an ERROR code is 1..255 or -1; ndi_cmd_parse leaves name
 * and args inside the line, the name [A-Z0-9]{1,8}.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ndi_bx.h"

#define CHECK(c)                                                                  \
    do {                                                                          \
        if (!(c)) {                                                               \
            fprintf(stderr, "fuzz_ndi_bx: property failed: %s (line %d)\n", #c, __LINE__); \
            abort();                                                              \
        }                                                                         \
    } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t n)
{
    /* BX */
    ndi_bx_reply r;
    int rc = ndi_bx_parse(data, n, &r);
    CHECK(rc == NDI_OK || rc == NDI_E_SHORT || rc == NDI_E_MAGIC || rc == NDI_E_HDR_CRC ||
          rc == NDI_E_BODY_CRC || rc == NDI_E_MALFORMED);
    if (rc == NDI_OK) {
        size_t total = 0;
        CHECK(ndi_bx_size(data, n, &total) == NDI_OK && total == n);
        uint8_t out[NDI_BX_MAX_BYTES];
        size_t len = 0;
        CHECK(ndi_bx_encode(&r, out, sizeof(out), &len) == NDI_OK);
        CHECK(len == n && memcmp(out, data, n) == 0);
    }
    /* an ASCII reply line (without its CR) */
    size_t plen = 0;
    rc = ndi_reply_check((const char *)data, n, &plen);
    CHECK(rc == NDI_OK || rc == NDI_E_BODY_CRC || rc == NDI_E_MALFORMED);
    if (rc == NDI_OK) {
        CHECK(plen + 4 == n);
        char hex[8];
        snprintf(hex, sizeof(hex), "%04X", ndi_crc16(0, data, plen));
        CHECK(strncasecmp(hex, (const char *)data + plen, 4) == 0);
        int code = ndi_reply_error((const char *)data, plen);
        CHECK(code >= -1 && code <= 255);
        CHECK(ndi_error_text(code) != NULL);
    }
    /* a command line as ndi-sim receives it */
    if (n < NDI_LINE_MAX) {
        char line[NDI_LINE_MAX];
        memcpy(line, data, n);
        line[n] = '\0';
        char *name = NULL, *args = NULL;
        if (ndi_cmd_parse(line, &name, &args) == 0) {
            size_t ln = strlen(name);
            CHECK(name == line && ln >= 1 && ln <= 8);
            for (size_t i = 0; i < ln; i++)
                CHECK((name[i] >= 'A' && name[i] <= 'Z') || (name[i] >= '0' && name[i] <= '9'));
            CHECK(args >= line && args <= line + n);
        }
    }
    return 0;
}
