/*
 * bench_gvf - compute time of HPL-FTS and of one GVF cycle for each fixture
 * class with each inverse (not a test): writes build/bench/gvf.json.
 *
 * HPL-FTS runs against the `ideal` HAL (a new sample every period, a hand
 * wrench applied). A GVF cycle is gvf_step() with its FK, at the thesis's
 * working pose {0,15,100,0,-25,0} (TCP 100 mm), with a 10 N push that has
 * components along and across the fixture; the pose moves a little every
 * call (an ideal integrator), so that the spline's closest-point search and
 * the boundaries do real work. Median and p99 over 100,000 calls each.
 *
 * usage: bench_gvf --out FILE.json
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "control/ctl_params.h"
#include "fts/hpl_fts.h"
#include "hal.h"
#include "hal_registry.h"
#include "vf/gvf.h"

#include "bench_util.h"

#define CALLS 100000

static double samples[CALLS];
static gvf_state gstate;

static void stats(double *v, int n, double *p50, double *p99)
{
    qsort(v, (size_t)n, sizeof(double), bench_cmp_double);
    *p50 = v[n / 2];
    *p99 = v[(int)(0.99 * n)];
}

static int bench_fts(FILE *out)
{
    hal_instance *hal = hal_find("ideal");
    hal_options o;
    hal_options_default(&o);
    const double q0[6] = { 0, 15 * M_PI / 180, 100 * M_PI / 180, 0, -25 * M_PI / 180, 0 };
    memcpy(o.q0, q0, sizeof(q0));
    if (hal_open(hal, &o) != HAL_OK)
        return -1;
    hal_hand h;
    memset(&h, 0, sizeof(h));
    h.mode = HAL_HAND_WRENCH;
    h.wrench[1] = 10.0;
    h.switch_pressed = 1;
    hal_sim_set_hand(hal, &h);
    pa10_kin_params kp;
    pa10_kin_params_default(&kp);
    pa10_kin_set_tcp(&kp, 0, 0, 0.1, 0, 0, 0);
    pa10_fk fk;
    pa10_fk_compute(&kp, q0, &fk);
    static hpl_fts f;
    hpl_fts_params p;
    hpl_fts_params_default(&p, 0.001);
    hpl_fts_init(&f, &p);
    for (int k = 0; k < CALLS; k++) {
        hal_sim_step(hal, 0.001);
        double t0 = bench_now_s();
        hpl_fts_exec(&f, hal, &kp, &fk);
        samples[k] = bench_now_s() - t0;
    }
    hal_close(hal);
    double p50, p99;
    stats(samples, CALLS, &p50, &p99);
    fprintf(out, "  \"hpl_fts\": {\"median_ns\": %.0f, \"p99_ns\": %.0f, \"calls\": %d},\n",
            p50 * 1e9, p99 * 1e9, CALLS);
    printf("%-22s %-8s %12.0f %12.0f\n", "HPL-FTS", "-", p50 * 1e9, p99 * 1e9);
    return 0;
}

typedef struct {
    const char *name;
    void (*fill)(vf_spec *s, const kin_pose *T);
} fixture_case;

static const double ly[3] = { 0, 1, 0 }, lx[3] = { 1, 0, 0 }, lz[3] = { 0, 0, 1 };

static void f_target(vf_spec *s, const kin_pose *T) { vf_spec_target(s, T); }
static void f_axis(vf_spec *s, const kin_pose *T) { vf_spec_axis(s, T, ly, 0.05, 0.01); }
static void f_rotaxis(vf_spec *s, const kin_pose *T) { vf_spec_rot_axis(s, T, lz, 0.5, 0.1); }
static void f_plane(vf_spec *s, const kin_pose *T) { vf_spec_plane_circle(s, T, lx, ly, 0.05, 0.01); }
static void f_square(vf_spec *s, const kin_pose *T) { vf_spec_plane_square(s, T, lx, ly, 0.05, 0.03, 0.01); }
static void f_rot2(vf_spec *s, const kin_pose *T) { vf_spec_rot_two_axes(s, T, lx, ly, 0.5, 0.1); }
static void f_tube(vf_spec *s, const kin_pose *T) { vf_spec_tube(s, T, ly, 0.005, 0.001, 0.05, 0.01); }
static void f_cone(vf_spec *s, const kin_pose *T)
{
    kin_pose A = *T;
    A.p.v[1] += 0.05; /* apex 50 mm ahead along +Y, the approach direction */
    vf_spec_cone(s, &A, ly, 0.35, 0.002);
}
static void f_spline(vf_spec *s, const kin_pose *T)
{
    double pts[8][3];
    for (int i = 0; i < 8; i++) {
        pts[i][0] = T->p.v[0] + 0.02 * sin(i * 0.8);
        pts[i][1] = T->p.v[1] + 0.015 * (i - 3);
        pts[i][2] = T->p.v[2];
    }
    vf_spec_spline(s, &T->R, (const double(*)[3])pts, 8, 0.005);
}
static void f_free(vf_spec *s, const kin_pose *T)
{
    (void)T;
    vf_spec_free(s);
}

static const fixture_case cases[] = {
    { "reference_target", f_target }, { "axis", f_axis }, { "rotate_axis", f_rotaxis },
    { "plane_circle", f_plane }, { "plane_square", f_square }, { "rotate_two_axes", f_rot2 },
    { "tube", f_tube }, { "cone", f_cone }, { "spline", f_spline }, { "free", f_free },
};

static int bench_gvf_cases(FILE *out)
{
    ctl_params p;
    ctl_params_default(&p);
    p.dt = 0.001;
    p.adj.dt = 0.001;
    pa10_kin_set_tcp(&p.kin, 0, 0, 0.1, 0, 0, 0);
    gvf_params gp;
    gvf_params_default(&gp);
    const double q0[6] = { 0, 15 * M_PI / 180, 100 * M_PI / 180, 0, -25 * M_PI / 180, 0 };
    const double wrench[6] = { 3.0, 9.5, 3.0, 0.1, 0.1, 0.1 };
    fprintf(out, "  \"gvf_cycle\": {\n");
    int nc = (int)(sizeof(cases) / sizeof(cases[0]));
    for (int c = 0; c < nc; c++) {
        fprintf(out, "    \"%s\": {", cases[c].name);
        for (int m = 0; m < 2; m++) {
            ctl_joint_state js;
            memcpy(js.q, q0, sizeof(q0));
            memset(js.qd, 0, sizeof(js.qd));
            pa10_fk fk;
            pa10_fk_compute(&p.kin, js.q, &fk);
            vf_spec s;
            vf_spec_default(&s);
            cases[c].fill(&s, &fk.base_T_tcp);
            s.ik = m == 0 ? VF_IK_DLS : VF_IK_ADJOINT;
            char why[160];
            int detail = 0;
            if (gvf_check(&p, &gp, &s, &js, &detail, why, sizeof(why)) != CTL_OK) {
                fprintf(stderr, "bench_gvf: %s refused: %s\n", cases[c].name, why);
                return -1;
            }
            gvf_init(&gstate);
            if (gvf_start(&gstate, &p, &gp, &js, &s) != CTL_OK)
                return -1;
            double qd[6];
            gvf_info info;
            for (int k = 0; k < CALLS; k++) {
                double t = k * p.dt;
                double t0 = bench_now_s();
                pa10_fk_compute(&p.kin, js.q, &fk);
                gvf_step(&gstate, &p, &gp, &js, &fk, wrench, 1u, t, qd, &info);
                samples[k] = bench_now_s() - t0;
                for (int i = 0; i < 6; i++) {
                    js.q[i] += qd[i] * p.dt;
                    js.qd[i] = qd[i];
                }
                if (k % 2000 == 1999) /* back to the start: stay in the working area */
                    memcpy(js.q, q0, sizeof(q0));
            }
            double p50, p99;
            stats(samples, CALLS, &p50, &p99);
            fprintf(out, "\"%s\": {\"median_ns\": %.0f, \"p99_ns\": %.0f, \"calls\": %d}%s",
                    m == 0 ? "dls" : "adjoint", p50 * 1e9, p99 * 1e9, CALLS, m == 0 ? ", " : "");
            printf("%-22s %-8s %12.0f %12.0f\n", cases[c].name, m == 0 ? "dls" : "adjoint",
                   p50 * 1e9, p99 * 1e9);
        }
        fprintf(out, "}%s\n", c + 1 < nc ? "," : "");
    }
    fprintf(out, "  }\n");
    return 0;
}

int main(int argc, char **argv)
{
    const char *outp = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--out") == 0 && i + 1 < argc)
            outp = argv[++i];
        else {
            fprintf(stderr, "usage: bench_gvf --out FILE.json\n");
            return strcmp(argv[i], "--help") == 0 ? 0 : 2;
        }
    }
    if (!outp) {
        fprintf(stderr, "usage: bench_gvf --out FILE.json\n");
        return 2;
    }
    FILE *out = fopen(outp, "w");
    if (!out) {
        perror(outp);
        return 1;
    }
    printf("%-22s %-8s %12s %12s\n", "cycle", "inverse", "median [ns]", "p99 [ns]");
    fprintf(out, "{\n  \"note\": \"ideal HAL / module level, 1 kHz, %d calls each; GVF includes its FK\",\n", CALLS);
    if (bench_fts(out) != 0 || bench_gvf_cases(out) != 0) {
        fclose(out);
        return 1;
    }
    fprintf(out, "}\n");
    fclose(out);
    printf("wrote %s\n", outp);
    return 0;
}
