/*
 * fts_node.h - the virtual force/torque sensor node (node 16): at every SYNC
 * it samples the six gauge channels and sends them (classic: TPDO1 Fx Fy Fz
 * + status, TPDO2 Tx Ty Tz + switches, both with the sample counter = the
 * SYNC counter; CAN FD: one 16-byte TPDO1). Raw values go out in counts of
 * the scale factors 0x2110:1..6 [N or N m per count]; a value beyond the
 * 16-bit range saturates and sets the status's saturated bit.
 * Pure logic.
 */
#ifndef PA10SIM_FTS_NODE_H
#define PA10SIM_FTS_NODE_H

#include <stdint.h>

#include "can_msg.h"
#include "hal.h"
#include "node.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    node_base base;         /* first: the dictionary's owner is the node */
    int16_t raw[6];
    uint8_t raw_n, scale_n;
    uint8_t status, switches, sample;
    float scale[6];
    uint8_t wrong_identity;
} fts_node;

void fts_node_init(fts_node *f, int fd_capable);
void fts_node_reset(fts_node *f);
int fts_node_nmt(fts_node *f, uint8_t cmd, can_msg *out);
/* One SYNC: the sample s (from the plant) becomes the node's values; up to
 * two TPDOs into out[]; returns their number. */
int fts_node_sync(fts_node *f, uint8_t counter, const hal_fts_sample *s, int sample_ok,
                  int fd_frames, can_msg out[2]);

#ifdef __cplusplus
}
#endif

#endif
