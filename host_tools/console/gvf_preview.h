/*
 * gvf_preview.h - the GVF planning panel's server side (issue 10 section 2,
 * Application): a fixture spec in the scenario syntax (docs/scenario.md,
 * "GVF CLASS key=value ...", mm and deg) parsed with proto_text_command(),
 * the one parser of that syntax, into the geometry the 3D view draws before
 * the fixture starts (host_tools/console/www/view3d.js, docs/console.md
 * "Planning a fixture").
 *
 * Contract:
 *   - `spec` is the line after "GVF " or with it ("cone at=620,0,330,180,0,-90
 *     l=0,0,-1 phi=25 muv=2" and "GVF cone ..." are the same). A trailing
 *     `wait` is allowed and ignored.
 *   - at=tcp (or no at=, the parser's default) places the fixture at the
 *     TCP pose the caller gives (`tcp_p` [m], `tcp_R` row-major base_R_tcp):
 *     what the target will do at the start (PROTO_VF_F_TARGET_AT_TCP). The
 *     units (l, l2, a, a2) are turned into the base frame by the spec's
 *     frame= (base: as given; target: R_tar u; tcp: R_tcp u, with the TCP
 *     given), as the firmware's vf_fixture.c does at the start.
 *   - The result is the fixture in SI, base frame (gvf_preview struct), and
 *     as one JSON object (gvf_preview_json) with the keys of docs/console.md
 *     "GVF planning": class, trans, rot, frame, at_tcp, p, R, l, a, r_u,
 *     square, bounded_u, r_v, mu_v, phi, r_ur, bounded_ur, pts, line (the
 *     command line the panel sends to start it).
 *   - Syntax only, as proto_text: the target checks the numbers (ranges,
 *     unit lengths) when the fixture starts.
 *   - Returns 0, or -1 with a message in err (the parser's words). No
 *     globals, re-entrant; gvf_preview_json allocates (the caller frees).
 */
#ifndef MODICAS_CONSOLE_GVF_PREVIEW_H
#define MODICAS_CONSOLE_GVF_PREVIEW_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GVF_PREVIEW_MAX_PTS 32

typedef struct {
    char cls[16];              /* the class as given: cone, axis, ... (lower case) */
    int trans, rot, frame;     /* PROTO_VF_T_*, PROTO_VF_R_*, PROTO_VF_FRAME_* */
    int at_tcp;                /* 1: placed at the given TCP pose */
    double p[3];               /* the target's origin (the cone's apex, ...), base [m] */
    double R[9];               /* base_R_target, row-major */
    double l[2][3];            /* linear units, base frame (unit vectors) */
    double a[2][3];            /* angular units, base frame */
    int bounded_u, square;     /* a translational boundary; the plane's is a rectangle */
    double r_u[2];             /* its radius / half-sides [m] */
    double r_v, mu_v;          /* tube radius, wall transition [m] */
    double phi;                /* cone half-angle [rad] */
    int bounded_ur;            /* a rotational boundary */
    double r_ur;               /* [rad] */
    int n_pts;                 /* spline control points */
    double pts[GVF_PREVIEW_MAX_PTS][3];
} gvf_preview;

int gvf_preview_parse(const char *spec, const double tcp_p[3], const double tcp_R[9],
                      gvf_preview *out, char *err, size_t errlen);

/* The JSON object of docs/console.md (malloc'd, NUL-terminated); NULL when
 * out of memory. `line` is the command the panel sends ("GVF ...", echoed). */
char *gvf_preview_json(const gvf_preview *g, const char *line);

/* Names of the enums as the JSON spells them ("LINE", "AXIS", "base"). */
const char *gvf_preview_trans_name(int trans);
const char *gvf_preview_rot_name(int rot);

#ifdef __cplusplus
}
#endif

#endif
