/*
 * bus_sim.h - the virtual PA10 on a CAN bus: six drive nodes and the FT
 * sensor node (drive_node.c, fts_node.c) in front of a plant that is any
 * HAL instance with HAL_CAP_SIM (`ideal`: hal/hal_ideal.c, `mujoco`:
 * sim_hal/mujoco_plant.c), driven through hal.h only, plus the injected
 * faults (faults.h). Frames go in with bus_sim_rx(), come out with
 * bus_sim_pop(); bus_sim_tick() runs the wall-clock timers (heartbeats,
 * the end of a bus-off, the SYNC-loss backstop). No sockets: pa10-sim's
 * main.c connects it to SocketCAN, the unit tests to the master in-process.
 *
 * Time: each SYNC is one period of the plant, the period being the drives'
 * 0x1006 (written by the master): SYNC k -> apply the set points received
 * before it -> hal_sim_step(period) -> TPDOs with the state after the step.
 * That is the same order as the in-process executive (read, write, step),
 * so the controller sees the same trajectory as with the plant in-process.
 * Drive time (fault schedule) runs with the SYNCs from -1 period at the NMT
 * start (the master's start-up SYNC) on, so that the SYNC of the
 * controller's tick k comes at drive time k x period = its executive time.
 *
 * The multi-axis profile (opt.multi_axis): the six drive_nodes are the axes
 * of one device on node 1 (maxis_node.h); the bus then has two nodes, the
 * device and the FT sensor. faults.h says how a fault line naming a joint
 * applies to an axis or to the device.
 *
 * Heartbeats run on the wall clock (liveness). Without --lockstep a drive
 * that could move (servo on, or brake released) also trips (EMCY 0x8250)
 * if no SYNC comes for sync_timeout of wall-clock time: the 3-cycle
 * watchdog counts SYNCs and would never fire for a master that stopped
 * sending them. With --lockstep the controller may run slower
 * or faster than real time, so there is no wall-clock check.
 */
#ifndef PA10SIM_BUS_SIM_H
#define PA10SIM_BUS_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "can_msg.h"
#include "drive_node.h"
#include "faults.h"
#include "fts_node.h"
#include "hal.h"
#include "maxis_node.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BUS_SIM_NODES 8            /* drives 0..5, FT sensor 6, multi-axis device 7 */
#define BUS_SIM_OUT_MAX 512
#define BUS_SIM_DELAY_MAX 512

typedef struct {
    const char *backend;           /* "ideal" or "mujoco" */
    const char *model_path;        /* mujoco: NULL = built-in */
    double q0[6];                  /* [rad] */
    uint64_t seed;
    int fd_frames;                 /* PDOs and SYNC answers as CAN FD frames */
    int multi_axis;                /* the multi-axis profile: the six drives are the axes of
                                      one device, node 1 (maxis_node.h); needs fd_frames */
    int lockstep;
    double sync_timeout;           /* [s] wall clock, 0: none */
    double fts_noise_sigma;        /* the plant's FT sensor noise [N] (hal_options), 0: none */
} bus_sim_options;

typedef struct {
    double silent_until;           /* drive time [s] */
    double hb_stop_until;
    double delay_until;
    int delay;                     /* SYNCs */
    int drop_tpdo, drop_rpdo;
} bus_sim_node_faults;

typedef struct {
    uint64_t syncs, rpdos, rpdos_dropped, tpdos, tpdos_dropped, tpdos_delayed;
    uint64_t emcys, sdos, heartbeats, nmts, error_frames, rx_while_bus_off, out_overflow;
    uint64_t sync_timeouts, plant_errors;
} bus_sim_stats;

typedef struct {
    can_msg m;
    uint64_t release;              /* sent after this many SYNCs */
} bus_sim_delayed;

typedef struct {
    bus_sim_options opt;
    hal_instance *backend;
    drive_node drive[6];
    fts_node fts;
    maxis_node dev;                /* multi-axis profile only */
    hal_hand hand;
    fi_event ev[FI_MAX];
    uint8_t ev_done[FI_MAX];
    int nev;
    bus_sim_node_faults nf[BUS_SIM_NODES];
    double t;                      /* drive time of the next SYNC [s] */
    double period;                 /* [s] */
    uint64_t syncs;                /* since the last NMT reset */
    uint64_t last_sync_ns;
    uint8_t sync_lost;
    uint8_t bus_off, passive;
    uint64_t bus_off_until_ns;
    double passive_until;
    uint64_t next_hb_ns[BUS_SIM_NODES];
    can_msg out[BUS_SIM_OUT_MAX];
    int out_head, out_n;
    bus_sim_delayed delayed[BUS_SIM_DELAY_MAX];
    int ndelayed;
    bus_sim_stats stats;
    void (*log)(void *user, const char *line);
    void *log_user;
} bus_sim;

/* Opens the plant (q0, seed), sets up the nodes, takes the faults (copied).
 * 0 or -1 with a message. */
int bus_sim_open(bus_sim *b, const bus_sim_options *o, const fi_event *ev, int nev, char *err,
                 size_t errlen);
void bus_sim_close(bus_sim *b);
/* One frame from the bus at wall-clock time now_ns. */
void bus_sim_rx(bus_sim *b, const can_msg *m, uint64_t now_ns);
/* One control line (pa10-sim --control): the --inject syntax of faults.h
 * without 'at', applied now, before the next frame (the hand's wrench and
 * the switches of the experiments on the CAN path, docs/experiments.md).
 * Blank and comment lines do nothing. 0, or -1 with a message (a bad line, or
 * one with 'at'). */
int bus_sim_apply_line(bus_sim *b, const char *line, uint64_t now_ns, char *err, size_t errlen);
/* Wall-clock timers. */
void bus_sim_tick(bus_sim *b, uint64_t now_ns);
/* The next frame to send: 1, or 0 when none is waiting. */
int bus_sim_pop(bus_sim *b, can_msg *m);
/* Milliseconds until the next timer (0..100). */
int bus_sim_timeout_ms(const bus_sim *b, uint64_t now_ns);

#ifdef __cplusplus
}
#endif

#endif
