/*
 * render_egl.h - offscreen snapshots of a MuJoCo scene to PNG files, through
 * a headless EGL context (no X server, no window): the MuJoCo plant's
 * render_png service (hal.h).
 *
 * States:
 *
 *   [idle] --render_egl_png() (first call: EGL display, context, mjvScene,
 *           mjrContext)--> [ready] --render_egl_png()--> [ready]
 *   any --render_egl_free()--> [idle]
 *
 * Nothing here is real-time: the first call creates the GL context and
 * uploads the model's meshes and textures (tens of milliseconds with Mesa's
 * software rasteriser), every call allocates the pixel buffer and writes a
 * file. The state lives in a struct owned by the caller (the plant keeps it
 * in its data block), so there are no globals here either.
 *
 * EGL: the display is Mesa's surfaceless platform (EGL_PLATFORM=surfaceless
 * is set unless the environment says otherwise; eglGetPlatformDisplayEXT
 * with EGL_PLATFORM_SURFACELESS_MESA when the client extension exists,
 * EGL_DEFAULT_DISPLAY otherwise), desktop OpenGL (eglBindAPI(EGL_OPENGL_API):
 * MuJoCo 2.2's renderer needs the compatibility profile), and no surface at
 * all (EGL_KHR_surfaceless_context): MuJoCo draws into its own offscreen
 * framebuffer object, whose size is <visual><global offwidth offheight> of
 * the model.
 */
#ifndef MODICAS_RENDER_EGL_H
#define MODICAS_RENDER_EGL_H

#include <mujoco/mujoco.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Return values (mapped to hal_status by the caller). */
enum render_egl_status {
    RENDER_EGL_OK = 0,
    RENDER_EGL_EINVAL = -1,     /* bad size or path, or no such camera */
    RENDER_EGL_EGL = -2,        /* EGL or GL could not be brought up */
    RENDER_EGL_EIO = -3         /* the PNG could not be written */
};

typedef struct render_egl {
    int ready;                  /* 1 once the context and scene exist */
    void *display;              /* EGLDisplay */
    void *context;              /* EGLContext */
    mjvScene scn;
    mjvOption opt;
    mjvCamera cam;
    mjrContext con;
    char error[160];            /* what failed last, for the caller's message */
} render_egl;

/* Zeroes r (state idle). */
void render_egl_init(render_egl *r);

/* Renders the scene of (m, d) as seen from the model camera named camera
 * (NULL or not found: MuJoCo's default free camera) into a w x h RGB PNG at
 * path. d must hold current kinematics (mj_kinematics + mj_camlight, or a
 * forward pass). 1 <= w <= offwidth, 1 <= h <= offheight.
 * RENDER_EGL_OK, RENDER_EGL_EINVAL, RENDER_EGL_EGL, RENDER_EGL_EIO. */
int render_egl_png(render_egl *r, const mjModel *m, mjData *d, const char *camera,
                   const char *path, int w, int h);

/* Releases the scene, the GL context and the EGL display. Safe on an idle
 * or zeroed struct, and twice. */
void render_egl_free(render_egl *r);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_RENDER_EGL_H */
