/*
 * teach.h - the Teach panel's server side (issue 10 section 2, Application;
 * thesis 4.8's execution modules): a list of named poses taken from the
 * arm, edited (reorder, delete), saved to and loaded from a JSON file, and
 * played as PTP or LIN moves one after another (docs/console.md, "Teaching").
 *
 * Contract:
 *   - A pose is what the telemetry said when it was stored: the joint angles
 *     q [rad] and the TCP's position p [m] and roll-pitch-yaw rpy [rad]
 *     (R = Rz(yaw) Ry(pitch) Rx(roll), as LIN_RPY). SI inside; the command
 *     lines teach_line() makes are in mm and deg (the scenario syntax the
 *     event consumer takes, console_event.h).
 *   - Names: 1..TEACH_NAME_MAX-1 characters, printable, no blank (they are
 *     shown and saved); a name need not be unique. At most TEACH_MAX poses.
 *   - The file: {"format": "modicas-teach/1", "poses": [{"name": ..., "q_rad":
 *     [6], "p_m": [3], "rpy_rad": [3]}, ...]} (jansson). File names are
 *     1..64 characters of [A-Za-z0-9._-], not starting with '.', ".json"
 *     appended when missing, inside the directory given (no path escapes).
 *     Saving writes a temporary file and renames it (never a half file).
 *   - The player (teach_player) is the task's state: which pose is next,
 *     how far it is (progress 0..1), stopped or failed; the execution
 *     module sends the line, waits for its final reply and reports it.
 *   - Every function returns 0 (TEACH_OK) or a negative TEACH_E_* code with
 *     a message in err where it takes one. No globals; no allocation but
 *     jansson's inside the file functions.
 */
#ifndef MODICAS_CONSOLE_TEACH_H
#define MODICAS_CONSOLE_TEACH_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TEACH_MAX 64
#define TEACH_NAME_MAX 32
#define TEACH_FILE_MAX 64

enum {
    TEACH_OK = 0,
    TEACH_E_FULL = -1,      /* TEACH_MAX poses already */
    TEACH_E_NAME = -2,      /* a bad pose or file name */
    TEACH_E_INDEX = -3,     /* no such pose */
    TEACH_E_IO = -4,        /* the file could not be read or written */
    TEACH_E_FORMAT = -5,    /* the file is not a teach file */
    TEACH_E_VALUE = -6,     /* a number not finite */
    TEACH_E_EMPTY = -7      /* nothing to play */
};

typedef struct {
    char name[TEACH_NAME_MAX];
    double q[6];            /* [rad] */
    double p[3];            /* TCP, base frame [m] */
    double rpy[3];          /* [rad] */
} teach_pose;

typedef struct {
    int n;
    teach_pose pose[TEACH_MAX];
} teach_list;

typedef enum { TEACH_PTP = 0, TEACH_LIN = 1 } teach_mode;

void teach_init(teach_list *l);
/* Appends a pose. */
int teach_store(teach_list *l, const char *name, const double q[6], const double p[3],
                const double rpy[3]);
/* Moves pose `from` to position `to` (the others keep their order). */
int teach_move(teach_list *l, int from, int to);
int teach_delete(teach_list *l, int i);
int teach_rename(teach_list *l, int i, const char *name);
int teach_name_ok(const char *name);
/* The roll-pitch-yaw of a unit quaternion w x y z (the telemetry's tcp_q):
 * R = Rz(yaw) Ry(pitch) Rx(roll), pitch in [-pi/2, pi/2]. */
void teach_quat_to_rpy(const double q[4], double rpy[3]);

/* The command for pose i: "PTP q1 .. q6" [deg] or "LIN x y z roll pitch yaw"
 * [mm, deg], full precision (%.17g). */
int teach_line(const teach_list *l, int i, teach_mode mode, char *out, size_t n);

/* The list as the file's JSON (malloc'd text; NULL when out of memory) and
 * back (the list is replaced only when the whole text is valid). */
char *teach_to_json(const teach_list *l);
int teach_from_json(const char *text, teach_list *l, char *err, size_t errlen);

/* DIR/FILE(.json). The path made is in `path` when given (n >= 4096 fits). */
int teach_path(const char *dir, const char *file, char *path, size_t n);
int teach_save(const teach_list *l, const char *dir, const char *file, char *err, size_t errlen);
int teach_load(teach_list *l, const char *dir, const char *file, char *err, size_t errlen);
/* The names of the teach files in dir (sorted; at most max). */
int teach_list_files(const char *dir, char names[][TEACH_FILE_MAX + 6], int max);

/* ---- playing the list ---- */
typedef enum {
    TEACH_PLAY_IDLE = 0, TEACH_PLAY_RUNNING, TEACH_PLAY_DONE, TEACH_PLAY_FAILED,
    TEACH_PLAY_STOPPED
} teach_play_state;

typedef struct {
    teach_play_state state;
    teach_mode mode;
    int first, last;        /* the poses played, first..last inclusive */
    int next;               /* the pose whose move is next or under way */
    int reached;            /* how many poses have been reached */
    char reason[256];       /* why it failed */
} teach_player;

/* Plays poses first..last (last -1: to the end). */
int teach_play_begin(teach_player *p, const teach_list *l, teach_mode mode, int first, int last);
/* The line of the move to send now; TEACH_E_EMPTY when none is left. */
int teach_play_line(const teach_player *p, const teach_list *l, char *out, size_t n);
/* The move's final reply: ok 1 (done) advances, 0 fails with reason. */
void teach_play_result(teach_player *p, int ok, const char *reason);
void teach_play_stop(teach_player *p);
double teach_play_progress(const teach_player *p);
const char *teach_play_state_name(teach_play_state s);  /* "idle", "running", ... */

#ifdef __cplusplus
}
#endif

#endif
