/* teach.c - see teach.h. */
#include "teach.h"

#include <dirent.h>
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define RAD2DEG (180.0 / 3.14159265358979323846)

#define ERR(code, ...) do { if (err && errlen) snprintf(err, errlen, __VA_ARGS__); return (code); } while (0)

void teach_init(teach_list *l)
{
    memset(l, 0, sizeof *l);
}

int teach_name_ok(const char *name)
{
    size_t n = name ? strlen(name) : 0;
    if (n == 0 || n >= TEACH_NAME_MAX)
        return 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)name[i];
        if (c <= ' ' || c >= 0x7f)
            return 0;
    }
    return 1;
}

void teach_quat_to_rpy(const double q[4], double rpy[3])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double r00 = 1 - 2 * (y * y + z * z), r10 = 2 * (x * y + w * z);
    const double r20 = 2 * (x * z - w * y), r21 = 2 * (y * z + w * x), r22 = 1 - 2 * (x * x + y * y);
    rpy[1] = atan2(-r20, sqrt(r00 * r00 + r10 * r10));
    rpy[2] = atan2(r10, r00);
    rpy[0] = atan2(r21, r22);
}

static int finite_n(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

int teach_store(teach_list *l, const char *name, const double q[6], const double p[3],
                const double rpy[3])
{
    if (!teach_name_ok(name))
        return TEACH_E_NAME;
    if (!finite_n(q, 6) || !finite_n(p, 3) || !finite_n(rpy, 3))
        return TEACH_E_VALUE;
    if (l->n >= TEACH_MAX)
        return TEACH_E_FULL;
    teach_pose *t = &l->pose[l->n++];
    memset(t, 0, sizeof *t);
    snprintf(t->name, sizeof t->name, "%s", name);
    memcpy(t->q, q, sizeof t->q);
    memcpy(t->p, p, sizeof t->p);
    memcpy(t->rpy, rpy, sizeof t->rpy);
    return TEACH_OK;
}

int teach_move(teach_list *l, int from, int to)
{
    if (from < 0 || from >= l->n || to < 0 || to >= l->n)
        return TEACH_E_INDEX;
    teach_pose t = l->pose[from];
    if (from < to)
        memmove(&l->pose[from], &l->pose[from + 1], (size_t)(to - from) * sizeof t);
    else if (from > to)
        memmove(&l->pose[to + 1], &l->pose[to], (size_t)(from - to) * sizeof t);
    l->pose[to] = t;
    return TEACH_OK;
}

int teach_delete(teach_list *l, int i)
{
    if (i < 0 || i >= l->n)
        return TEACH_E_INDEX;
    memmove(&l->pose[i], &l->pose[i + 1], (size_t)(l->n - i - 1) * sizeof l->pose[0]);
    l->n--;
    return TEACH_OK;
}

int teach_rename(teach_list *l, int i, const char *name)
{
    if (i < 0 || i >= l->n)
        return TEACH_E_INDEX;
    if (!teach_name_ok(name))
        return TEACH_E_NAME;
    snprintf(l->pose[i].name, sizeof l->pose[i].name, "%s", name);
    return TEACH_OK;
}

int teach_line(const teach_list *l, int i, teach_mode mode, char *out, size_t n)
{
    if (i < 0 || i >= l->n)
        return TEACH_E_INDEX;
    const teach_pose *t = &l->pose[i];
    int k;
    if (mode == TEACH_LIN)
        k = snprintf(out, n, "LIN %.17g %.17g %.17g %.17g %.17g %.17g", t->p[0] * 1e3,
                     t->p[1] * 1e3, t->p[2] * 1e3, t->rpy[0] * RAD2DEG, t->rpy[1] * RAD2DEG,
                     t->rpy[2] * RAD2DEG);
    else
        k = snprintf(out, n, "PTP %.17g %.17g %.17g %.17g %.17g %.17g", t->q[0] * RAD2DEG,
                     t->q[1] * RAD2DEG, t->q[2] * RAD2DEG, t->q[3] * RAD2DEG,
                     t->q[4] * RAD2DEG, t->q[5] * RAD2DEG);
    return k >= 0 && (size_t)k < n ? TEACH_OK : TEACH_E_VALUE;
}

static json_t *vec(const double *v, int n)
{
    json_t *a = json_array();
    for (int i = 0; i < n; i++)
        json_array_append_new(a, json_real(v[i]));
    return a;
}

char *teach_to_json(const teach_list *l)
{
    json_t *o = json_object(), *arr = json_array();
    if (!o || !arr) {
        json_decref(o);
        json_decref(arr);
        return NULL;
    }
    json_object_set_new(o, "format", json_string("modicas-teach/1"));
    for (int i = 0; i < l->n; i++) {
        const teach_pose *t = &l->pose[i];
        json_t *p = json_object();
        json_object_set_new(p, "name", json_string(t->name));
        json_object_set_new(p, "q_rad", vec(t->q, 6));
        json_object_set_new(p, "p_m", vec(t->p, 3));
        json_object_set_new(p, "rpy_rad", vec(t->rpy, 3));
        json_array_append_new(arr, p);
    }
    json_object_set_new(o, "poses", arr);
    char *s = json_dumps(o, JSON_INDENT(1) | JSON_REAL_PRECISION(17));
    json_decref(o);
    return s;
}

static int get_vec(json_t *p, const char *key, double *out, int n)
{
    json_t *a = json_object_get(p, key);
    if (!json_is_array(a) || (int)json_array_size(a) != n)
        return -1;
    for (int i = 0; i < n; i++) {
        json_t *x = json_array_get(a, (size_t)i);
        if (!json_is_number(x))
            return -1;
        out[i] = json_number_value(x);
    }
    return 0;
}

int teach_from_json(const char *text, teach_list *l, char *err, size_t errlen)
{
    json_error_t je;
    json_t *o = json_loads(text, 0, &je);
    if (!o)
        ERR(TEACH_E_FORMAT, "not JSON: %s (line %d)", je.text, je.line);
    int rc = TEACH_OK;
    json_t *fmt = json_object_get(o, "format");
    json_t *arr = json_object_get(o, "poses");
    if (!json_is_string(fmt) || strcmp(json_string_value(fmt), "modicas-teach/1") != 0) {
        snprintf(err, errlen, "not a teach file (format is not \"modicas-teach/1\")");
        rc = TEACH_E_FORMAT;
    } else if (!json_is_array(arr)) {
        snprintf(err, errlen, "no \"poses\" array");
        rc = TEACH_E_FORMAT;
    } else if (json_array_size(arr) > TEACH_MAX) {
        snprintf(err, errlen, "%zu poses, at most %d", json_array_size(arr), TEACH_MAX);
        rc = TEACH_E_FULL;
    }
    teach_list tmp;
    teach_init(&tmp);
    for (size_t i = 0; rc == TEACH_OK && i < json_array_size(arr); i++) {
        json_t *p = json_array_get(arr, i);
        json_t *name = json_object_get(p, "name");
        double q[6], pos[3], rpy[3];
        if (!json_is_object(p) || !json_is_string(name) || get_vec(p, "q_rad", q, 6) != 0 ||
            get_vec(p, "p_m", pos, 3) != 0 || get_vec(p, "rpy_rad", rpy, 3) != 0) {
            snprintf(err, errlen, "pose %zu: needs name, q_rad[6], p_m[3], rpy_rad[3]", i + 1);
            rc = TEACH_E_FORMAT;
            break;
        }
        rc = teach_store(&tmp, json_string_value(name), q, pos, rpy);
        if (rc != TEACH_OK)
            snprintf(err, errlen, "pose %zu: %s", i + 1,
                     rc == TEACH_E_NAME ? "a bad name" : "a bad value");
    }
    json_decref(o);
    if (rc == TEACH_OK)
        *l = tmp;
    return rc;
}

int teach_path(const char *dir, const char *file, char *path, size_t n)
{
    size_t len = file ? strlen(file) : 0;
    if (len == 0 || len > TEACH_FILE_MAX || file[0] == '.')
        return TEACH_E_NAME;
    for (size_t i = 0; i < len; i++) {
        char c = file[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '.' || c == '_' || c == '-'))
            return TEACH_E_NAME;
    }
    int has_ext = len > 5 && strcmp(file + len - 5, ".json") == 0;
    int k = snprintf(path, n, "%s/%s%s", dir, file, has_ext ? "" : ".json");
    return k >= 0 && (size_t)k < n ? TEACH_OK : TEACH_E_NAME;
}

int teach_save(const teach_list *l, const char *dir, const char *file, char *err, size_t errlen)
{
    char path[4096], tmp[4200];
    if (teach_path(dir, file, path, sizeof path) != TEACH_OK)
        ERR(TEACH_E_NAME, "a file name is 1..%d characters of A-Z a-z 0-9 . _ -", TEACH_FILE_MAX);
    char *text = teach_to_json(l);
    if (!text)
        ERR(TEACH_E_IO, "out of memory");
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "w");
    if (!f) {
        free(text);
        ERR(TEACH_E_IO, "%s: %s", tmp, strerror(errno));
    }
    int bad = fputs(text, f) < 0 || fputc('\n', f) == EOF;
    bad |= fclose(f) != 0;
    free(text);
    if (bad || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        ERR(TEACH_E_IO, "%s: %s", path, strerror(e));
    }
    return TEACH_OK;
}

int teach_load(teach_list *l, const char *dir, const char *file, char *err, size_t errlen)
{
    char path[4096];
    if (teach_path(dir, file, path, sizeof path) != TEACH_OK)
        ERR(TEACH_E_NAME, "a file name is 1..%d characters of A-Z a-z 0-9 . _ -", TEACH_FILE_MAX);
    FILE *f = fopen(path, "r");
    if (!f)
        ERR(TEACH_E_IO, "%s: %s", path, strerror(errno));
    char *buf = NULL;
    size_t cap = 0, len = 0;
    for (;;) {
        if (len + 4096 + 1 > cap) {
            size_t nc = cap ? cap * 2 : 8192;
            if (nc > (1u << 22)) {
                free(buf);
                fclose(f);
                ERR(TEACH_E_FORMAT, "%s: larger than 4 MiB", path);
            }
            char *nb = realloc(buf, nc);
            if (!nb) {
                free(buf);
                fclose(f);
                ERR(TEACH_E_IO, "out of memory");
            }
            buf = nb;
            cap = nc;
        }
        size_t r = fread(buf + len, 1, 4096, f);
        len += r;
        if (r < 4096)
            break;
    }
    int rd_err = ferror(f);
    fclose(f);
    if (rd_err) {
        free(buf);
        ERR(TEACH_E_IO, "%s: read error", path);
    }
    buf[len] = '\0';
    int rc = teach_from_json(buf, l, err, errlen);
    free(buf);
    return rc;
}

static int cmp_names(const void *a, const void *b)
{
    return strcmp((const char *)a, (const char *)b);
}

int teach_list_files(const char *dir, char names[][TEACH_FILE_MAX + 6], int max)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    int n = 0;
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d)) != NULL && n < max) {
        size_t len = strlen(e->d_name);
        if (len <= 5 || strcmp(e->d_name + len - 5, ".json") != 0)
            continue;
        if (teach_path(dir, e->d_name, path, sizeof path) != TEACH_OK)
            continue;
        snprintf(names[n++], TEACH_FILE_MAX + 6, "%s", e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], cmp_names);
    return n;
}

/* ---- the player ---- */

int teach_play_begin(teach_player *p, const teach_list *l, teach_mode mode, int first, int last)
{
    memset(p, 0, sizeof *p);
    if (last < 0)
        last = l->n - 1;
    if (l->n == 0 || first < 0 || first > last || last >= l->n) {
        p->state = TEACH_PLAY_IDLE;
        return l->n == 0 ? TEACH_E_EMPTY : TEACH_E_INDEX;
    }
    p->state = TEACH_PLAY_RUNNING;
    p->mode = mode;
    p->first = first;
    p->last = last;
    p->next = first;
    return TEACH_OK;
}

int teach_play_line(const teach_player *p, const teach_list *l, char *out, size_t n)
{
    if (p->state != TEACH_PLAY_RUNNING || p->next > p->last)
        return TEACH_E_EMPTY;
    return teach_line(l, p->next, p->mode, out, n);
}

void teach_play_result(teach_player *p, int ok, const char *reason)
{
    if (p->state != TEACH_PLAY_RUNNING)
        return;
    if (!ok) {
        p->state = TEACH_PLAY_FAILED;
        snprintf(p->reason, sizeof p->reason, "%s", reason ? reason : "failed");
        return;
    }
    p->reached++;
    p->next++;
    if (p->next > p->last)
        p->state = TEACH_PLAY_DONE;
}

void teach_play_stop(teach_player *p)
{
    if (p->state == TEACH_PLAY_RUNNING)
        p->state = TEACH_PLAY_STOPPED;
}

double teach_play_progress(const teach_player *p)
{
    int total = p->last - p->first + 1;
    if (p->state == TEACH_PLAY_IDLE || total <= 0)
        return 0.0;
    return (double)p->reached / (double)total;
}

const char *teach_play_state_name(teach_play_state s)
{
    switch (s) {
    case TEACH_PLAY_IDLE: return "idle";
    case TEACH_PLAY_RUNNING: return "running";
    case TEACH_PLAY_DONE: return "done";
    case TEACH_PLAY_FAILED: return "failed";
    case TEACH_PLAY_STOPPED: return "stopped";
    }
    return "?";
}
