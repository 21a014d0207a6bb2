/*
 * bench_lin - compute time of LIN's path check (lin_check: the time law's
 * survey and planning passes, docs/controllers.md "The time law") for a
 * regular and for singular lines, and of one lin_step (not a test): writes
 * build/bench/lin.json. The check runs in the CPM, outside the cycle.
 *
 * Lines (TCP 100 mm, adjoint, 1 kHz, lin_v_max 0.1 m/s unless named):
 *   regular   from {-8,18,97,25,-40,0} by the translation and rotation of
 *             the singular line below (away from the wrist singularity)
 *   wrist_w1_N  from {-8,18,97,N,4,0} to the pose of {8,24,92,N,-4,0}:
 *             W2 passes 0 near W1 = N deg (N = 0, 25, 50, m50 = -50; 0 also
 *             at 30 and 200 mm/s; 90: refused, W1 would leave its range)
 *   near_6deg from {0,10,80,10,3,0} to the pose of {0,10,80,10,-3,0}
 * For each: the planned duration, the nominal one, the lowest rate, and the
 * median of the check's wall time over a few calls.
 *
 * usage: bench_lin --out FILE.json
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "control/ctl_params.h"
#include "control/lin.h"

#include "bench_util.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void deg6(const double d[6], double q[6])
{
    for (int i = 0; i < 6; i++)
        q[i] = d[i] * M_PI / 180.0;
}

typedef struct {
    const char *name;
    double qa[6], qb[6];
    int twin; /* 1: the start is qa with W2 = -40, the same motion as qa -> qb */
    double v; /* lin_v_max [m/s] */
} line_case;

int main(int argc, char **argv)
{
    const char *out_path = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--out") && i + 1 < argc)
            out_path = argv[++i];
        else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            printf("usage: bench_lin --out FILE.json\n"
                   "The cost of LIN's path check (the time law) for regular and singular lines.\n");
            return 0;
        } else {
            fprintf(stderr, "bench_lin: unknown argument '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    ctl_params p;
    ctl_params_default(&p);
    pa10_kin_set_tcp(&p.kin, 0, 0, 0.1, 0, 0, 0);
    p.dt = 1e-3;
    p.ik_lin = CTL_IK_ADJOINT;
    const line_case cases[] = {
        { "regular", { -8, 18, 97, 25, 4, 0 }, { 8, 24, 92, 25, -4, 0 }, 1, 0.1 },
        { "wrist_w1_0", { -8, 18, 97, 0, 4, 0 }, { 8, 24, 92, 0, -4, 0 }, 0, 0.1 },
        { "wrist_w1_0_30mm_s", { -8, 18, 97, 0, 4, 0 }, { 8, 24, 92, 0, -4, 0 }, 0, 0.03 },
        { "wrist_w1_0_200mm_s", { -8, 18, 97, 0, 4, 0 }, { 8, 24, 92, 0, -4, 0 }, 0, 0.2 },
        { "wrist_w1_25", { -8, 18, 97, 25, 4, 0 }, { 8, 24, 92, 25, -4, 0 }, 0, 0.1 },
        { "wrist_w1_50", { -8, 18, 97, 50, 4, 0 }, { 8, 24, 92, 50, -4, 0 }, 0, 0.1 },
        { "wrist_w1_m50", { -8, 18, 97, -50, 4, 0 }, { 8, 24, 92, -50, -4, 0 }, 0, 0.1 },
        { "wrist_w1_90_refused", { -8, 18, 97, 90, 4, 0 }, { 8, 24, 92, 90, -4, 0 }, 0, 0.1 },
        { "near_6deg", { 0, 10, 80, 10, 3, 0 }, { 0, 10, 80, 10, -3, 0 }, 0, 0.1 },
    };
    const int nc = (int)(sizeof cases / sizeof cases[0]);
    FILE *out = out_path ? fopen(out_path, "w") : stdout;
    if (!out) {
        perror(out_path);
        return 1;
    }
    fprintf(out, "{\n  \"what\": \"lin_check (CPM, outside the cycle) and lin_step\",\n"
                 "  \"rate_hz\": 1000, \"lin_v_max_m_s\": %.3f,\n  \"lines\": {\n", p.lin_v_max);
    for (int c = 0; c < nc; c++) {
        p.lin_v_max = cases[c].v;
        double qa[6], qb[6];
        deg6(cases[c].qa, qa);
        deg6(cases[c].qb, qb);
        pa10_fk fa, fb;
        pa10_fk_compute(&p.kin, qa, &fa);
        pa10_fk_compute(&p.kin, qb, &fb);
        kin_pose target = fb.base_T_tcp;
        ctl_joint_state js;
        memset(&js, 0, sizeof js);
        memcpy(js.q, qa, sizeof js.q);
        if (cases[c].twin) { /* the same translation and rotation from W2 = -40 deg */
            double qr[6];
            memcpy(qr, qa, sizeof qr);
            qr[4] = -40.0 * M_PI / 180.0;
            pa10_fk fr;
            pa10_fk_compute(&p.kin, qr, &fr);
            kin_mat3 Rd, Rt;
            kin_m3_mul_nt(&fb.base_T_tcp.R, &fa.base_T_tcp.R, &Rd); /* Rb Ra^T */
            kin_m3_mul(&Rd, &fr.base_T_tcp.R, &Rt);
            target.R = Rt;
            for (int i = 0; i < 3; i++)
                target.p.v[i] = fr.base_T_tcp.p.v[i] + fb.base_T_tcp.p.v[i] - fa.base_T_tcp.p.v[i];
            memcpy(js.q, qr, sizeof js.q);
        }
        lin_cmd cmd;
        char why[200] = "";
        double t[5];
        int rc = CTL_OK;
        for (int k = 0; k < 5; k++) {
            double t0 = now();
            rc = lin_check(&p, &js, &target, &cmd, why, sizeof why);
            t[k] = now() - t0;
        }
        qsort(t, 5, sizeof(double), bench_cmp_double);
        double rmin = 1.0;
        if (rc == CTL_OK)
            for (int k = 0; k < LIN_KNOTS; k++)
                if (cmd.rate[k] < rmin)
                    rmin = cmd.rate[k];
        lin_state s;
        lin_init(&s);
        double nominal = 0.0;
        if (rc == CTL_OK) {
            lin_start(&s, &p, &js, &cmd);
            nominal = s.T;
        }
        /* one lin_step, median of the first 1000 cycles of the line */
        static double st[1000];
        double qd[6];
        int done;
        for (int k = 0; k < 1000 && rc == CTL_OK; k++) {
            double t0 = now();
            lin_step(&s, &p, &js, k * p.dt, qd, &done);
            st[k] = now() - t0;
            for (int i = 0; i < 6; i++)
                js.q[i] += qd[i] * p.dt;
        }
        if (rc == CTL_OK)
            qsort(st, 1000, sizeof(double), bench_cmp_double);
        fprintf(out,
                "    \"%s\": {\"accepted\": %s, \"why\": \"%s\", \"v_max_mm_s\": %.0f, \"nominal_s\": %.4f, "
                "\"planned_s\": %.4f, \"ratio\": %.3f, \"lowest_rate\": %.4f, \"check_ms_median\": %.3f, "
                "\"step_us_median\": %.3f}%s\n",
                cases[c].name, rc == CTL_OK ? "true" : "false", rc == CTL_OK ? "" : why, cases[c].v * 1e3,
                nominal, rc == CTL_OK ? cmd.T : 0.0, rc == CTL_OK && nominal > 0.0 ? cmd.T / nominal : 0.0,
                rmin, t[2] * 1e3, rc == CTL_OK ? st[500] * 1e6 : 0.0,
                c + 1 < nc ? "," : "");
        printf("bench_lin: %-12s %s planned %.3f s (nominal %.3f s, lowest rate %.3f), check %.1f ms\n",
               cases[c].name, rc == CTL_OK ? "accepted" : "refused", rc == CTL_OK ? cmd.T : 0.0, nominal,
               rmin, t[2] * 1e3);
    }
    fprintf(out, "  }\n}\n");
    if (out != stdout)
        fclose(out);
    return 0;
}
