/*
 * dds_security.c - see dds_security.h; docs/security.md.
 */
#include "dds_security.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/sha.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#define PATH_MAX_SEC 1024

static const char *const kFiles[] = { "cert.pem", "key.pem", "identity_ca.cert.pem",
                                      "permissions_ca.cert.pem", "governance.p7s",
                                      "permissions.p7s" };

static const char *const kPlugins[3][3] = {
    { "auth", "libdds_security_auth.so", "authentication" },
    { "access", "libdds_security_ac.so", "access_control" },
    { "crypto", "libdds_security_crypto.so", "crypto" },
};

static void set_err(char *err, size_t errlen, const char *fmt, const char *a, const char *b,
                    const char *c)
{
    if (err && errlen)
        snprintf(err, errlen, fmt, a, b ? b : "", c ? c : "");
}

static int path_of(char *out, size_t cap, const char *dir, const char *file)
{
    int n = snprintf(out, cap, "%s/%s", dir, file);
    return n > 0 && (size_t)n < cap ? 0 : -1;
}

static void subject_string(X509 *c, char *out, size_t cap)
{
    out[0] = '\0';
    BIO *b = BIO_new(BIO_s_mem());
    if (!b)
        return;
    X509_NAME_print_ex(b, X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
    int n = BIO_read(b, out, (int)cap - 1);
    out[n > 0 ? n : 0] = '\0';
    BIO_free(b);
}

static X509 *read_cert(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return NULL;
    X509 *c = PEM_read_X509(f, NULL, NULL, NULL);
    fclose(f);
    return c;
}

static double asn1_time_s(const ASN1_TIME *t)
{
    struct tm tm;
    memset(&tm, 0, sizeof(tm));
    if (ASN1_TIME_to_tm(t, &tm) != 1)
        return 0;
    return (double)timegm(&tm);
}

static void asn1_time_text(const ASN1_TIME *t, char *out, size_t cap)
{
    struct tm tm;
    memset(&tm, 0, sizeof(tm));
    if (ASN1_TIME_to_tm(t, &tm) != 1 || strftime(out, cap, "%Y-%m-%d %H:%M:%S UTC", &tm) == 0)
        snprintf(out, cap, "?");
}

/* The identity certificate against the identity CA, with the reason. */
static int check_identity(const char *dir, X509 *cert, X509 *ca, char *err, size_t errlen)
{
    char subj[DDS_SECURITY_SUBJECT_MAX], casubj[DDS_SECURITY_SUBJECT_MAX];
    char what[2 * DDS_SECURITY_SUBJECT_MAX + 128];
    subject_string(cert, subj, sizeof(subj));
    subject_string(ca, casubj, sizeof(casubj));
    X509_STORE *store = X509_STORE_new();
    X509_STORE_CTX *ctx = X509_STORE_CTX_new();
    int ok = store && ctx && X509_STORE_add_cert(store, ca) == 1 &&
             X509_STORE_CTX_init(ctx, store, cert, NULL) == 1;
    int vr = ok ? X509_verify_cert(ctx) : -1;
    int code = ctx ? X509_STORE_CTX_get_error(ctx) : 0;
    X509_STORE_CTX_free(ctx);
    X509_STORE_free(store);
    if (vr == 1)
        return 0;
    if (code == X509_V_ERR_CERT_HAS_EXPIRED || code == X509_V_ERR_CERT_NOT_YET_VALID) {
        char t[64];
        int expired = code == X509_V_ERR_CERT_HAS_EXPIRED;
        asn1_time_text(expired ? X509_get0_notAfter(cert) : X509_get0_notBefore(cert), t, sizeof(t));
        snprintf(what, sizeof(what), "%s %s", expired ? "expired on" : "not valid before", t);
    } else if (code == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY ||
               code == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT ||
               code == X509_V_ERR_CERT_SIGNATURE_FAILURE ||
               code == X509_V_ERR_UNABLE_TO_VERIFY_LEAF_SIGNATURE) {
        char issuer[DDS_SECURITY_SUBJECT_MAX];
        BIO *b = BIO_new(BIO_s_mem());
        issuer[0] = '\0';
        if (b) {
            X509_NAME_print_ex(b, X509_get_issuer_name(cert), 0, XN_FLAG_RFC2253);
            int n = BIO_read(b, issuer, (int)sizeof(issuer) - 1);
            issuer[n > 0 ? n : 0] = '\0';
            BIO_free(b);
        }
        snprintf(what, sizeof(what), "not signed by the identity CA \"%s\" (issuer \"%s\")", casubj,
                 issuer);
    } else {
        snprintf(what, sizeof(what), "not accepted by the identity CA \"%s\": %s", casubj,
                 vr < 0 ? "OpenSSL failed" : X509_verify_cert_error_string(code));
    }
    if (err && errlen)
        snprintf(err, errlen, "security: %s/cert.pem (\"%s\") refused: %s", dir, subj, what);
    return -1;
}

/* A signed document (S/MIME, as `openssl smime -sign -text` writes it)
 * against the permissions CA. */
static int check_signed(const char *dir, const char *file, X509 *pca, char *err, size_t errlen)
{
    char path[PATH_MAX_SEC];
    if (path_of(path, sizeof(path), dir, file) != 0) {
        set_err(err, errlen, "security: %s/%s: path too long", dir, file, NULL);
        return -1;
    }
    BIO *in = BIO_new_file(path, "r");
    BIO *content = NULL;
    PKCS7 *p7 = in ? SMIME_read_PKCS7(in, &content) : NULL;
    X509_STORE *store = X509_STORE_new();
    BIO *out = BIO_new(BIO_s_mem());
    int ok = 0;
    if (p7 && store && out && X509_STORE_add_cert(store, pca) == 1) {
        /* PKCS7_TEXT: the signed text carries a MIME header, as signed.
         * The signer's certificate must chain to the permissions CA. */
        ok = PKCS7_verify(p7, NULL, store, content, out, PKCS7_TEXT) == 1;
    }
    unsigned long e = ERR_peek_last_error();
    char why[256];
    ERR_error_string_n(e, why, sizeof(why));
    ERR_clear_error();
    BIO_free(out);
    X509_STORE_free(store);
    PKCS7_free(p7);
    BIO_free(content);
    BIO_free(in);
    if (ok)
        return 0;
    if (err && errlen) {
        if (!p7)
            snprintf(err, errlen, "security: %s/%s is not an S/MIME signed document", dir, file);
        else
            snprintf(err, errlen,
                     "security: %s/%s: the signature does not verify against the permissions CA "
                     "(%s/permissions_ca.cert.pem): the document was changed after signing, or "
                     "another CA signed it (%s)",
                     dir, file, dir, why);
    }
    return -1;
}

static const char *plugin_dir(void)
{
    const char *e = getenv("MODICAS_SECURITY_PLUGINS");
    return e && *e ? e : DDS_SECURITY_PLUGIN_DIR_DEFAULT;
}

int dds_security_check(const char *dir, dds_security_identity *id, char *err, size_t errlen)
{
    char path[PATH_MAX_SEC];
    if (!dir || !*dir) {
        set_err(err, errlen, "security: no keystore directory given", NULL, NULL, NULL);
        return -1;
    }
    for (size_t i = 0; i < sizeof(kFiles) / sizeof(kFiles[0]); i++) {
        if (path_of(path, sizeof(path), dir, kFiles[i]) != 0 || access(path, R_OK) != 0) {
            set_err(err, errlen,
                    "security: %s/%s is missing or unreadable (a keystore has cert.pem, key.pem, "
                    "identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s, "
                    "permissions.p7s; make pki writes test ones into build/pki/)",
                    dir, kFiles[i], NULL);
            return -1;
        }
    }
    const char *pd = plugin_dir();
    for (int i = 0; i < 3; i++) {
        if (path_of(path, sizeof(path), pd, kPlugins[i][1]) != 0 || access(path, R_OK) != 0) {
            set_err(err, errlen,
                    "security: the DDS Security plugin %s/%s is missing (Debian package "
                    "libddsc0debian; another directory: MODICAS_SECURITY_PLUGINS)",
                    pd, kPlugins[i][1], NULL);
            return -1;
        }
    }

    int rc = -1;
    X509 *cert = NULL, *ca = NULL, *pca = NULL;
    EVP_PKEY *key = NULL;
    path_of(path, sizeof(path), dir, "cert.pem");
    if (!(cert = read_cert(path))) {
        set_err(err, errlen, "security: %s/cert.pem is not a PEM certificate", dir, NULL, NULL);
        goto out;
    }
    path_of(path, sizeof(path), dir, "identity_ca.cert.pem");
    if (!(ca = read_cert(path))) {
        set_err(err, errlen, "security: %s/identity_ca.cert.pem is not a PEM certificate", dir, NULL,
                NULL);
        goto out;
    }
    path_of(path, sizeof(path), dir, "permissions_ca.cert.pem");
    if (!(pca = read_cert(path))) {
        set_err(err, errlen, "security: %s/permissions_ca.cert.pem is not a PEM certificate", dir,
                NULL, NULL);
        goto out;
    }
    path_of(path, sizeof(path), dir, "key.pem");
    FILE *f = fopen(path, "r");
    if (f) {
        key = PEM_read_PrivateKey(f, NULL, NULL, NULL);
        fclose(f);
    }
    if (!key) {
        set_err(err, errlen, "security: %s/key.pem is not an unencrypted PEM private key", dir, NULL,
                NULL);
        goto out;
    }
    if (X509_check_private_key(cert, key) != 1) {
        set_err(err, errlen, "security: %s/key.pem is not the key of %s/cert.pem", dir, dir, NULL);
        goto out;
    }
    if (check_identity(dir, cert, ca, err, errlen) != 0 ||
        check_signed(dir, "governance.p7s", pca, err, errlen) != 0 ||
        check_signed(dir, "permissions.p7s", pca, err, errlen) != 0)
        goto out;

    if (id) {
        memset(id, 0, sizeof(*id));
        subject_string(cert, id->subject, sizeof(id->subject));
        unsigned char *der = NULL;
        int n = i2d_X509_NAME(X509_get_subject_name(cert), &der);
        if (n <= 0) {
            set_err(err, errlen, "security: %s/cert.pem: subject not encodable", dir, NULL, NULL);
            goto out;
        }
        unsigned char h[SHA256_DIGEST_LENGTH];
        SHA256(der, (size_t)n, h);
        OPENSSL_free(der);
        id->host_id = (uint32_t)h[0] << 24 | (uint32_t)h[1] << 16 | (uint32_t)h[2] << 8 | h[3];
        if (id->host_id == 0)
            id->host_id = 1;
        id->not_after = asn1_time_s(X509_get0_notAfter(cert));
    }
    rc = 0;
out:
    ERR_clear_error();
    EVP_PKEY_free(key);
    X509_free(pca);
    X509_free(ca);
    X509_free(cert);
    return rc;
}

static void prop_file(dds_qos_t *qos, const char *name, const char *dir, const char *file)
{
    char v[PATH_MAX_SEC * 2 + 8];
    snprintf(v, sizeof(v), "file:%s/%s", dir, file);
    dds_qset_prop(qos, name, v);
}

int dds_security_qos(dds_qos_t *qos, const char *dir, dds_security_identity *id, char *err,
                     size_t errlen)
{
    if (dds_security_check(dir, id, err, errlen) != 0)
        return -1;
    return dds_security_props(qos, dir, err, errlen);
}

int dds_security_props(dds_qos_t *qos, const char *dir, char *err, size_t errlen)
{
    /* Cyclone opens these itself; an absolute directory keeps the meaning
     * if the process changes its working directory. */
    char abs[PATH_MAX_SEC];
    if (!realpath(dir, abs)) {
        set_err(err, errlen, "security: %s: cannot resolve the directory", dir, NULL, NULL);
        return -1;
    }
    const char *pd = plugin_dir();
    char v[PATH_MAX_SEC + 64];
    for (int i = 0; i < 3; i++) {
        char name[64];
        snprintf(name, sizeof(name), "dds.sec.%s.library.path", kPlugins[i][0]);
        snprintf(v, sizeof(v), "%s/%s", pd, kPlugins[i][1]);
        dds_qset_prop(qos, name, v);
        snprintf(name, sizeof(name), "dds.sec.%s.library.init", kPlugins[i][0]);
        snprintf(v, sizeof(v), "init_%s", kPlugins[i][2]);
        dds_qset_prop(qos, name, v);
        snprintf(name, sizeof(name), "dds.sec.%s.library.finalize", kPlugins[i][0]);
        snprintf(v, sizeof(v), "finalize_%s", kPlugins[i][2]);
        dds_qset_prop(qos, name, v);
    }
    prop_file(qos, "dds.sec.auth.identity_ca", abs, "identity_ca.cert.pem");
    prop_file(qos, "dds.sec.auth.identity_certificate", abs, "cert.pem");
    prop_file(qos, "dds.sec.auth.private_key", abs, "key.pem");
    prop_file(qos, "dds.sec.access.permissions_ca", abs, "permissions_ca.cert.pem");
    prop_file(qos, "dds.sec.access.governance", abs, "governance.p7s");
    prop_file(qos, "dds.sec.access.permissions", abs, "permissions.p7s");
    return 0;
}

uint32_t dds_security_host_id_of_guid(const uint8_t guid[16])
{
    if (!(guid[0] & 0x80))
        return 0;
    uint64_t p = 0;
    for (int i = 0; i < 6; i++)
        p = p << 8 | guid[i];
    /* bit 47 is the flag; bits 46..0 are SHA-256(subject) bits 0..46 */
    uint32_t h = (uint32_t)((p >> 15) & 0xffffffffu);
    return h ? h : 1;
}
