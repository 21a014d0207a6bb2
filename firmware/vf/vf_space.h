/*
 * vf_space.h - virtual units, the preferred-direction matrix D and its
 * projections (thesis 5.2, (5.1)-(5.4)).
 *
 * What it is for: a virtual fixture splits the twist space R^6 into the
 * preferred directions U (where the hand may move the tool) and the
 * non-preferred ones V = U^perp. The thesis builds U from two subsets of
 * R^3, the linear units S^l = {l_1..l_p} and the angular units
 * S^alpha = {alpha_1..alpha_k}, p, k <= 3 (5.1), stacks them into the
 * block-diagonal 6 x (p + k) matrix D (5.2) and projects with
 *     P_U = Ran(D) = D (D^T D)^-1 D^T      (5.3)
 *     P_V = Ker(D) = I - P_U               (5.4).
 *
 * How: D is block diagonal, so P_U = diag(P_Ul, P_Ua) and each 3x3 block is
 * the projection onto the span of that block's units. The thesis only asks
 * the units to be linearly independent (a plane is "two non-zero linear
 * independent vectors", 5.8.4), not orthonormal, so (D^T D)^-1 is not the
 * identity. It is never formed: a modified Gram-Schmidt with one
 * re-orthogonalisation pass turns each block's units into an orthonormal
 * basis Q (span Q = span D), and P = Q Q^T is the same operator as (5.3)
 * (for full-rank D, D (D^T D)^-1 D^T is the unique orthogonal projector onto
 * Ran D). Scale invariance (Ran(kD) = Ran(D)) is then exact by construction.
 * Empty subsets ({0} in the thesis) are k = 0: P = 0 for that block.
 *
 * Units with |u| below VF_UNIT_MIN, or whose component orthogonal to the
 * previous ones is below VF_INDEP_MIN |u| (about 0.57 deg from their span),
 * are refused: a nearly dependent D makes (5.3) ill-conditioned and a
 * fixture's direction arbitrary.
 *
 * Conventions (as firmware/kin): inputs first, outputs last; no aliasing
 * unless stated; statuses KIN_OK / KIN_EINVAL; vectors in the base frame.
 * Pure: no globals, no heap, no I/O.
 */
#ifndef MODICAS_VF_SPACE_H
#define MODICAS_VF_SPACE_H

#include "kin/kin_math.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_UNIT_MIN 1e-9     /* smallest admissible |unit| */
#define VF_INDEP_MIN 1e-2    /* smallest sine between a unit and the span of the previous ones */

/* Orthonormal basis of one block's preferred directions (k columns, 0..3). */
typedef struct {
    int k;
    kin_vec3 q[3];
} vf_basis;

/* The preferred-direction space U of (5.2): linear and angular blocks. */
typedef struct {
    vf_basis lin;   /* span S^l     (rows 1-3 of D) */
    vf_basis ang;   /* span S^alpha (rows 4-6 of D) */
} vf_space;

/* Basis from n units (n = 0..3; units may be any length > VF_UNIT_MIN).
 * KIN_OK, or KIN_EINVAL (n out of range, non-finite, too short, dependent);
 * out untouched on error. */
int vf_basis_from_units(const kin_vec3 *units, int n, vf_basis *out);

/* Rank-1 basis along d; d = 0 (or |d| < VF_UNIT_MIN) gives k = 0. Cannot
 * fail (non-finite d gives k = 0). Used for the manual compensation's D_e. */
void vf_basis_from_direction(const kin_vec3 *d, vf_basis *out);

/* The whole space: k = 3 (identity) and k = 0 (empty). */
void vf_basis_full(vf_basis *out);
void vf_basis_empty(vf_basis *out);

/* P_U x (5.3) and P_V x = x - P_U x (5.4) for one block. Aliasing allowed. */
void vf_basis_project_u(const vf_basis *b, const kin_vec3 *x, kin_vec3 *out);
void vf_basis_project_v(const vf_basis *b, const kin_vec3 *x, kin_vec3 *out);

/* The 3x3 projection matrices of one block. */
void vf_basis_pu(const vf_basis *b, kin_mat3 *P);

/* D of (5.2) from p linear and k angular units. KIN_OK or KIN_EINVAL. */
int vf_space_from_units(const kin_vec3 *lin, int p, const kin_vec3 *ang, int k, vf_space *out);

/* P_U and P_V as 6x6 matrices ((5.3), (5.4)). */
void vf_space_pu(const vf_space *s, kin_mat6 *P);
void vf_space_pv(const vf_space *s, kin_mat6 *P);

/* P_U x and P_V x for a 6-vector [linear; angular]. Aliasing allowed. */
void vf_space_project_u(const vf_space *s, const kin_vec6 *x, kin_vec6 *out);
void vf_space_project_v(const vf_space *s, const kin_vec6 *x, kin_vec6 *out);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_VF_SPACE_H */
