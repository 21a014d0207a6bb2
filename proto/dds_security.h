/*
 * dds_security.h - DDS Security for a participant of modicas, target or
 * host (docs/security.md): Cyclone's built-in plugins as Debian ships them
 * (authentication PKI-DH, access control, cryptography AES-GCM), configured
 * by participant QoS properties from a keystore directory, so no Cyclone
 * configuration file is needed.
 *
 * A keystore directory is the layout of ROS 2's sros2, one per identity:
 *
 *   DIR/cert.pem                 the identity's certificate (signed by the identity CA)
 *   DIR/key.pem                  its private key
 *   DIR/identity_ca.cert.pem     the identity CA
 *   DIR/permissions_ca.cert.pem  the permissions CA
 *   DIR/governance.p7s           the domain's rules, signed by the permissions CA
 *   DIR/permissions.p7s          what this identity may publish and read, signed
 *
 * dds_security_check()   reads the keystore with OpenSSL before Cyclone
 *                        does, so that a refusal says why: a file missing, a
 *                        plugin missing, a certificate of another CA or
 *                        expired or not yet valid, a key that is not the
 *                        certificate's, governance or permissions whose
 *                        signature does not verify (tampered, other CA).
 *                        Fills the identity (subject, host id) on success.
 * dds_security_qos()     dds_security_check(), then sets the dds.sec.*
 *                        properties on a participant QoS.
 * dds_security_host_id_of_guid()  the host id that a participant's GUID
 *                        stands for (see below); 0 if the GUID is not one of
 *                        an authenticated participant (its first bit clear).
 *
 * The host id binding. The PKI-DH plugin makes a participant's GUID prefix
 * from its certificate (DDS Security 1.1, 9.3.3; Cyclone 0.10.2
 * authentication.c get_adjusted_participant_guid): the first bit set, then
 * the first 47 bits of SHA-256(DER subject name); and during the handshake
 * it refuses a peer whose GUID does not match its certificate
 * (validate_pdata). So with security, the host id of an identity is the
 * first 32 bits of SHA-256(DER subject name), big-endian (0 -> 1): the host
 * computes it from its certificate, the target from the participant GUID
 * of the writer of each Command, and the target refuses a Command whose
 * host field is another one. No host can claim another's host id.
 *
 * Environment: MODICAS_SECURITY_PLUGINS overrides the plugin directory
 * (default DDS_SECURITY_PLUGIN_DIR_DEFAULT, Debian's libddsc0debian).
 *
 * Errors: every function returns 0 or -1 with a message in err (never
 * NULL-terminated beyond errlen). Start-up only: these allocate.
 */
#ifndef MODICAS_DDS_SECURITY_H
#define MODICAS_DDS_SECURITY_H

#include <stddef.h>
#include <stdint.h>

#include <dds/dds.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DDS_SECURITY_PLUGIN_DIR_DEFAULT "/usr/lib/x86_64-linux-gnu/libddsc0debian"
#define DDS_SECURITY_SUBJECT_MAX 256

typedef struct {
    char subject[DDS_SECURITY_SUBJECT_MAX]; /* RFC 2253, e.g. "C=DE,O=...,CN=operator" */
    uint32_t host_id;                       /* SHA-256(DER subject)[0..3], big-endian; never 0 */
    double not_after;                       /* the certificate's end [s since 1970] */
} dds_security_identity;

/* Checks the keystore DIR (see above); on success fills *id (may be NULL). */
int dds_security_check(const char *dir, dds_security_identity *id, char *err, size_t errlen);

/* dds_security_check(), then the dds.sec.* properties into qos. */
int dds_security_qos(dds_qos_t *qos, const char *dir, dds_security_identity *id, char *err,
                     size_t errlen);

/* The properties only, without dds_security_check(): for the tests that
 * show Cyclone's plugins refuse a bad keystore on their own, too. */
int dds_security_props(dds_qos_t *qos, const char *dir, char *err, size_t errlen);

/* The host id a participant GUID (16 bytes, as dds_guid_t) stands for; 0
 * if its first bit is clear (not the GUID of an authenticated participant). */
uint32_t dds_security_host_id_of_guid(const uint8_t guid[16]);

#ifdef __cplusplus
}
#endif

#endif
