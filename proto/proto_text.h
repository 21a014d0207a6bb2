/*
 * proto_text.h - the text form of one command: the scenario syntax of
 * docs/scenario.md without its WHEN ("PTP 0 30 60 0 90 0 wait", "GVF axis
 * l=0,0,1 r=40", "SET hand wrench 0 0 -5 0 0 0"), into the wire struct
 * proto_command. Part of libmodicas_proto: the one parser of that syntax,
 * shared by the target's scenario files (firmware/core/scenario.c, which
 * translates the result with the CPM, firmware/comm/cpm_wire.h) and the
 * hosts (`modicas run`, `modicas set hand`).
 *
 * Contract:
 *   - Units at this edge are mm, deg (mm/s, deg/s, deg/s^2); the result is
 *     SI. Directions (GVF l=, a=) are normalised here.
 *   - Syntax only: numbers are not range-checked (NaN/Inf pass through and
 *     are the CPM's NOT_FINITE), the arguments of an instance are complete.
 *   - The fixture classes of thesis 5.8 (GVF target, axis, rotaxis, plane,
 *     square, rot2, tube, cone, spline, free) are built here with the same
 *     defaults as the firmware's vf_spec_* helpers (firmware/vf/vf_spec.h);
 *     a unit test checks that both give the same bytes.
 *   - Returns 0, or -1 with a message in err (cmd then undefined).
 *   - No allocation, no globals, re-entrant.
 */
#ifndef MODICAS_PROTO_TEXT_H
#define MODICAS_PROTO_TEXT_H

#include <stddef.h>

#include "proto_wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PROTO_TEXT_MAX_WORDS 24
#define PROTO_TEXT_LINE_MAX 1024

/* One command line ('#' starts a comment). */
int proto_text_command(const char *line, proto_command *cmd, char *err, size_t errlen);

/* The same from words already split (a scenario line after its WHEN); the
 * words may be modified in place (KEY=VALUE is split at '='). */
int proto_text_command_words(char **words, int n, proto_command *cmd, char *err, size_t errlen);

/* The simulated surgeon's hand: HAND off | HAND wrench FX FY FZ MX MY MZ |
 * HAND switch 0|1 (the words from `first`, the mode); *next: the first word
 * after it. The wrench is at the TCP in the base frame [N, N m]. */
typedef struct {
    int wrench_on;          /* 1: the wrench acts, 0: nobody touches the handle */
    double wrench[6];
    int switch_pressed;     /* the enabling switch (wrench implies it) */
} proto_text_hand;
int proto_text_hand_words(char *const *words, int n, int first, proto_text_hand *h, int *next,
                          char *err, size_t errlen);

/* The simulated patient (docs/scenario.md), the words from `first`:
 *   still | breathe [A_MM [F_HZ]] (default 5 mm, 0.2 Hz) | drift VX VY VZ (mm/s)
 *   | shift DX DY DZ (mm) | pose X Y Z ROLL PITCH YAW (mm, deg), base frame.
 * op: the hal_patient_op value (0 still .. 4 pose); v in SI (m, Hz, m/s, rad). */
typedef struct {
    int op;
    double v[6];
} proto_text_patient;
int proto_text_patient_words(char *const *words, int n, int first, proto_text_patient *p, int *next,
                             char *err, size_t errlen);
/* The simulated pointer's tip: X Y Z ROLL PITCH YAW (mm, deg), base frame,
 * from `first`; pose in SI (m, rad). */
int proto_text_pointer_words(char *const *words, int n, int first, double pose[6], int *next,
                             char *err, size_t errlen);

/* Splits a line at blanks in place: the number of words (at most max). */
int proto_text_split(char *line, char **words, int max);
/* A number in C syntax with nothing after it: 0, or -1 (NaN and Inf are
 * numbers here). */
int proto_text_number(const char *s, double *out);

#ifdef __cplusplus
}
#endif

#endif
