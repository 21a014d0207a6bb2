/* gvf_preview.c - see gvf_preview.h. */
#include "gvf_preview.h"

#include <ctype.h>
#include <jansson.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "proto_text.h"

static const char *const trans_names[] = { "FIXED", "FREE", "LINE", "PLANE", "TUBE", "CONE",
                                           "SPLINE" };
static const char *const rot_names[] = { "FIXED", "FREE", "AXIS", "TWO_AXES" };
static const char *const frame_names[] = { "base", "target", "tcp" };

const char *gvf_preview_trans_name(int t)
{
    return t >= 0 && t < PROTO_VF_T__COUNT ? trans_names[t] : "?";
}

const char *gvf_preview_rot_name(int r)
{
    return r >= 0 && r < PROTO_VF_R__COUNT ? rot_names[r] : "?";
}

static void mat_vec(const double R[9], const double v[3], double out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

int gvf_preview_parse(const char *spec, const double tcp_p[3], const double tcp_R[9],
                      gvf_preview *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    while (*spec == ' ' || *spec == '\t')
        spec++;
    char line[PROTO_TEXT_LINE_MAX];
    int with_kw = strncasecmp(spec, "GVF", 3) == 0 && (spec[3] == ' ' || spec[3] == '\t');
    int n = snprintf(line, sizeof line, "%s%s", with_kw ? "" : "GVF ", spec);
    if (n < 0 || (size_t)n >= sizeof line) {
        snprintf(err, errlen, "the spec is longer than %d characters", PROTO_TEXT_LINE_MAX - 1);
        return -1;
    }
    /* the class word, for the panel (the parser has checked it below) */
    const char *c = line + 4;
    while (*c == ' ' || *c == '\t')
        c++;
    size_t k = 0;
    while (c[k] && c[k] != ' ' && c[k] != '\t' && k + 1 < sizeof out->cls) {
        out->cls[k] = (char)tolower((unsigned char)c[k]);
        k++;
    }
    proto_command cmd;
    if (proto_text_command(line, &cmd, err, errlen) != 0)
        return -1;
    if (cmd.kind != PROTO_CMD_GVF) {
        snprintf(err, errlen, "not a GVF command");
        return -1;
    }
    const proto_fixture *s = &cmd.u.gvf;
    out->trans = s->trans;
    out->rot = s->rot;
    out->frame = s->frame;
    out->at_tcp = (s->flags & PROTO_VF_F_TARGET_AT_TCP) != 0;
    if (out->at_tcp) {
        memcpy(out->p, tcp_p, sizeof out->p);
        memcpy(out->R, tcp_R, sizeof out->R);
    } else {
        memcpy(out->p, s->target_p, sizeof out->p);
        memcpy(out->R, s->target_R, sizeof out->R);
    }
    for (int i = 0; i < 2; i++) {
        switch (s->frame) {
        case PROTO_VF_FRAME_TARGET:
            mat_vec(out->R, s->l[i], out->l[i]);
            mat_vec(out->R, s->a[i], out->a[i]);
            break;
        case PROTO_VF_FRAME_TCP:
            mat_vec(tcp_R, s->l[i], out->l[i]);
            mat_vec(tcp_R, s->a[i], out->a[i]);
            break;
        default:
            memcpy(out->l[i], s->l[i], sizeof out->l[i]);
            memcpy(out->a[i], s->a[i], sizeof out->a[i]);
            break;
        }
    }
    out->bounded_u = (s->flags & PROTO_VF_F_BOUND_U) != 0;
    out->square = (s->flags & PROTO_VF_F_SQUARE) != 0;
    out->r_u[0] = s->r_u[0];
    out->r_u[1] = s->r_u[1];
    out->r_v = s->r_v;
    out->mu_v = s->mu_v;
    out->phi = s->cone_phi;
    out->bounded_ur = (s->flags & PROTO_VF_F_BOUND_UR) != 0;
    out->r_ur = s->r_ur;
    out->n_pts = s->n_pts <= GVF_PREVIEW_MAX_PTS ? s->n_pts : GVF_PREVIEW_MAX_PTS;
    for (int i = 0; i < out->n_pts; i++)
        memcpy(out->pts[i], s->pts[i], sizeof out->pts[i]);
    return 0;
}

static json_t *vec(const double *v, int n)
{
    json_t *a = json_array();
    for (int i = 0; i < n; i++)
        json_array_append_new(a, json_real(v[i]));
    return a;
}

char *gvf_preview_json(const gvf_preview *g, const char *line)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    json_object_set_new(o, "class", json_string(g->cls));
    json_object_set_new(o, "trans", json_string(gvf_preview_trans_name(g->trans)));
    json_object_set_new(o, "rot", json_string(gvf_preview_rot_name(g->rot)));
    json_object_set_new(o, "frame", json_string(g->frame >= 0 && g->frame < 3
                                                    ? frame_names[g->frame] : "?"));
    json_object_set_new(o, "at_tcp", json_boolean(g->at_tcp));
    json_object_set_new(o, "p", vec(g->p, 3));
    json_object_set_new(o, "R", vec(g->R, 9));
    json_t *l = json_array(), *a = json_array();
    for (int i = 0; i < 2; i++) {
        json_array_append_new(l, vec(g->l[i], 3));
        json_array_append_new(a, vec(g->a[i], 3));
    }
    json_object_set_new(o, "l", l);
    json_object_set_new(o, "a", a);
    json_object_set_new(o, "bounded_u", json_boolean(g->bounded_u));
    json_object_set_new(o, "square", json_boolean(g->square));
    json_object_set_new(o, "r_u", vec(g->r_u, 2));
    json_object_set_new(o, "r_v", json_real(g->r_v));
    json_object_set_new(o, "mu_v", json_real(g->mu_v));
    json_object_set_new(o, "phi", json_real(g->phi));
    json_object_set_new(o, "bounded_ur", json_boolean(g->bounded_ur));
    json_object_set_new(o, "r_ur", json_real(g->r_ur));
    json_t *pts = json_array();
    for (int i = 0; i < g->n_pts; i++)
        json_array_append_new(pts, vec(g->pts[i], 3));
    json_object_set_new(o, "pts", pts);
    if (line)
        json_object_set_new(o, "line", json_string(line));
    char *s = json_dumps(o, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(o);
    return s;
}
