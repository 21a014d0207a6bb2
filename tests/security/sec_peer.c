/*
 * sec_peer.c - a raw DDS peer for the security tests (tests/security/run.sh;
 * docs/security.md). Not libmodicas: it says exactly what it is told to,
 * whatever host id it likes, with or without an identity.
 *
 *   sec_peer [--security DIR] [--domain N] [--partition P] [--host H]
 *            [--wait S] [--send N] [--garbage] [--raw]
 *
 * Joins the domain (with DIR: authenticated with that keystore), waits up
 * to S seconds (default 3) for the target's MDL and for its Command writer
 * to match, then writes N INIT commands (default 1) with host id H
 * (default: the identity's host id with DIR, else 12345), or with
 * --garbage N malformed samples, and collects the acknowledgements
 * addressed to it for S more seconds. --raw: hand DIR to Cyclone without
 * dds_security_check() (to see that the plugins refuse a bad keystore too). Prints one JSON line:
 *   {"mdl":0|1,"matched":n,"sent":n,"acks":n,"fail_codes":[..],"done":n,
 *    "host":H,"reason":"..."}
 * Exit codes: 0 ran (whatever it saw), 2 usage, 4 DDS could not be opened
 * (with DIR: the keystore refused; the message says why).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dds/dds.h>

#include "dds_security.h"
#include "comm/cpm_wire.h"
#include "modicas_dds.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void nap(void)
{
    struct timespec ts = { 0, 5 * 1000 * 1000 };
    nanosleep(&ts, NULL);
}

int main(int argc, char **argv)
{
    const char *sec = NULL, *partition = "modicas";
    unsigned domain = 0;
    long host = -1, nsend = 1;
    double wait = 3.0;
    int garbage = 0, raw = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--garbage")) {
            garbage = 1;
            continue;
        }
        if (!strcmp(a, "--raw")) {
            raw = 1;
            continue;
        }
        if (!v) {
            fprintf(stderr, "sec_peer: %s: needs a value (see the header of tests/security/sec_peer.c)\n", a);
            return 2;
        }
        i++;
        if (!strcmp(a, "--security")) sec = v;
        else if (!strcmp(a, "--domain")) domain = (unsigned)strtoul(v, NULL, 0);
        else if (!strcmp(a, "--partition")) partition = v;
        else if (!strcmp(a, "--host")) host = strtol(v, NULL, 0);
        else if (!strcmp(a, "--wait")) wait = strtod(v, NULL);
        else if (!strcmp(a, "--send")) nsend = strtol(v, NULL, 0);
        else {
            fprintf(stderr, "sec_peer: unknown option %s\n", a);
            return 2;
        }
    }
    dds_qos_t *pq = NULL;
    dds_security_identity id;
    memset(&id, 0, sizeof(id));
    char err[512];
    if (sec) {
        pq = dds_create_qos();
        if ((raw ? dds_security_props(pq, sec, err, sizeof(err))
                 : dds_security_qos(pq, sec, &id, err, sizeof(err))) != 0) {
            fprintf(stderr, "sec_peer: %s\n", err);
            dds_delete_qos(pq);
            return 4;
        }
    }
    if (host < 0)
        host = sec ? (long)id.host_id : 12345;
    dds_entity_t pp = dds_create_participant(domain, pq, NULL);
    if (pq)
        dds_delete_qos(pq);
    if (pp < 0) {
        fprintf(stderr, "sec_peer: create participant: %s\n", dds_strretcode(pp));
        return 4;
    }
    dds_qos_t *q = dds_create_qos();
    const char *parts[1] = { partition };
    dds_qset_partition(q, 1, parts);
    dds_entity_t pub = dds_create_publisher(pp, q, NULL);
    dds_entity_t sub = dds_create_subscriber(pp, q, NULL);
    dds_delete_qos(q);
    dds_entity_t t_cmd = dds_create_topic(pp, &modicas_dds_Command_desc, "modicas/Command", NULL, NULL);
    dds_entity_t t_ack = dds_create_topic(pp, &modicas_dds_Ack_desc, "modicas/Ack", NULL, NULL);
    dds_entity_t t_mdl = dds_create_topic(pp, &modicas_dds_Mdl_desc, "modicas/MDL", NULL, NULL);
    if (t_cmd < 0 || t_ack < 0 || t_mdl < 0) {
        fprintf(stderr, "sec_peer: create topics: %s\n", dds_strretcode(t_cmd < 0 ? t_cmd : t_ack));
        dds_delete(pp);
        return 4;
    }
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 256);
    dds_entity_t r_mdl = dds_create_reader(sub, t_mdl, q, NULL);
    dds_entity_t r_ack = dds_create_reader(sub, t_ack, q, NULL);
    dds_delete_qos(q);
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(200));
    dds_entity_t w_cmd = dds_create_writer(pub, t_cmd, q, NULL);
    dds_delete_qos(q);
    if (r_mdl < 0 || r_ack < 0 || w_cmd < 0) {
        fprintf(stderr, "sec_peer: create readers/writer: %s\n",
                dds_strretcode(w_cmd < 0 ? w_cmd : r_mdl));
        dds_delete(pp);
        return 4;
    }

    int mdl = 0, matched = 0;
    double t_end = now_s() + wait;
    while (now_s() < t_end && !(mdl && matched)) {
        void *s[1] = { NULL };
        dds_sample_info_t info[1];
        int n = dds_take(r_mdl, s, info, 1, 1);
        if (n > 0) {
            if (info[0].valid_data)
                mdl = 1;
            dds_return_loan(r_mdl, s, n);
        }
        dds_publication_matched_status_t st;
        if (dds_get_publication_matched_status(w_cmd, &st) == DDS_RETCODE_OK)
            matched = (int)st.current_count;
        nap();
    }

    uint64_t client = 0x5ec0000000000000ull ^ (uint64_t)(now_s() * 1e6);
    command c;
    memset(&c, 0, sizeof(c));
    c.kind = CMD_INIT;
    uint8_t buf[PROTO_PACKET_MAX];
    int len = cpm_encode_command(&c, buf, sizeof(buf));
    if (len < 0) {
        fprintf(stderr, "sec_peer: cannot encode INIT\n");
        dds_delete(pp);
        return 2;
    }
    long sent = 0;
    for (long k = 0; k < nsend; k++) {
        modicas_dds_Command m;
        memset(&m, 0, sizeof(m));
        m.client = client;
        m.host = (uint32_t)host;
        m.seq = (uint32_t)(k + 1);
        uint8_t junk[64];
        if (garbage) {
            for (size_t j = 0; j < sizeof(junk); j++)
                junk[j] = (uint8_t)(k * 31 + j * 7);
            m.packet._buffer = junk;
            m.packet._length = m.packet._maximum = (uint32_t)(k % (long)sizeof(junk));
        } else {
            m.packet._buffer = buf;
            m.packet._length = m.packet._maximum = (uint32_t)len;
        }
        if (dds_write(w_cmd, &m) == DDS_RETCODE_OK)
            sent++;
    }

    int acks = 0, done = 0, nfail = 0;
    int codes[16];
    ack last;
    memset(&last, 0, sizeof(last));
    t_end = now_s() + wait;
    while (now_s() < t_end && acks < sent) {
        void *s[8] = { NULL };
        dds_sample_info_t info[8];
        int n = dds_take(r_ack, s, info, 8, 8);
        for (int i = 0; i < n; i++) {
            const modicas_dds_Ack *a = s[i];
            if (!info[i].valid_data || a->client != client)
                continue;
            ack x;
            if (cpm_decode_ack(a->packet._buffer, a->packet._length, &x) != 0)
                continue;
            acks++;
            last = x;
            if (x.kind == ACK_CMD_FAIL && nfail < 16)
                codes[nfail++] = (int)x.code;
            else if (x.kind == ACK_CMD_DONE)
                done++;
        }
        if (n > 0)
            dds_return_loan(r_ack, s, n);
        else
            nap();
    }
    printf("{\"mdl\":%d,\"matched\":%d,\"sent\":%ld,\"acks\":%d,\"done\":%d,\"host\":%ld,\"fail_codes\":[",
           mdl, matched, sent, acks, done, host);
    for (int i = 0; i < nfail; i++)
        printf("%s%d", i ? "," : "", codes[i]);
    printf("],\"reason\":\"");
    for (const char *p = last.reason; *p; p++)
        if (*p != '"' && *p != '\\')
            putchar(*p);
    printf("\"}\n");
    dds_delete(pp);
    return 0;
}
