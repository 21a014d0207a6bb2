/*
 * fuzz_xml.c - libFuzzer harness for the external producer's decoder
 * (host_tools/console/ext_producer.c: ext_translate, ext_format_reply;
 * docs/external-interface.md). Built by mk/xml.mk, run by `make fuzz-test`
 * as the harness `xml`.
 *
 * Properties besides "no crash, no leak":
 *   - a message is either translated or answered with an error reply, never
 *     both or neither;
 *   - a translated request's line is one line of printable ASCII within
 *     CEV_LINE_MAX, one of PTP / LIN / GVF / GET / STOP, and but for GVF (the
 *     client's own words) it parses with proto_text_command, the consumer's
 *     parser; wait only on ptp, lin, gvf;
 *   - the producer's error reply, and a consumer's reply built from the same
 *     bytes (any status, reason, data, kind), is one line, well-formed, and
 *     valid against proto/external.xsd as a <reply>.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libxml/parser.h>
#include <libxml/xmlschemas.h>

#include "console_event.h"
#include "ext_producer.h"
#include "external_xsd.h"
#include "proto_text.h"

/* the consumer is not linked: the harness never starts a producer */
int cev_submit(struct console *c, const cev_request *rq, cev_reply_fn fn, void *ctx)
{
    (void)c, (void)rq, (void)fn, (void)ctx;
    return -1;
}
int cev_external_granted(const struct console *c)
{
    (void)c;
    return 0;
}

static ext_codec *g_codec;
static xmlSchemaPtr g_schema;
static xmlSchemaValidCtxtPtr g_valid;

#if LIBXML_VERSION >= 21200
static void quiet(void *ctx, const xmlError *e)
#else
static void quiet(void *ctx, xmlErrorPtr e)
#endif
{
    (void)ctx, (void)e;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    char err[256];
    if (ext_codec_new(&g_codec, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_xml: %s\n", err);
        abort();
    }
    /* the oracle for replies: the schema loaded a second time, on its own */
    xmlSchemaParserCtxtPtr pc =
        xmlSchemaNewMemParserCtxt((const char *)proto_external_xsd, (int)proto_external_xsd_len);
    g_schema = xmlSchemaParse(pc);
    xmlSchemaFreeParserCtxt(pc);
    g_valid = xmlSchemaNewValidCtxt(g_schema);
    if (!g_valid) abort();
    xmlSchemaSetValidStructuredErrors(g_valid, quiet, NULL);
    return 0;
}

static void reply_valid(const char *line)
{
    size_t n = strlen(line);
    if (n == 0 || strchr(line, '\n') || strchr(line, '\r')) {
        fprintf(stderr, "reply is not one line: %s\n", line);
        abort();
    }
    xmlDocPtr doc = xmlReadMemory(line, (int)n, NULL, NULL, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
    if (!doc) {
        fprintf(stderr, "reply not well-formed: %s\n", line);
        abort();
    }
    xmlNodePtr root = xmlDocGetRootElement(doc);
    int ok = root && strcmp((const char *)root->name, "reply") == 0 && xmlSchemaValidateDoc(g_valid, doc) == 0;
    xmlFreeDoc(doc);
    if (!ok) {
        fprintf(stderr, "reply not valid: %s\n", line);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    cev_request rq;
    memset(&rq, 0x5a, sizeof rq);
    rq.line[0] = 0;
    char kind = 'x';
    char reply[2048];
    reply[0] = 0;
    int rc = ext_translate(g_codec, (const char *)data, size, &rq, &kind, reply, sizeof reply);
    if (rc == 0) {
        size_t n = strnlen(rq.line, sizeof rq.line);
        if (n == 0 || n >= sizeof rq.line) abort();
        for (size_t i = 0; i < n; i++)
            if ((unsigned char)rq.line[i] < 0x20) abort();
        int gvf = strncmp(rq.line, "GVF ", 4) == 0;
        int motion = gvf || strncmp(rq.line, "PTP ", 4) == 0 || strncmp(rq.line, "LIN ", 4) == 0;
        if (!motion && strncmp(rq.line, "GET ", 4) != 0 && strcmp(rq.line, "STOP") != 0) abort();
        if (!motion && rq.wait) abort();
        if ((kind != 0) != (strncmp(rq.line, "GET ", 4) == 0)) abort();
        if (!gvf) {
            proto_command c;
            char err[256];
            if (proto_text_command(rq.line, &c, err, sizeof err) != 0) {
                fprintf(stderr, "the producer made a line the parser refuses: %s: %s\n", rq.line, err);
                abort();
            }
        }
    } else if (rc == -1) {
        reply_valid(reply);
    } else {
        abort();
    }

    /* a consumer's reply from the same bytes */
    cev_reply r;
    memset(&r, 0, sizeof r);
    if (size >= 3) {
        r.status = (cev_status)(data[0] % 4);
        const char kinds[4] = {0, 'j', 't', 's'};
        char k = kinds[data[1] % 4];
        r.id = data[2];
        r.code = (int)data[0] - 128;
        size_t half = (size - 3) / 2;
        size_t nr = half < sizeof r.reason - 1 ? half : sizeof r.reason - 1;
        size_t nd = size - 3 - half < sizeof r.data - 1 ? size - 3 - half : sizeof r.data - 1;
        memcpy(r.reason, data + 3, nr);
        memcpy(r.data, data + 3 + half, nd);
        char out[2048];
        ext_format_reply(&r, k, out, sizeof out);
        reply_valid(out);
    }
    return 0;
}
