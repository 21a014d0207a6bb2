/*
 * ndi_sim_core.h - ndi-sim's tracker: one session of the Combined API subset
 * of docs/ndi.md (command in, reply out) and the frames it reports. No I/O:
 * main.c owns the sockets and the clock and hands every command line and
 * the current time in.
 *
 * Frames: the camera takes frame k (k = 0, 1, ...) at k / rate seconds after
 * the start; the frame is available latency seconds later; its frame number
 * is k + 1. A BX reply carries the newest available frame. Poses come from
 * the scripted motion (ndi_sim_script, docs/ndi.md "ndi-sim") or from the
 * newest ground-truth datagram that is available (backend mujoco: the
 * datagram's arrival plus the latency), with Gaussian noise of
 * noise_mm / sqrt(3) per axis (noise_mm the 3D RMS), reproducible from the
 * seed and the frame number.
 *
 * Tools: the k-th PHRQ of a session gets handle 0x0A + k and the k-th name
 * of --tools (robot, patient, pointer: hal_nav_index 0, 1, 2); a PHRQ past
 * the names gets a handle whose tool is never seen (missing).
 */
#ifndef NDI_SIM_CORE_H
#define NDI_SIM_CORE_H

#include <stddef.h>
#include <stdint.h>

#include "ndi_bx.h"

#define NDI_SIM_MAX_TOOLS 8
#define NDI_SIM_TRUTH_RING 256

typedef struct {
    /* configuration */
    int n_tools;
    int tool_index[NDI_SIM_MAX_TOOLS];  /* hal_nav_index of --tools entry k */
    int missing[3];                     /* per hal_nav_index: never seen */
    int out_of_volume[3];               /* per hal_nav_index: out of volume */
    double rate;                        /* [Hz] */
    double noise_mm;                    /* 3D RMS [mm] */
    double latency;                     /* [s] */
    uint64_t seed;
    int backend_mujoco;
    int bad_crc_every;                  /* every N-th BX reply's body CRC broken (0: off) */
    int bx_error_every;                 /* every N-th BX answered ERROR0C (0: off) */
    char fail_cmd[16];                  /* this command always answers its error ("": none) */
} ndi_sim_config;

typedef struct {
    uint64_t recv_ns;                   /* arrival, sim clock */
    int visible[3];
    double p[3][3];                     /* [m] camera frame */
    double q[3][4];
} ndi_sim_truth;

typedef struct {
    ndi_sim_config cfg;
    /* session */
    int initialized, tracking;
    int n_handles;
    uint8_t handle_loaded[NDI_SIM_MAX_TOOLS];   /* bytes written by PVWR > 0 */
    uint8_t handle_init[NDI_SIM_MAX_TOOLS], handle_enabled[NDI_SIM_MAX_TOOLS];
    uint64_t bx_count;                  /* BX replies of this session */
    /* ground truth (mujoco backend) */
    ndi_sim_truth truth[NDI_SIM_TRUTH_RING];
    uint64_t truth_count;
    /* counters (whole run) */
    uint64_t commands, errors, bx_total, bad_crc_sent;
} ndi_sim;

void ndi_sim_init(ndi_sim *s, const ndi_sim_config *cfg);
/* A new connection: the session starts from power-up (not initialized). */
void ndi_sim_reset_session(ndi_sim *s);
/* Answers one command line (without its CR, modified in place) at time
 * now_ns (since start). The reply bytes go to out (ASCII with CRC and CR, or
 * a BX reply); returns their count (0: none fits). */
size_t ndi_sim_handle(ndi_sim *s, char *line, uint64_t now_ns, uint8_t *out, size_t cap);
/* Scripted motion of body index b (hal_nav_index) at t [s]: p [mm] in the
 * camera frame, q (w x y z). */
void ndi_sim_script(int b, double t, double p_mm[3], double q[4]);
/* Takes one ground-truth datagram (docs/plant.md's layout) that arrived at
 * now_ns. 0, or -1 if it is not one (wrong magic, version, length). */
int ndi_sim_truth_datagram(ndi_sim *s, const uint8_t *buf, size_t n, uint64_t now_ns);
/* hal_nav_index of a tool name, -1 if unknown. */
int ndi_sim_tool_index(const char *name);

#endif
