/*
 * fuzz_can_master.c - libFuzzer harness for the receive path of the CAN
 * master (hal/pa10_can.c: can_port_recv -> dispatch -> the TPDO, FT,
 * EMCY, heartbeat, SDO and error-frame handlers -> evaluate -> robot_read,
 * fts_read, clear_fault; robot_write after it), with the bus's other
 * peers replaced by the fuzzer. Built with clang, ASan and UBSan
 * (mk/fuzz.mk); seeds in tests/fuzz/can_master/corpus (recorded from
 * pa10-sim's virtual nodes: `FUZZ_CAN_MASTER_SEEDS=DIR build/bin/fuzz_can_master
 * -runs=0` writes them), regressions in tests/fuzz/can_master/regress.
 *
 * hal/pa10_can.c is #included: its one data block (pa10_state) is what the
 * harness snapshots. Once, at start-up, the master is opened for real
 * against pa10-sim's virtual drives and FT node (sim_hal/pa10-sim/bus_sim,
 * the `ideal` plant) over a fake system-call table, in three profiles:
 * classic CAN, CAN FD per joint, and the multi-axis CAN FD profile (one
 * device, node 1: its 32-byte RPDO 0x201, its 48-byte TPDO 0x181 with six
 * per-axis payloads, one heartbeat for all axes, EMCY naming the axis in
 * byte 4); each input then starts from one of the three snapshots (first
 * byte: bit 1 set multi-axis, else bit 0 CAN FD per joint / classic), and
 * the fuzzer is the only peer on the bus. The rest of the input is
 * records:
 *   [h & 3 = 0|1] [id lo] [id hi] [len] [len data bytes]   a received frame
 *        h bit 2 error frame, bit 3 remote, bit 4 extended id, bit 5 FD
 *        (the socket hands over 72 bytes, else 16), bit 6 len taken as is
 *        (else reduced to a valid length)
 *   [h & 3 = 2] [c]   a control cycle: robot_read, fts_read, robot_write
 *        with servo_on = c bit 0, brake_release[j] = c bit 1 + j
 *   [h & 3 = 3] [t]   t bit 7: RESET (robot_clear_fault), else t ms pass
 * and one last cycle at the end.
 *
 * Besides not crashing, after every cycle:
 *   - a drive's position and velocity are those of the last fresh TPDO the
 *     socket delivered (a standard data frame 0x180 + node, >= 8 bytes,
 *     echoing the last SYNC; multi-axis: 0x181 of exactly 48 bytes, axis k's
 *     8 bytes at 8k, each fresh by its own echo), by a model of the profile
 *     kept here; nothing else moves them;
 *   - an EMCY (code != 0) of a drive's node (multi-axis: of the device,
 *     naming axis k in byte 4, or 0 / out of range: every axis) latches that
 *     drive in the read that receives it, if nothing was latched before and
 *     the bus is on; a drive is latched "EMCY" only after such an EMCY;
 *   - every value is finite; read is HAL_EIO exactly when the bus is off;
 *   - a node whose last heartbeat (by the model) is older than the consumer
 *     time is latched in that cycle, and only such a node as "heartbeat lost";
 *   - a fault bit of a drive is set exactly when a cause is latched;
 *   - what the master sends depends on the command only: servo-ON, the
 *     enable-operation controlword and a non-zero set point never without
 *     servo_on, the brake bits as commanded, one SYNC per cycle: no peer can
 *     switch on a servo or release a brake;
 *   - the FT sample's sequence number never goes back, HAL_OK only for a
 *     sample not delivered with HAL_OK before, raw values finite;
 *   - the fault log only grows, and every new entry formats into its line.
 */
#include "pa10_can.c"

#include <linux/can.h>
#include <net/if.h>
#include <stdlib.h>
#include <sys/ioctl.h>

#include "hal_registry.h"
#include "pa10-sim/bus_sim.h"

#define CHECK(x)                                                                    \
    do {                                                                            \
        if (!(x)) {                                                                 \
            fprintf(stderr, "fuzz_can_master: %s:%d: check failed: %s\n", __FILE__, \
                    __LINE__, #x);                                                  \
            abort();                                                                \
        }                                                                           \
    } while (0)

/* The instances this program has are the ones it is built from (pa10_can,
 * ideal): they register themselves (hal_registry.h); no MuJoCo. */

/* ---- the bus: virtual nodes at start-up, the fuzzer afterwards ---------------------------- */

static uint64_t now_ns_v = 1000000000ull;     /* virtual CLOCK_MONOTONIC */
static const uint64_t period_ns = 4000000ull; /* 250 Hz */
static bus_sim nodes;
static int to_nodes = 1;                      /* 1: start-up / seed recording */
static int mtu = CANFD_MTU;

#define QMAX 1024
typedef struct {
    struct canfd_frame f;
    size_t size;        /* what recv returns */
} raw_frame;
static raw_frame q[QMAX];
static int q_head, q_n;
static raw_frame delivered[QMAX];
static int n_delivered;
static can_msg sent[64];
static int n_sent;

static int f_socket(int a, int b, int c) { (void)a; (void)b; (void)c; return 42; }
static int f_bind(int fd, const struct sockaddr *a, socklen_t l) { (void)fd; (void)a; (void)l; return 0; }
static int f_setsockopt(int fd, int lv, int nm, const void *v, socklen_t l)
{
    (void)fd; (void)lv; (void)nm; (void)v; (void)l;
    return 0;
}
static int f_ioctl(int fd, unsigned long req, void *arg)
{
    (void)fd;
    struct ifreq *r = arg;
    if (req == SIOCGIFINDEX) r->ifr_ifindex = 7;
    if (req == SIOCGIFMTU) r->ifr_mtu = mtu;
    return 0;
}
static void advance(uint64_t ns)
{
    while (ns > 0) {
        uint64_t s = ns > 1000000ull ? 1000000ull : ns;
        now_ns_v += s;
        ns -= s;
        if (to_nodes)
            bus_sim_tick(&nodes, now_ns_v);
    }
}
static void to_msg(const void *buf, size_t len, can_msg *m)
{
    const struct canfd_frame *f = buf;
    memset(m, 0, sizeof(*m));
    if (len == CANFD_MTU)
        m->flags = CAN_MSG_FD | ((f->flags & CANFD_BRS) ? CAN_MSG_BRS : 0);
    if (f->can_id & CAN_ERR_FLAG) {
        m->flags |= CAN_MSG_ERR;
        m->id = f->can_id & CAN_ERR_MASK;
    } else {
        m->id = f->can_id & CAN_SFF_MASK;
    }
    m->len = f->len;
    memcpy(m->data, f->data, f->len);
}
static ssize_t f_send(int fd, const void *buf, size_t len, int fl)
{
    (void)fd;
    (void)fl;
    can_msg m;
    to_msg(buf, len, &m);
    if (to_nodes) {
        bus_sim_rx(&nodes, &m, now_ns_v);
        if (m.id == CANP_COB_SYNC)
            advance(period_ns);
    } else if (n_sent < (int)(sizeof(sent) / sizeof(sent[0]))) {
        sent[n_sent++] = m;
    }
    return (ssize_t)len;
}
static ssize_t f_recv(int fd, void *buf, size_t len, int fl)
{
    (void)fd;
    (void)fl;
    if (to_nodes) {
        can_msg m;
        if (!bus_sim_pop(&nodes, &m)) {
            errno = EAGAIN;
            return -1;
        }
        struct canfd_frame f;
        memset(&f, 0, sizeof(f));
        f.can_id = (m.flags & CAN_MSG_ERR) ? (CAN_ERR_FLAG | m.id) : m.id;
        f.len = m.len;
        f.flags = (m.flags & CAN_MSG_BRS) ? CANFD_BRS : 0;
        memcpy(f.data, m.data, m.len);
        size_t n = (m.flags & CAN_MSG_FD) ? CANFD_MTU : CAN_MTU;
        memcpy(buf, &f, n);
        return (ssize_t)n;
    }
    if (q_n == 0) {
        errno = EAGAIN;
        return -1;
    }
    raw_frame *r = &q[q_head];
    q_head = (q_head + 1) % QMAX;
    q_n--;
    delivered[n_delivered++] = *r;
    size_t n = r->size < len ? r->size : len;
    memcpy(buf, &r->f, n);
    return (ssize_t)n;
}
static int f_poll(struct pollfd *p, nfds_t n, int timeout_ms)
{
    (void)n;
    if (to_nodes) {
        bus_sim_tick(&nodes, now_ns_v);
        for (int k = 0; nodes.out_n == 0 && k < timeout_ms; k++)
            advance(1000000ull);
        p->revents = nodes.out_n ? POLLIN : 0;
        return nodes.out_n ? 1 : 0;
    }
    p->revents = q_n ? POLLIN : 0;
    return q_n ? 1 : 0;
}
static int f_close(int fd) { (void)fd; return 0; }
static int f_clock(clockid_t id, struct timespec *ts)
{
    (void)id;
    ts->tv_sec = (time_t)(now_ns_v / 1000000000ull);
    ts->tv_nsec = (long)(now_ns_v % 1000000000ull);
    return 0;
}
static const can_sys fuzz_sys = { f_socket, f_bind, f_setsockopt, f_ioctl, f_send,
                                  f_recv,   f_poll, f_close,      f_clock };

/* ---- the two started masters ----------------------------------------------------------------- */

typedef struct {
    pa10_data d;
    uint64_t now;
    hal_robot_state st;     /* what robot_read gave last (the model's start) */
} snapshot;
static snapshot snap[3];     /* classic, CAN FD per joint, multi-axis */

static void start(int mode)
{
    int fd = mode >= 1;
    bus_sim_options o;
    memset(&o, 0, sizeof(o));
    o.backend = "ideal";
    const double q0_deg[6] = { 0, 30, 90, 0, 60, 0 };
    for (int i = 0; i < 6; i++)
        o.q0[i] = q0_deg[i] * M_PI / 180.0;
    o.seed = 1;
    o.fd_frames = fd;
    o.multi_axis = mode == 2;
    o.lockstep = 1;
    char err[200];
    memset(&nodes, 0, sizeof(nodes));
    static fi_event none[1];
    CHECK(bus_sim_open(&nodes, &o, none, 0, err, sizeof err) == 0);
    to_nodes = 1;
    mtu = fd ? CANFD_MTU : CAN_MTU;
    pa10_can_set_sys(&fuzz_sys);
    hal_options ho;
    hal_options_default(&ho);
    ho.control_period = 0.004;
    ho.can_iface = mode == 2 ? "fuzz0,fd,multi_axis" : fd ? "fuzz0,fd" : "fuzz0";
    CHECK(pa10_open(&pa10_instance, &ho) == HAL_OK);
    CHECK(pa10_state.spec.multi_axis == (mode == 2));
    /* one cycle with the nodes: the model starts from a read state */
    CHECK(pa10_robot_read(&pa10_instance, &snap[mode].st) == HAL_OK);
    snap[mode].d = pa10_state;
    snap[mode].now = now_ns_v;
}

/* Records `cycles` cycles of the real nodes' frames as an input of this
 * harness (seeds). */
static void record_seed(const char *dir, const char *name, int mode, int cycles, uint8_t cmd)
{
    pa10_state = snap[mode].d;
    now_ns_v = snap[mode].now;
    to_nodes = 1;
    uint8_t buf[1 << 14];
    size_t n = 0;
    buf[n++] = (uint8_t)mode;
    hal_robot_command c;
    memset(&c, 0, sizeof(c));
    c.servo_on = cmd & 1;
    for (int j = 0; j < 6; j++)
        c.brake_release[j] = (cmd >> (1 + j)) & 1;
    for (int k = 0; k < cycles; k++) {
        buf[n++] = 2;
        buf[n++] = cmd;
        pa10_robot_write(&pa10_instance, &c);
        can_msg m;
        while (bus_sim_pop(&nodes, &m) && n + 80 < sizeof(buf)) {
            buf[n++] = (uint8_t)((m.flags & CAN_MSG_ERR ? 4 : 0) | (m.flags & CAN_MSG_FD ? 32 : 0));
            buf[n++] = (uint8_t)m.id;
            buf[n++] = (uint8_t)(m.id >> 8);
            buf[n++] = m.len;
            memcpy(buf + n, m.data, m.len);
            n += m.len;
        }
    }
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    CHECK(fwrite(buf, 1, n, f) == n);
    fclose(f);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    start(0);
    bus_sim_close(&nodes);
    start(2);
    const char *dir = getenv("FUZZ_CAN_MASTER_SEEDS");
    if (dir) {
        record_seed(dir, "maxis_servo_on", 2, 8, 0x7F);
        record_seed(dir, "maxis_brakes_only", 2, 4, 0x14);
    }
    bus_sim_close(&nodes);
    start(1);
    if (dir) {
        record_seed(dir, "fd_servo_on", 1, 8, 0x7F);
        bus_sim_close(&nodes);
        start(0);
        record_seed(dir, "classic_servo_off", 0, 6, 0x00);
        record_seed(dir, "classic_servo_on", 0, 8, 0x7F);
        record_seed(dir, "classic_brakes_only", 0, 4, 0x0A);
    }
    bus_sim_close(&nodes);
    to_nodes = 0;
    return 0;
}

/* ---- the model and the checks ---------------------------------------------------------------- */

static uint32_t le(const uint8_t *p, int n)
{
    uint32_t v = 0;
    for (int i = n - 1; i >= 0; i--)
        v = v * 256u + p[i];
    return v;
}

typedef struct {
    double q[6], qd[6];
    uint8_t sync;          /* counter of the last SYNC the master sent */
    uint32_t fts_seq;      /* of the last HAL_OK of fts_read */
    uint32_t fts_seen;     /* the last sequence number fts_read showed */
    uint64_t rx_total;
    int nlog;              /* log entries already checked */
    uint64_t hb_ns[7];     /* last heartbeat delivered: drives 0..5, FT 6 */
    int maxis;             /* the multi-axis profile */
    uint8_t emcy_now[6];   /* an EMCY named the drive in this read */
    uint8_t emcy_ever[6];  /* ... in this input */
} model;

/* The node of a drive's frames: its own, or the multi-axis device (node 1)
 * for every axis. -1: no drive's node in this profile. */
static int drive_of_node(const model *md, uint32_t node)
{
    if (md->maxis)
        return node == CANP_NODE_MAXIS ? 0 : -1;
    return node >= 1 && node <= CANP_NUM_DRIVES ? (int)node - 1 : -1;
}

static void hb_seen(model *md, uint32_t id)
{
    uint32_t node = id - CANP_COB_HEARTBEAT;
    if (id < CANP_COB_HEARTBEAT || node > 0x7F)
        return;
    if (node == CANP_NODE_FTS) {
        md->hb_ns[6] = now_ns_v;
        return;
    }
    int j = drive_of_node(md, node);
    if (j < 0)
        return;
    for (int k = 0; k < (md->maxis ? CANP_NUM_DRIVES : 1); k++)
        md->hb_ns[j + k] = now_ns_v; /* the device's heartbeat is every axis's */
}

static void tpdo_slot(model *md, int j, const uint8_t *p)
{
    uint16_t sw = (uint16_t)le(p, 2);
    if (md->sync == 0 || ((sw >> 14) & 3u) != (md->sync & 3u))
        return;
    md->q[j] = (double)(int32_t)le(p + 2, 4) * 1e-6;
    md->qd[j] = (double)(int16_t)le(p + 6, 2) * 1e-3;
}

/* The frames the socket delivered during a read, by the profile's rules. */
static void model_apply(model *md)
{
    for (int i = 0; i < n_delivered; i++) {
        const raw_frame *r = &delivered[i];
        const struct canfd_frame *f = &r->f;
        if (r->size != CAN_MTU && r->size != CANFD_MTU)
            continue;
        if (r->size == CAN_MTU ? f->len > 8 : (f->len > 64 || can_fd_len_round(f->len) != f->len))
            continue;
        md->rx_total++;
        if (f->can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG))
            continue;
        uint32_t id = f->can_id & CAN_SFF_MASK;
        if ((id & 0x780u) == CANP_COB_HEARTBEAT && f->len >= 1)
            hb_seen(md, id);
        /* EMCY: 0x80 + node, at least 3 bytes, code (bytes 0-1) not 0 */
        if (id > 0x80 && id < 0x100 && f->len >= 3 && le(f->data, 2) != 0) {
            int j = drive_of_node(md, id - 0x80);
            if (j >= 0 && !md->maxis) {
                md->emcy_now[j] = md->emcy_ever[j] = 1;
            } else if (j >= 0) {
                unsigned axis = f->len > CANP_EMCY_AXIS_BYTE ? f->data[CANP_EMCY_AXIS_BYTE] : 0;
                for (int k = 0; k < CANP_NUM_DRIVES; k++)
                    if (axis == 0 || axis > CANP_NUM_DRIVES || axis == (unsigned)k + 1)
                        md->emcy_now[k] = md->emcy_ever[k] = 1;
            }
        }
        if (md->maxis) {
            if (id == CANP_COB_TPDO1 + CANP_NODE_MAXIS && f->len == 8 * CANP_NUM_DRIVES)
                for (int j = 0; j < CANP_NUM_DRIVES; j++)
                    tpdo_slot(md, j, f->data + 8 * j);
            continue;
        }
        if (id < 0x181 || id > 0x186 || f->len < 8)
            continue;
        tpdo_slot(md, (int)(id - 0x181), f->data);
    }
}

static void check_sent(const hal_robot_command *c, int fd, int rc, model *md)
{
    int rpdos = 0, syncs = 0;
    for (int i = 0; i < n_sent; i++) {
        const can_msg *m = &sent[i];
        if (m->id == CANP_COB_SYNC) {
            CHECK(m->len == 1 && m->data[0] >= 1 && m->data[0] <= CANP_SYNC_OVERFLOW);
            md->sync = m->data[0];
            syncs++;
            continue;
        }
        int group = fd && !md->maxis && m->id == CANP_COB_RPDO_GROUP;
        int dev = md->maxis && m->id == CANP_COB_RPDO1 + CANP_NODE_MAXIS && m->len == CANP_MAXIS_RPDO_LEN;
        CHECK(group || dev || (!md->maxis && m->id >= 0x201 && m->id <= 0x206 && m->len == 8));
        canp_drive_rx rxs[6];
        if (dev) {
            CHECK(canp_unpack_maxis_rx(m->data, m->len, rxs) == 0);
            /* the command byte by hand: servo-ON bit 0, axis k's brake bit 1 + k */
            CHECK(!!(m->data[30] & 1) == !!c->servo_on);
            for (int j = 0; j < 6; j++)
                CHECK(!!(m->data[30] & (2u << j)) == !!c->brake_release[j]);
            CHECK(!(m->data[30] & 0x80));
        }
        for (int k = 0; k < (group || dev ? 6 : 1); k++) {
            int j = group || dev ? k : (int)m->id - 0x201;
            canp_drive_rx rx;
            if (dev)
                rx = rxs[k];
            else
                CHECK(canp_unpack_drive_rx(m->data + 8 * k, 8, &rx) == 0);
            CHECK(!!(rx.pa10 & CANP_PA10_BRAKE_RELEASE) == !!c->brake_release[j]);
            if (!c->servo_on) {
                CHECK(!(rx.pa10 & CANP_PA10_SERVO_ON));
                CHECK(rx.target_velocity == 0);
                CHECK(cia402_decode(rx.controlword, 0) != CIA402_CMD_ENABLE_OPERATION);
            } else {
                CHECK(rx.pa10 & CANP_PA10_SERVO_ON);
                CHECK(rx.target_velocity == 0); /* qd = 0 */
            }
            rpdos++;
        }
    }
    if (rc == HAL_EIO && pa10_state.bus_off) {
        CHECK(n_sent == 0);
        return;
    }
    CHECK(syncs == 1 && rpdos == 6);
    CHECK(n_sent == (fd ? 2 : 7));
}

static void cycle(model *md, uint8_t cb)
{
    n_delivered = 0;
    can_fault_cause before[7];
    for (int k = 0; k < 7; k++)
        before[k] = (k < 6 ? pa10_state.drive[k] : pa10_state.fts).latch.cause;
    hal_robot_state st;
    memset(md->emcy_now, 0, sizeof(md->emcy_now));
    int rc = pa10_robot_read(&pa10_instance, &st);
    CHECK(rc == HAL_OK || rc == HAL_EIO);
    CHECK((rc == HAL_EIO) == !!pa10_state.bus_off);
    model_apply(md);
    for (int j = 0; j < 6; j++) {
        const node_link *l = &pa10_state.drive[j];
        if (rc == HAL_OK && before[j] == CANF_NONE && md->emcy_now[j])
            CHECK(l->latch.cause != CANF_NONE);
        if (before[j] == CANF_NONE && l->latch.cause == CANF_EMCY)
            CHECK(md->emcy_ever[j]);
    }
    CHECK(pa10_state.stats.rx_frames == md->rx_total);
    /* heartbeats: a node silent for longer than the consumer time is
     * latched in this cycle (unless an earlier cause is); a node that spoke
     * within it is never latched as lost */
    for (int k = 0; k < 7; k++) {
        const node_link *l = k < 6 ? &pa10_state.drive[k] : &pa10_state.fts;
        uint64_t age = now_ns_v > md->hb_ns[k] ? now_ns_v - md->hb_ns[k] : 0;
        int over = age > (uint64_t)CANP_HB_CONSUMER_MS * 1000000ull;
        if (before[k] == CANF_NONE && over)
            CHECK(l->latch.cause != CANF_NONE);
        if (before[k] == CANF_NONE && l->latch.cause == CANF_HEARTBEAT_LOST)
            CHECK(over);
    }
    for (int j = 0; j < 6; j++) {
        CHECK(isfinite(st.q[j]) && isfinite(st.qd[j]) && isfinite(st.tau[j]));
        CHECK(st.q[j] == md->q[j] && st.qd[j] == md->qd[j]);
        const node_link *l = &pa10_state.drive[j];
        CHECK(l->latch.cause >= CANF_NONE && l->latch.cause < CANF__COUNT);
        CHECK(!!(st.drive[j] & (HAL_DRV_FAULT | HAL_DRV_WATCHDOG)) == (l->latch.cause != CANF_NONE));
    }
    hal_fts_sample s;
    int frc = pa10_fts_read(&pa10_instance, &s);
    CHECK(frc == HAL_OK || frc == HAL_ENODATA || frc == HAL_EIO);
    /* the sequence never goes back; HAL_OK only for a sample the caller has
     * not had with HAL_OK before (one that came with a fault, read as
     * HAL_EIO, may follow with HAL_OK after the RESET) */
    CHECK(s.seq >= md->fts_seen);
    md->fts_seen = s.seq;
    if (frc == HAL_OK) {
        CHECK(s.seq > md->fts_seq);
        md->fts_seq = s.seq;
    }
    for (int i = 0; i < 6; i++)
        CHECK(isfinite(s.raw[i]));
    CHECK(pa10_state.nlog >= md->nlog && pa10_state.nlog <= PA10_CAN_MAX_LOG);
    char line[160];
    for (int i = md->nlog; i < pa10_state.nlog; i++) {
        int w = can_fault_format(&pa10_state.log[i], line, sizeof line);
        CHECK(w > 0 && (size_t)w < sizeof line);
    }
    md->nlog = pa10_state.nlog;
    hal_robot_command c;
    memset(&c, 0, sizeof(c));
    c.servo_on = cb & 1;
    for (int j = 0; j < 6; j++)
        c.brake_release[j] = (cb >> (1 + j)) & 1;
    n_sent = 0;
    int wrc = pa10_robot_write(&pa10_instance, &c);
    CHECK(wrc == HAL_OK || wrc == HAL_EIO);
    check_sent(&c, pa10_state.spec.fd, wrc, md);
    advance(period_ns);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > 8192)
        return 0;
    int mode = (data[0] & 2) ? 2 : (data[0] & 1);
    pa10_state = snap[mode].d;
    pa10_state.port.sys = &fuzz_sys;
    now_ns_v = snap[mode].now;
    to_nodes = 0;
    q_head = q_n = 0;
    model md;
    memset(&md, 0, sizeof(md));
    md.maxis = mode == 2;
    for (int j = 0; j < 6; j++) {
        md.q[j] = snap[mode].st.q[j];
        md.qd[j] = snap[mode].st.qd[j];
    }
    md.sync = pa10_state.sync_counter;
    md.fts_seq = md.fts_seen = pa10_state.fts_seq_read;
    md.rx_total = pa10_state.stats.rx_frames;
    md.nlog = pa10_state.nlog;
    for (int k = 0; k < 7; k++)
        md.hb_ns[k] = (k < 6 ? pa10_state.drive[k] : pa10_state.fts).hb_ns;
    size_t i = 1;
    int cycles = 0;
    while (i < size && cycles < 64) {
        uint8_t h = data[i++];
        switch (h & 3) {
        case 0:
        case 1: {
            if (i + 3 > size || q_n >= QMAX)
                goto end;
            raw_frame r;
            memset(&r, 0, sizeof(r));
            uint32_t id = data[i] | ((uint32_t)data[i + 1] << 8);
            uint8_t len = data[i + 2];
            i += 3;
            int is_fd = !!(h & 32);
            if (h & 16)
                id = id | (id << 16);
            id &= (h & 16) ? CAN_EFF_MASK : CAN_SFF_MASK;
            if (h & 4) id |= CAN_ERR_FLAG;
            if (h & 8) id |= CAN_RTR_FLAG;
            if (h & 16) id |= CAN_EFF_FLAG;
            if (!(h & 64))
                len = is_fd ? can_fd_len_round(len % 65) : (uint8_t)(len % 9);
            r.f.can_id = id;
            r.f.len = len;
            r.f.flags = is_fd ? CANFD_BRS : 0;
            size_t take = len > 64 ? 64 : len;
            if (take > size - i)
                take = size - i;
            memcpy(r.f.data, data + i, take);
            i += take;
            r.size = is_fd ? CANFD_MTU : CAN_MTU;
            q[(q_head + q_n) % QMAX] = r;
            q_n++;
            break;
        }
        case 2:
            if (i >= size)
                goto end;
            cycle(&md, data[i++]);
            cycles++;
            break;
        default:
            if (i >= size)
                goto end;
            if (data[i] & 0x80) {
                int rc = pa10_clear_fault(&pa10_instance);
                CHECK(rc == HAL_OK || rc == HAL_EIO);
                if (rc == HAL_OK)
                    for (int j = 0; j < 6; j++)
                        CHECK(pa10_state.drive[j].latch.cause == CANF_NONE);
            } else {
                advance((uint64_t)data[i] * 1000000ull);
            }
            i++;
            break;
        }
    }
end:
    cycle(&md, 0);
    return 0;
}
