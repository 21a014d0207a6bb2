/*
 * fts_node.c - the virtual force/torque sensor node; see fts_node.h.
 */
#include "fts_node.h"

#include <math.h>
#include <string.h>

#include "can_pdo.h"
#include "can_profile.h"

static void pdo_defaults(node_pdo t[2])
{
    memset(t, 0, 2 * sizeof(*t));
    t[0].cob = CANP_COB_TPDO1 + CANP_NODE_FTS;
    t[0].type = 1;
    t[0].n = 5;
    t[0].map[0] = CANP_MAP(CANP_OD_FTS_RAW, 1, 16);
    t[0].map[1] = CANP_MAP(CANP_OD_FTS_RAW, 2, 16);
    t[0].map[2] = CANP_MAP(CANP_OD_FTS_RAW, 3, 16);
    t[0].map[3] = CANP_MAP(CANP_OD_FTS_STATUS, 0, 8);
    t[0].map[4] = CANP_MAP(CANP_OD_FTS_SAMPLE, 0, 8);
    t[1].cob = CANP_COB_TPDO2 + CANP_NODE_FTS;
    t[1].type = 1;
    t[1].n = 5;
    t[1].map[0] = CANP_MAP(CANP_OD_FTS_RAW, 4, 16);
    t[1].map[1] = CANP_MAP(CANP_OD_FTS_RAW, 5, 16);
    t[1].map[2] = CANP_MAP(CANP_OD_FTS_RAW, 6, 16);
    t[1].map[3] = CANP_MAP(CANP_OD_FTS_SWITCHES, 0, 8);
    t[1].map[4] = CANP_MAP(CANP_OD_FTS_SAMPLE, 0, 8);
}

void fts_node_init(fts_node *f, int fd_capable)
{
    memset(f, 0, sizeof(*f));
    node_base_init(&f->base, f, CANP_NODE_FTS, CANP_FTS_DEVICE_TYPE, CANP_FTS_PRODUCT,
                   CANP_FTS_REVISION, 0x2000u, "FTS6", 0, 2, fd_capable);
    node_pdo t[2];
    pdo_defaults(t);
    node_base_reset_comm(&f->base, NULL, t);
    od_table *o = &f->base.od;
    f->raw_n = f->scale_n = 6;
    od_add(o, CANP_OD_FTS_RAW, 0, OD_U8, OD_R, &f->raw_n, 1, 0, NULL, "highest sub-index");
    od_add(o, CANP_OD_FTS_SCALE, 0, OD_U8, OD_R, &f->scale_n, 1, 0, NULL, "highest sub-index");
    for (int i = 0; i < 6; i++) {
        od_add(o, CANP_OD_FTS_RAW, (uint8_t)(i + 1), OD_I16, OD_R | OD_MAP, &f->raw[i], 1, 0, NULL,
               "raw gauge value");
        od_add(o, CANP_OD_FTS_SCALE, (uint8_t)(i + 1), OD_R32, OD_R, &f->scale[i], 1, 0, NULL,
               "raw unit per count");
    }
    od_add(o, CANP_OD_FTS_STATUS, 0, OD_U8, OD_R | OD_MAP, &f->status, 1, 0, NULL, "status");
    od_add(o, CANP_OD_FTS_SWITCHES, 0, OD_U8, OD_R | OD_MAP, &f->switches, 1, 0, NULL,
           "enabling switches");
    od_add(o, CANP_OD_FTS_SAMPLE, 0, OD_U8, OD_R | OD_MAP, &f->sample, 1, 0, NULL, "sample counter");
    /* TPDO1's SYNC start value: with transmission type n > 1 (control
     * rates above 1 kHz: the sensor samples at 1 kHz at most) it fixes
     * which SYNCs the sample answers */
    od_add(o, CANP_OD_TPDO1_COMM, 6, OD_U8, OD_RW, &f->base.tpdo[0].sync_start, 0, 240, NULL,
           "SYNC start value");
    fts_node_reset(f);
}

void fts_node_reset(fts_node *f)
{
    node_pdo t[2];
    pdo_defaults(t);
    node_base_reset_comm(&f->base, NULL, t);
    f->base.tpdo[0].n_sub = 6; /* :6 SYNC start value */
    for (int i = 0; i < 6; i++) {
        f->raw[i] = 0;
        f->scale[i] = (float)(i < 3 ? CANP_FTS_FORCE_SCALE : CANP_FTS_TORQUE_SCALE);
    }
    f->status = 0;
    f->switches = 0;
    f->sample = 0;
    f->base.ident[1] = f->wrong_identity ? (f->base.product_default ^ 0x1u) : f->base.product_default;
}

int fts_node_nmt(fts_node *f, uint8_t cmd, can_msg *out)
{
    int reset_node = 0;
    if (node_base_nmt(&f->base, cmd, &reset_node)) {
        fts_node_reset(f);
        node_base_bootup(&f->base, out);
        return 1;
    }
    return 0;
}

int fts_node_sync(fts_node *f, uint8_t counter, const hal_fts_sample *s, int sample_ok,
                  int fd_frames, can_msg out[2])
{
    if (f->base.nmt != CANP_NMT_OPERATIONAL)
        return 0;
    int sat = 0, finite = 1;
    for (int i = 0; i < 6; i++) {
        if (!isfinite(s->raw[i]))
            finite = 0;
        f->raw[i] = canp_raw_to_counts(s->raw[i], (double)f->scale[i], &sat);
    }
    f->status = 0;
    if (sample_ok && finite && (s->status & HAL_FTS_VALID))
        f->status |= CANP_FTS_ST_VALID;
    if (sat || (s->status & HAL_FTS_SATURATED))
        f->status |= CANP_FTS_ST_SATURATED;
    f->switches = s->switches;
    f->sample = counter;
    f->base.sync_counter = counter;
    int n = 0;
    for (int k = 0; k < 2; k++)
        if (node_base_tpdo(&f->base, k, fd_frames, &out[n]))
            n++;
    return n;
}
