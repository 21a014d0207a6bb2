/*
 * scenario.h - scenario files: commands (and simulated-plant events) at
 * given ticks or times, decoded into the same `command` the network path
 * produces, so tests and experiments run the real command parser.
 *
 * One event per line; '#' starts a comment. A line is
 *
 *     WHEN  COMMAND  ARGS...  [wait]
 *
 * WHEN:   @TICK        at that control tick
 *         t=SEC        at that time since start [s]
 *         +SEC         SEC after the previous event was issued
 *         done[+SEC]   SEC (default 0) after the TSK-DONE of the previous
 *                      event (which must carry `wait`)
 * Units at this edge: millimetres, degrees, mm/s, deg/s, deg/s^2.
 *
 *     INIT [tcp=X,Y,Z,R,P,Y] [mass=KG] [com=X,Y,Z]
 *     START | STOP | ABORT | EXIT | RESET
 *     UNLOCK                 release all brakes
 *     UNLOCK lock            apply all brakes
 *     UNLOCK J1 J2 .. J6     per joint: 1 release, 0 apply
 *     PTP Q1..Q6 [vmax=V|V1,..,V6] [amax=A|A1,..,A6]
 *     LIN X Y Z ROLL PITCH YAW                 (R = Rz Ry Rx)
 *     LINR X Y Z R11 R12 R13 R21 R22 R23 R31 R32 R33
 *     JVEL QD1..QD6
 *     CVEL VX VY VZ WX WY WZ [frame=base|tcp]
 *     GET joints|tcp|state|wrench|timing
 *     SET ik dls|adjoint
 *     SET tcp X Y Z ROLL PITCH YAW
 *     SET tool MASS_KG COMX COMY COMZ
 *     SET hand off|wrench FX FY FZ MX MY MZ|switch 0|1
 *                            the simulated hand as a command (SET_HAND): what
 *                            a host sends over DDS; same effect as HAND, but
 *                            taken by the cycle in order with the commands
 *     GVF ...                a guidance virtual fixture (docs/fixtures.md)
 *     TRK ...                (parsed; refused by this build)
 *     HAND off | HAND wrench FX FY FZ MX MY MZ (N, N m) | HAND switch 0|1
 *     SET patient ... / SET pointer ...
 *                            the simulated patient and pointer as commands
 *                            (SET_PATIENT, SET_POINTER), the syntax of the lines below
 *     PATIENT still | breathe [A_MM [F_HZ]] | drift VX VY VZ | shift DX DY DZ |
 *     PATIENT pose X Y Z ROLL PITCH YAW
 *                            the simulated patient's motion (mm, mm/s, Hz, deg;
 *                            base frame; breathe's defaults 5 mm, 0.2 Hz)
 *     POINTER X Y Z ROLL PITCH YAW
 *                            the simulated pointer's tip (mm, deg, base frame)
 *     HOST N                 following commands come from host N (tests of
 *                            the ownership rule)
 *     FAULT drive J | FAULT read N | FAULT fts-stale N | FAULT fts-nan |
 *     FAULT lose-writes N | FAULT nav-silent N | FAULT nav-occlude MASK
 *                            a simulated instance shows that fault (tests)
 *
 * Errors name the file, the line and what is wrong; nothing is run from a
 * file that has an error.
 */
#ifndef MODICAS_SCENARIO_H
#define MODICAS_SCENARIO_H

#include <stddef.h>
#include <stdint.h>

#include "command.h"
#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SCENARIO_MAX_EVENTS 1024

typedef enum { WHEN_TICK, WHEN_TIME, WHEN_AFTER_PREV, WHEN_AFTER_DONE } when_kind;
typedef enum { EV_COMMAND, EV_HAND, EV_HOST, EV_FAULT, EV_PATIENT, EV_POINTER } event_kind;

typedef struct {
    when_kind when;
    uint64_t tick;          /* WHEN_TICK */
    double t;               /* WHEN_TIME, or the offset of AFTER_PREV/AFTER_DONE [s] */
    event_kind kind;
    command cmd;            /* EV_COMMAND */
    hal_hand hand;          /* EV_HAND */
    uint32_t host;          /* EV_HOST */
    hal_inject_kind fault;  /* EV_FAULT */
    int fault_arg;
    hal_patient_cmd patient; /* EV_PATIENT */
    double pointer[6];      /* EV_POINTER: tip x y z [m], roll pitch yaw [rad], base frame */
    int line;
} scenario_event;

typedef struct {
    scenario_event ev[SCENARIO_MAX_EVENTS];
    int n;
} scenario;

/* Parses a whole file / string. 0, or -1 with "name:line: message". */
int scenario_load(scenario *s, const char *path, char *err, size_t errlen);
int scenario_parse(scenario *s, const char *text, const char *name, char *err, size_t errlen);
/* Parses one command line without WHEN (proto_text_command, the parser
 * `modicas run` uses too, translated by the CPM). */
int scenario_parse_command(const char *line, command *cmd, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
