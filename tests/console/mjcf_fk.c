/*
 * mjcf_fk.c - the oracle of tests/console/check_model.py: MuJoCo's own
 * forward kinematics (mj_kinematics) of an MJCF model at given joint angles.
 *
 * Usage: mjcf_fk MODEL.xml < poses     (one line of nq numbers [rad] each)
 * Writes one JSON object per pose line: {"q": [...], "body": {NAME: {"p":
 * [x,y,z], "R": [9 row-major]}}, "geom": {...}, "site": {...}} (m, world
 * frame; unnamed elements are keyed "#INDEX"). Exit 0, 2 on a bad model
 * or pose line.
 */
#include <mujoco/mujoco.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void name_of(const mjModel *m, int type, int i, char *out, size_t n)
{
    const char *s = mj_id2name(m, type, i);
    if (s && *s)
        snprintf(out, n, "%s", s);
    else
        snprintf(out, n, "#%d", i);
}

static void frames(const mjModel *m, int type, int n, const mjtNum *xpos, const mjtNum *xmat)
{
    char name[256];
    for (int i = 0; i < n; i++) {
        name_of(m, type, i, name, sizeof(name));
        printf("%s\"%s\": {\"p\": [%.17g, %.17g, %.17g], \"R\": [", i ? ", " : "", name,
               xpos[3 * i], xpos[3 * i + 1], xpos[3 * i + 2]);
        for (int k = 0; k < 9; k++)
            printf("%s%.17g", k ? ", " : "", xmat[9 * i + k]);
        printf("]}");
    }
}

int main(int argc, char **argv)
{
    if (argc != 2 || strcmp(argv[1], "--help") == 0) {
        fprintf(stderr, "usage: mjcf_fk MODEL.xml < poses (nq numbers [rad] per line)\n");
        return argc == 2 ? 0 : 2;
    }
    char err[1000] = "";
    mjModel *m = mj_loadXML(argv[1], NULL, err, sizeof(err));
    if (!m) {
        fprintf(stderr, "mjcf_fk: %s: %s\n", argv[1], err);
        return 2;
    }
    mjData *d = mj_makeData(m);
    char line[4096];
    int rc = 0;
    while (fgets(line, sizeof(line), stdin)) {
        char *p = line, *end;
        int k = 0;
        for (; k < m->nq; k++) {
            double v = strtod(p, &end);
            if (end == p)
                break;
            d->qpos[k] = v;
            p = end;
        }
        if (k == 0)
            continue;
        if (k != m->nq) {
            fprintf(stderr, "mjcf_fk: a pose needs %d numbers\n", (int)m->nq);
            rc = 2;
            break;
        }
        mj_kinematics(m, d);
        printf("{\"q\": [");
        for (int i = 0; i < m->nq; i++)
            printf("%s%.17g", i ? ", " : "", d->qpos[i]);
        printf("], \"body\": {");
        frames(m, mjOBJ_BODY, m->nbody, d->xpos, d->xmat);
        printf("}, \"geom\": {");
        frames(m, mjOBJ_GEOM, m->ngeom, d->geom_xpos, d->geom_xmat);
        printf("}, \"site\": {");
        frames(m, mjOBJ_SITE, m->nsite, d->site_xpos, d->site_xmat);
        printf("}}\n");
    }
    mj_deleteData(d);
    mj_deleteModel(m);
    return rc;
}
