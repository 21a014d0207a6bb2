/*
 * render_egl.c - offscreen MuJoCo snapshots through headless EGL.
 * See render_egl.h for the contract and the state diagram.
 */
#include "render_egl.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Enough for the model's meshes and decorations; MuJoCo drops geoms beyond
 * it (and says so in the scene), it does not fail. */
#define RENDER_MAXGEOM 2000

static void set_error(render_egl *r, const char *what, EGLint code)
{
    snprintf(r->error, sizeof r->error, "%s failed (EGL error 0x%04x)", what, (unsigned)code);
}

/* Whole-word search in a space-separated extension list. */
static int has_extension(const char *list, const char *name)
{
    size_t n = strlen(name);
    for (const char *p = list; p && *p;) {
        const char *end = strchr(p, ' ');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len == n && strncmp(p, name, n) == 0)
            return 1;
        p = end ? end + 1 : NULL;
    }
    return 0;
}

/* Mesa's surfaceless platform needs neither X nor a DRM device (it falls
 * back to the software rasteriser), which is what a build machine has.
 * EGL_PLATFORM is only a default for eglGetDisplay(); the explicit platform
 * display is preferred because it cannot be overridden by accident. */
static EGLDisplay open_display(void)
{
    if (!getenv("EGL_PLATFORM"))
        setenv("EGL_PLATFORM", "surfaceless", 0);
    const char *ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (ext && has_extension(ext, "EGL_EXT_platform_base") &&
        has_extension(ext, "EGL_MESA_platform_surfaceless")) {
        PFNEGLGETPLATFORMDISPLAYEXTPROC get =
            (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
        if (get) {
            EGLDisplay dpy = get(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
            if (dpy != EGL_NO_DISPLAY)
                return dpy;
        }
    }
    return eglGetDisplay(EGL_DEFAULT_DISPLAY);
}

/* A config that can render desktop GL; the surface type is asked for as
 * pbuffer first and then not at all, because surfaceless displays differ in
 * which surface bits their configs carry and we never create a surface. */
static int choose_config(EGLDisplay dpy, EGLConfig *cfg)
{
    static const EGLint surface_types[2] = {EGL_PBUFFER_BIT, 0};
    for (int i = 0; i < 2; i++) {
        const EGLint attr[] = {EGL_SURFACE_TYPE, surface_types[i],
                               EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                               EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8,
                               EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
        EGLint n = 0;
        if (eglChooseConfig(dpy, attr, cfg, 1, &n) && n == 1)
            return 1;
    }
    return 0;
}

static int start_egl(render_egl *r)
{
    EGLDisplay dpy = open_display();
    if (dpy == EGL_NO_DISPLAY) {
        set_error(r, "eglGetDisplay", eglGetError());
        return RENDER_EGL_EGL;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy, &major, &minor)) {
        set_error(r, "eglInitialize", eglGetError());
        return RENDER_EGL_EGL;
    }
    r->display = dpy;
    const char *ext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!ext || !has_extension(ext, "EGL_KHR_surfaceless_context")) {
        snprintf(r->error, sizeof r->error, "EGL %d.%d lacks EGL_KHR_surfaceless_context", major,
                 minor);
        return RENDER_EGL_EGL;
    }
    EGLConfig cfg;
    if (!choose_config(dpy, &cfg)) {
        set_error(r, "eglChooseConfig (RGBA8, depth 24, OpenGL)", eglGetError());
        return RENDER_EGL_EGL;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        set_error(r, "eglBindAPI(EGL_OPENGL_API)", eglGetError());
        return RENDER_EGL_EGL;
    }
    /* No attributes: Mesa then gives a compatibility-profile context, which
     * MuJoCo 2.2's fixed-function renderer needs. */
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, NULL);
    if (ctx == EGL_NO_CONTEXT) {
        set_error(r, "eglCreateContext", eglGetError());
        return RENDER_EGL_EGL;
    }
    r->context = ctx;
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        set_error(r, "eglMakeCurrent (surfaceless)", eglGetError());
        return RENDER_EGL_EGL;
    }
    return RENDER_EGL_OK;
}

static int start(render_egl *r, const mjModel *m)
{
    int rc = start_egl(r);
    if (rc != RENDER_EGL_OK) {
        render_egl_free(r);
        return rc;
    }
    mjv_defaultScene(&r->scn);
    mjv_defaultOption(&r->opt);
    mjv_defaultCamera(&r->cam);
    mjr_defaultContext(&r->con);
    mjv_makeScene(m, &r->scn, RENDER_MAXGEOM);
    mjr_makeContext(m, &r->con, mjFONTSCALE_150);
    /* mjr_makeContext falls back to the window buffer when it could not
     * create the offscreen one; with no window that would render nothing. */
    mjr_setBuffer(mjFB_OFFSCREEN, &r->con);
    if (r->con.currentBuffer != mjFB_OFFSCREEN) {
        snprintf(r->error, sizeof r->error, "MuJoCo could not create its offscreen buffer");
        r->ready = 1; /* so that free() releases the scene and the context */
        render_egl_free(r);
        return RENDER_EGL_EGL;
    }
    r->ready = 1;
    return RENDER_EGL_OK;
}

static void set_camera(render_egl *r, const mjModel *m, const char *camera)
{
    int id = camera ? mj_name2id(m, mjOBJ_CAMERA, camera) : -1;
    if (id >= 0) {
        r->cam.type = mjCAMERA_FIXED;
        r->cam.fixedcamid = id;
    } else {
        mjv_defaultFreeCamera(m, &r->cam);
    }
}

/* OpenGL's rows run bottom-up; libpng's simplified API takes a negative row
 * stride for exactly that (it then starts at the last row in memory), so the
 * flip costs no second buffer. */
static int write_png(const char *path, const unsigned char *rgb, int w, int h)
{
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = (png_uint_32)w;
    img.height = (png_uint_32)h;
    img.format = PNG_FORMAT_RGB;
    png_int_32 stride = -(png_int_32)(3 * w);
    if (!png_image_write_to_file(&img, path, 0, rgb, stride, NULL)) {
        png_image_free(&img);
        return RENDER_EGL_EIO;
    }
    return RENDER_EGL_OK;
}

void render_egl_init(render_egl *r)
{
    memset(r, 0, sizeof *r);
}

int render_egl_png(render_egl *r, const mjModel *m, mjData *d, const char *camera,
                   const char *path, int w, int h)
{
    if (!path || !*path || w < 1 || h < 1 || w > m->vis.global.offwidth ||
        h > m->vis.global.offheight) {
        snprintf(r->error, sizeof r->error, "size %d x %d outside 1 x 1 .. %d x %d, or no path",
                 w, h, m->vis.global.offwidth, m->vis.global.offheight);
        return RENDER_EGL_EINVAL;
    }
    if (!r->ready) {
        int rc = start(r, m);
        if (rc != RENDER_EGL_OK)
            return rc;
    } else if (!eglMakeCurrent(r->display, EGL_NO_SURFACE, EGL_NO_SURFACE, r->context)) {
        set_error(r, "eglMakeCurrent (surfaceless)", eglGetError());
        return RENDER_EGL_EGL;
    }
    set_camera(r, m, camera);

    unsigned char *rgb = malloc((size_t)3 * (size_t)w * (size_t)h);
    if (!rgb) {
        snprintf(r->error, sizeof r->error, "out of memory for %d x %d pixels", w, h);
        return RENDER_EGL_EIO;
    }
    mjrRect vp = {0, 0, w, h};
    mjv_updateScene(m, d, &r->opt, NULL, &r->cam, mjCAT_ALL, &r->scn);
    mjr_setBuffer(mjFB_OFFSCREEN, &r->con);
    mjr_render(vp, &r->scn, &r->con);
    mjr_readPixels(rgb, NULL, vp, &r->con);
    int rc = write_png(path, rgb, w, h);
    if (rc != RENDER_EGL_OK)
        snprintf(r->error, sizeof r->error, "cannot write PNG %.100s", path);
    free(rgb);
    return rc;
}

void render_egl_free(render_egl *r)
{
    if (r->ready && r->context) {
        /* mjr_freeContext deletes GL objects: the context must be current. */
        eglMakeCurrent(r->display, EGL_NO_SURFACE, EGL_NO_SURFACE, r->context);
        mjr_freeContext(&r->con);
        mjv_freeScene(&r->scn);
    }
    /* The display is not terminated. An EGL display is one per process and
     * platform, shared with any other user of EGL in the process, and
     * eglTerminate is not reference-counted: it would pull the display from
     * under them. It also unloads Mesa's driver, and every unload/reload of
     * llvmpipe's LLVM leaks 112 bytes (LeakSanitizer reports them against an
     * unmapped module, so they cannot even be suppressed). The next
     * eglInitialize of the same display is then a no-op; the display ends
     * with the process. */
    if (r->display) {
        eglMakeCurrent(r->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (r->context)
            eglDestroyContext(r->display, r->context);
        eglReleaseThread();
    }
    char keep[sizeof r->error];
    memcpy(keep, r->error, sizeof keep);
    render_egl_init(r);
    memcpy(r->error, keep, sizeof keep);
}
