/*
 * fuzz_navreg.c - libFuzzer harness for the registration file's parser
 * (firmware/nav/nav_registration.c: nav_registration_parse, the libinih
 * ini_parse_string path; nav_registration_load_file reads a file into the
 * same parser). Built with clang, ASan and UBSan (mk/nav.mk joins it to
 * fuzz.mk's fuzz-test); seeds in tests/fuzz/navreg/corpus.
 *
 * The input is the text of a registration file (up to the first NUL).
 * Besides not crashing:
 *   - a refused file is reported as "fuzz.ini..." with a status of the
 *     header's, and leaves the output exactly as it was;
 *   - an accepted one registers something (has_robot or has_patient), and
 *     every transform it holds is a rotation (orthonormal to 1e-12, det +1)
 *     with a finite translation of at most 10 m per axis; the quality
 *     figures are NaN (not given) or >= 0;
 *   - parsing is deterministic (twice: the same bytes).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "nav/nav_registration.h"

#define CHECK(x)                                                                \
    do {                                                                        \
        if (!(x)) {                                                             \
            fprintf(stderr, "fuzz_navreg: %s:%d: check failed: %s\n", __FILE__, \
                    __LINE__, #x);                                              \
            abort();                                                            \
        }                                                                       \
    } while (0)

#define MAX_TEXT NAV_REG_FILE_MAX

static char text[MAX_TEXT + 1];

static void check_pose(const kin_pose *T)
{
    for (int i = 0; i < 3; i++) {
        CHECK(isfinite(T->p.v[i]) && fabs(T->p.v[i]) <= NAV_REG_MAX_TRANSLATION);
        for (int j = 0; j < 3; j++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++)
                s += T->R.m[k][i] * T->R.m[k][j];
            CHECK(fabs(s - (i == j ? 1.0 : 0.0)) < 1e-12);
        }
    }
    const double (*R)[3] = T->R.m;
    double det = R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) -
                 R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0]) +
                 R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]);
    CHECK(fabs(det - 1.0) < 1e-12);
}

static int nan_or_nonneg(double v)
{
    return isnan(v) || (isfinite(v) && v >= 0.0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > MAX_TEXT)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    nav_registration r, r2, before;
    memset(&before, 0xA5, sizeof before);
    r = before;
    char err[300];
    err[0] = '\0';
    int rc = nav_registration_parse(text, "fuzz.ini", &r, err, sizeof err);
    if (rc != NAV_REG_OK) {
        CHECK(rc == NAV_REG_EINVAL || rc == NAV_REG_EPARSE);
        CHECK(strncmp(err, "fuzz.ini", 8) == 0 && strlen(err) > 9);
        CHECK(memcmp(&r, &before, sizeof r) == 0);
        return 0;
    }
    CHECK(r.has_robot == 0 || r.has_robot == 1);
    CHECK(r.has_patient == 0 || r.has_patient == 1);
    CHECK(r.has_robot || r.has_patient);
    check_pose(&r.base_T_cam);
    check_pose(&r.flange_T_marker);
    check_pose(&r.marker_T_image);
    CHECK(memchr(r.robot_method, '\0', sizeof r.robot_method) != NULL);
    CHECK(memchr(r.patient_method, '\0', sizeof r.patient_method) != NULL);
    CHECK(r.robot_poses >= 0 && r.patient_fiducials >= 0);
    CHECK(nan_or_nonneg(r.robot_residual_mm) && nan_or_nonneg(r.robot_residual_deg) &&
          nan_or_nonneg(r.patient_fre_mm));
    memset(&r2, 0x5A, sizeof r2);
    CHECK(nav_registration_parse(text, "fuzz.ini", &r2, err, sizeof err) == NAV_REG_OK);
    /* the same values (the structs' padding aside: none in these types) */
    CHECK(memcmp(&r.base_T_cam, &r2.base_T_cam, sizeof r.base_T_cam) == 0);
    CHECK(memcmp(&r.flange_T_marker, &r2.flange_T_marker, sizeof r.flange_T_marker) == 0);
    CHECK(memcmp(&r.marker_T_image, &r2.marker_T_image, sizeof r.marker_T_image) == 0);
    CHECK(r.has_robot == r2.has_robot && r.has_patient == r2.has_patient);
    return 0;
}
