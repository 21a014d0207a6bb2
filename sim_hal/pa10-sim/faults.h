/*
 * faults.h - fault injection for pa10-sim: one event per line, from the
 * command line (--inject 'LINE', repeatable) or a file (--inject-file F,
 * '#' starts a comment). Times are drive time [s]: SYNC count x period,
 * the same as the controller's executive time.
 *
 *   [at T] silent NODE [D]          NODE sends nothing (TPDO, EMCY, heartbeat,
 *                                   SDO) for D s (no D: for ever)
 *   [at T] heartbeat-stop NODE [D]  no heartbeat for D s (PDOs go on)
 *   [at T] emcy NODE CODE           the node raises EMCY CODE (drives: FAULT)
 *   identity NODE                   answers 0x1018:2 with a wrong product
 *                                   code from start-up on
 *   [at T] drop-tpdo NODE N         the next N TPDOs of NODE are lost
 *   [at T] drop-rpdo NODE N         the next N set points to NODE are lost
 *   [at T] delay-tpdo NODE C [D]    NODE's TPDOs leave C SYNCs late, for D s
 *   [at T] bus-off D                error frame "bus-off", then the bus is
 *                                   dead for D s of wall-clock time, then
 *                                   "restarted"
 *   [at T] error-passive D          error frame "error-passive", "back to
 *                                   error-active" D s later
 *   [at T] hand FX FY FZ MX MY MZ   the simulated hand's wrench [N, N m]
 *                                   (base frame, at the TCP); `hand off`
 *   [at T] switch MASK              the handle's enabling switches (0..3)
 *
 * NODE: S1 S2 E1 W1 W2 W3 (or 1..6), fts, or dev (the multi-axis device as a
 * whole: multi-axis profile only). In the multi-axis profile a joint's
 * name is its axis: `silent E1` freezes axis E1's part of the device's
 * TPDO (the master sees it stale), `emcy E1` faults that axis, `drop-rpdo
 * E1 N` makes it ignore N set points; heartbeat-stop, drop-tpdo,
 * delay-tpdo and identity concern the device, whichever joint they name.
 * CODE: hex (0x2310) or decimal.
 * Errors name the line and what is wrong; nothing runs from a file with one.
 */
#ifndef PA10SIM_FAULTS_H
#define PA10SIM_FAULTS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    FI_SILENT = 1,
    FI_HB_STOP,
    FI_EMCY,
    FI_IDENTITY,
    FI_DROP_TPDO,
    FI_DROP_RPDO,
    FI_DELAY_TPDO,
    FI_BUS_OFF,
    FI_PASSIVE,
    FI_HAND,
    FI_SWITCH
} fi_kind;

#define FI_NODE_BUS (-1)
#define FI_NODE_FTS 6          /* index: drives 0..5, the FT sensor 6 */
#define FI_NODE_DEV 7          /* the multi-axis device (multi-axis profile) */
#define FI_FOREVER 1e300
#define FI_MAX 64

typedef struct {
    fi_kind kind;
    double at;                 /* [s] drive time */
    int node;                  /* 0..5 drives, FI_NODE_FTS, FI_NODE_DEV, FI_NODE_BUS */
    double duration;           /* [s] (FI_FOREVER) */
    uint32_t code;             /* EMCY code */
    int count;                 /* drop N, delay C, switch mask */
    double wrench[6];          /* hand */
    int hand_on;
    int line;
} fi_event;

/* Parses one line (comments and blank lines give 0 with *got = 0). */
int fi_parse_line(const char *line, fi_event *ev, int *got, char *err, size_t errlen);
/* Parses a whole file, appending to ev[*n] (at most max). 0 or -1 + err. */
int fi_parse_file(const char *path, fi_event *ev, int max, int *n, char *err, size_t errlen);
const char *fi_kind_name(fi_kind k);

#ifdef __cplusplus
}
#endif

#endif
