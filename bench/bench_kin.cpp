/*
 * bench_kin.cpp - how long the kinematics of one control cycle takes:
 * firmware/kin against the same computations written with Eigen and with
 * Orocos KDL, on the same pre-generated poses, in one run.
 *
 *   build/bin/bench_kin --out build/bench/kin.json [--calls N] [--seed S]
 *
 * This is a benchmark, not a test: a missed target is reported (MISS) and the
 * program still exits 0. It exits 1 only if the comparison would be
 * meaningless (the KDL chain or the Eigen code does not compute what the
 * firmware computes, checked once at start) or the output cannot be written,
 * and 2 on a bad command line.
 *
 * Cases (each one call on one pose, twist of the flange in the base frame):
 *   fk            pose of the flange
 *   fk_jac        pose + 6x6 geometric Jacobian, rows [v; w]
 *   dls_step      pose + J + damped least squares (6.28)/(6.34)
 *                 firmware: pa10_fk_compute + pa10_ik_dls (Cholesky)
 *                 Eigen:    JacobiSVD, V S* U^T x with S* = s / (s^2 + lambda)
 *                 KDL:      ChainFkSolverPos_recursive + ChainIkSolverVel_wdls
 *   adjoint_step  pose + J + adjoint solution with the restriction (6.52)
 *                 firmware: pa10_fk_compute + pa10_ik_adjoint (closed form)
 *                 Eigen:    FullPivLU, adj(J) = det(J) J^-1, then (6.52)
 *                 KDL:      has no adjoint solver; the target compares the
 *                           firmware's adjoint step with KDL's wdls step.
 *
 * Timing: clock_gettime(CLOCK_MONOTONIC) around groups of kGroup consecutive
 * calls (on consecutive poses); the time per call of a group is its time
 * divided by kGroup, and median and p99 are taken over the groups. A group
 * rather than a single call because one clock read costs about as much as the
 * shortest case; the cost is that the p99 is that of a group mean, and that
 * consecutive independent calls may overlap in the CPU (throughput, not
 * isolated latency). The cases run interleaved in rounds (see run_all). The
 * timer overhead is measured and reported, not
 * subtracted. Results are kept alive through do_not_optimize(), an empty asm
 * that takes the address of the result and clobbers memory.
 */
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/config.h>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <nlohmann/json.hpp>

#include <sched.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "kin/kin_ik.h"
#include "kin/pa10_kin.h"

namespace {

using json = nlohmann::ordered_json;
using Mat4 = Eigen::Matrix4d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr int kGroup = 8;              /* calls per pair of clock reads */
constexpr size_t kMinCalls = 100000;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kTargetAdjointNs = 1000.0;   /* adjoint step, median */
constexpr double kTargetVsKdl = 5.0;          /* KDL wdls step / adjoint step */

/* Joint limits of pa10-6c.md [deg]; random poses are uniform inside. */
constexpr double kLimitDeg[PA10_NJ] = {177, 91, 137, 255, 165, 255};

template <class T>
inline void do_not_optimize(const T &v)
{
    asm volatile("" : : "g"(&v) : "memory");
}

struct BenchError {
    std::string message;
};

/* ---- the poses and twists, shared by all three implementations --------- */

struct Workload {
    std::vector<std::array<double, PA10_NJ>> q;   /* [rad] */
    std::vector<kin_vec6> x;                      /* flange twist [m/s; rad/s] */
    std::vector<KDL::JntArray> q_kdl;             /* the same q, for KDL */
    std::vector<KDL::Twist> x_kdl;                /* the same x, for KDL */
    std::vector<Vec6> x_eig;                      /* the same x, for Eigen */
};

Workload make_workload(size_t n, uint64_t seed)
{
    Workload w;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    w.q.resize(n);
    w.x.resize(n);
    w.q_kdl.assign(n, KDL::JntArray(PA10_NJ));
    w.x_kdl.resize(n);
    w.x_eig.resize(n);
    for (size_t i = 0; i < n; i++) {
        for (int j = 0; j < PA10_NJ; j++) {
            w.q[i][j] = u(rng) * kLimitDeg[j] * kDeg;
            w.q_kdl[i](j) = w.q[i][j];
        }
        /* hand-guiding speeds: up to 0.1 m/s and 0.5 rad/s per axis */
        for (int j = 0; j < 3; j++) {
            w.x[i].v[j] = 0.1 * u(rng);
            w.x[i].v[j + 3] = 0.5 * u(rng);
        }
        for (int j = 0; j < 6; j++)
            w.x_eig[i](j) = w.x[i].v[j];
        w.x_kdl[i] = KDL::Twist(KDL::Vector(w.x[i].v[0], w.x[i].v[1], w.x[i].v[2]),
                                KDL::Vector(w.x[i].v[3], w.x[i].v[4], w.x[i].v[5]));
    }
    return w;
}

/* ---- KDL: the PA10-6C as a chain ------------------------------------------
 * pa10_kin.h: S1 about Z0 at the base origin, shoulder l1 up; S2 and E1 about
 * -X of the preceding frame with l2 and l3 along the new Z; W1 about Z, W2
 * about -X, W3 about Z at the wrist centre; flange l6 along Z6. A segment's
 * tip frame follows its joint's rotation, so each link length is the tip of
 * the segment whose joint precedes it. -X is RotX with scale -1 (KDL's fast
 * path; the Jacobian solver honours the scale). */
KDL::Chain make_kdl_chain(const pa10_kin_params &kp)
{
    using KDL::Frame;
    using KDL::Joint;
    using KDL::Segment;
    using KDL::Vector;
    KDL::Chain ch;
    ch.addSegment(Segment("S1", Joint("S1", Joint::RotZ), Frame(Vector(0, 0, kp.l1))));
    ch.addSegment(Segment("S2", Joint("S2", Joint::RotX, -1.0), Frame(Vector(0, 0, kp.l2))));
    ch.addSegment(Segment("E1", Joint("E1", Joint::RotX, -1.0), Frame(Vector(0, 0, kp.l3))));
    ch.addSegment(Segment("W1", Joint("W1", Joint::RotZ), Frame::Identity()));
    ch.addSegment(Segment("W2", Joint("W2", Joint::RotX, -1.0), Frame::Identity()));
    ch.addSegment(Segment("W3", Joint("W3", Joint::RotZ), Frame(Vector(0, 0, kp.l6))));
    return ch;
}

/* ---- Eigen: the same transforms as 4x4 products ----------------------------- */

struct EigenArm {
    double link[PA10_NJ];   /* tip offset along the segment's Z after joint i [m] */
    bool about_z[PA10_NJ];  /* joint axis Z (else -X) */

    explicit EigenArm(const pa10_kin_params &kp)
        : link{kp.l1, kp.l2, kp.l3, 0.0, 0.0, kp.l6},
          about_z{true, false, false, true, false, true}
    {
    }

    /* Segment i: rotation by q about its axis, then the link along the new Z. */
    Mat4 segment(int i, double q) const
    {
        const double s = std::sin(q), c = std::cos(q), l = link[i];
        Mat4 A;
        if (about_z[i])
            A << c, -s, 0, 0,
                 s,  c, 0, 0,
                 0,  0, 1, l,
                 0,  0, 0, 1;
        else /* R(-X, q) = Rx(-q) */
            A << 1, 0, 0, 0,
                 0, c, s, s * l,
                 0, -s, c, c * l,
                 0, 0, 0, 1;
        return A;
    }

    Mat4 fk(const double *q) const
    {
        Mat4 T = segment(0, q[0]);
        for (int i = 1; i < PA10_NJ; i++)
            T = T * segment(i, q[i]);
        return T;
    }

    /* Pose and geometric Jacobian of the flange, rows [v; w], base frame. */
    void fk_jac(const double *q, Mat4 *T_out, Mat6 *J) const
    {
        Eigen::Matrix<double, 3, PA10_NJ> z, o;
        Mat4 T = Mat4::Identity();
        for (int i = 0; i < PA10_NJ; i++) {
            z.col(i) = about_z[i] ? Eigen::Vector3d(T.block<3, 1>(0, 2))
                                  : Eigen::Vector3d(-T.block<3, 1>(0, 0));
            o.col(i) = T.block<3, 1>(0, 3);
            T = T * segment(i, q[i]);
        }
        const Eigen::Vector3d p = T.block<3, 1>(0, 3);
        for (int i = 0; i < PA10_NJ; i++) {
            J->block<3, 1>(0, i) = z.col(i).cross(p - o.col(i));
            J->block<3, 1>(3, i) = z.col(i);
        }
        *T_out = T;
    }
};

/* (6.34) with w = |det J| = product of the singular values */
double dls_lambda(const kin_dls_params &dp, double w)
{
    if (w >= dp.w_t)
        return 0.0;
    const double r = 1.0 - w / dp.w_t;
    return dp.lambda0 * r * r;
}

/* DLS by SVD (6.31)-(6.32): qdot = V S* U^T x. */
Vec6 eigen_dls(const Mat6 &J, const Vec6 &x, const kin_dls_params &dp, double *lambda_out)
{
    Eigen::JacobiSVD<Mat6> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Vec6 s = svd.singularValues();
    const double lambda = dls_lambda(dp, s.prod());
    Vec6 sstar;
    for (int i = 0; i < 6; i++)
        sstar(i) = s(i) > 0.0 ? s(i) / (s(i) * s(i) + lambda) : 0.0;
    if (lambda_out)
        *lambda_out = lambda;
    return svd.matrixV() * sstar.asDiagonal() * (svd.matrixU().transpose() * x);
}

/* Adjoint solution (6.40) with b from (6.52), adj(J) from an LU inverse:
 * what a general-purpose library offers (it fails at det J = 0, where the
 * firmware's closed form does not). */
Vec6 eigen_adjoint(const Mat6 &J, const Vec6 &x, const kin_adjoint_params &ap)
{
    const double v = x.norm();
    if (v == 0.0)
        return Vec6::Zero();
    Eigen::FullPivLU<Mat6> lu(J);
    const double det = lu.determinant();
    const Mat6 adj = det * lu.inverse();
    const Vec6 n = adj * (x / v);
    const double n_norm = n.norm(), k_lim = ap.qdot_max / ap.v_max;
    const double b = (n_norm <= k_lim * std::fabs(det)) ? v / std::fabs(det) : k_lim * v / n_norm;
    return (det < 0.0 ? -b : b) * n;
}

/* ---- verification: the comparison is only worth something if all three
 * compute the same thing. ------------------------------------------------ */

double max_abs_diff_pose(const kin_pose &a, const Mat4 &T)
{
    double m = 0.0;
    for (int i = 0; i < 3; i++) {
        m = std::max(m, std::fabs(a.p.v[i] - T(i, 3)));
        for (int j = 0; j < 3; j++)
            m = std::max(m, std::fabs(a.R.m[i][j] - T(i, j)));
    }
    return m;
}

Mat4 kdl_to_mat4(const KDL::Frame &f)
{
    Mat4 T = Mat4::Identity();
    for (int i = 0; i < 3; i++) {
        T(i, 3) = f.p(i);
        for (int j = 0; j < 3; j++)
            T(i, j) = f.M(i, j);
    }
    return T;
}

Mat6 kin_to_mat6(const kin_mat6 &J)
{
    Mat6 M;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++)
            M(i, j) = J.m[i][j];
    return M;
}

Vec6 kin_to_vec6(const kin_vec6 &v)
{
    Vec6 r;
    for (int i = 0; i < 6; i++)
        r(i) = v.v[i];
    return r;
}

std::string pose_str(const double *q)
{
    std::string s = "q [deg] = (";
    for (int i = 0; i < PA10_NJ; i++)
        s += (i ? ", " : "") + std::to_string(q[i] / kDeg);
    return s + ")";
}

struct Solvers {
    pa10_kin_params kp;
    kin_dls_params dp;
    kin_adjoint_params ap;
    KDL::Chain chain;
    EigenArm arm;
    KDL::ChainFkSolverPos_recursive fk_kdl;
    KDL::ChainJntToJacSolver jac_kdl;
    KDL::ChainIkSolverVel_wdls wdls_kdl;

    explicit Solvers(const pa10_kin_params &p)
        : kp(p), chain(make_kdl_chain(p)), arm(p), fk_kdl(chain), jac_kdl(chain),
          wdls_kdl(chain)
    {
        kin_dls_params_default(&dp);
        kin_adjoint_params_default(&ap);
        /* KDL damps with lambda^2, and only while the smallest singular
         * value is below eps (default 1e-5): same cost as undamped, so the
         * setting only matters for the numbers, not the timing. */
        wdls_kdl.setLambda(std::sqrt(dp.lambda0));
    }
};

/* Checks at fixed and random poses; throws BenchError naming the first pose
 * that disagrees. Returns the worst differences for the report. */
json verify(Solvers &sv, const Workload &w)
{
    constexpr double kTolPose = 1e-9;   /* [m], and unitless for R */
    constexpr double kTolJac = 1e-9;
    constexpr double kTolRel = 1e-8;    /* solutions at well-conditioned poses */

    std::vector<std::array<double, PA10_NJ>> poses = {
        {0, 0, 0, 0, 0, 0},           {0, 15, 100, 0, -25, 0},  {0, 10, 80, 0, 0, 0},
        {0, 11, 81, 0, -2, 0},        {0, 30, 90, 0, 60, 0},    {-90, 14.986, 100.124, 0, -25.11, 0},
        {35, -60, 120, 200, -150, 90}};
    for (auto &p : poses)
        for (double &a : p)
            a *= kDeg;
    const size_t n_random = std::min<size_t>(2000, w.q.size());
    for (size_t i = 0; i < n_random; i++)
        poses.push_back(w.q[i]);

    double worst_fk_kdl = 0, worst_fk_eig = 0, worst_jac_kdl = 0, worst_jac_eig = 0;
    double worst_dls_eig = 0, worst_dls_kdl = 0, worst_adj_eig = 0;
    int n_dls_checked = 0, n_damped_checked = 0, n_adj_checked = 0;
    KDL::JntArray qk(PA10_NJ), qd_kdl(PA10_NJ);
    KDL::Frame f;
    KDL::Jacobian jk(PA10_NJ);

    for (size_t k = 0; k < poses.size(); k++) {
        const double *q = poses[k].data();
        pa10_fk fk;
        if (pa10_fk_compute(&sv.kp, q, &fk) != KIN_OK)
            throw BenchError{"pa10_fk_compute failed at " + pose_str(q)};
        for (int j = 0; j < PA10_NJ; j++)
            qk(j) = q[j];

        /* FK */
        sv.fk_kdl.JntToCart(qk, f);
        const double d_kdl = max_abs_diff_pose(fk.base_T_ee, kdl_to_mat4(f));
        Mat4 Te;
        Mat6 Je;
        sv.arm.fk_jac(q, &Te, &Je);
        const double d_eig = std::max(max_abs_diff_pose(fk.base_T_ee, Te),
                                      max_abs_diff_pose(fk.base_T_ee, sv.arm.fk(q)));
        if (!(d_kdl <= kTolPose))
            throw BenchError{"KDL chain FK differs from pa10_fk_compute by " +
                             std::to_string(d_kdl) + " at " + pose_str(q)};
        if (!(d_eig <= kTolPose))
            throw BenchError{"Eigen FK differs from pa10_fk_compute by " +
                             std::to_string(d_eig) + " at " + pose_str(q)};
        worst_fk_kdl = std::max(worst_fk_kdl, d_kdl);
        worst_fk_eig = std::max(worst_fk_eig, d_eig);

        /* Jacobian */
        kin_mat6 Jf;
        pa10_jacobian(&fk, PA10_POINT_FLANGE, &Jf);
        const Mat6 J = kin_to_mat6(Jf);
        sv.jac_kdl.JntToJac(qk, jk);
        const double dj_kdl = (jk.data - J).cwiseAbs().maxCoeff();
        const double dj_eig = (Je - J).cwiseAbs().maxCoeff();
        if (!(dj_kdl <= kTolJac) || !(dj_eig <= kTolJac))
            throw BenchError{"Jacobian differs from pa10_jacobian (KDL " + std::to_string(dj_kdl) +
                             ", Eigen " + std::to_string(dj_eig) + ") at " + pose_str(q)};
        worst_jac_kdl = std::max(worst_jac_kdl, dj_kdl);
        worst_jac_eig = std::max(worst_jac_eig, dj_eig);

        /* The solutions, only where J is well conditioned (or damped): there
         * the answer is unique to rounding and any difference is a bug. */
        Eigen::JacobiSVD<Mat6> svd(J);
        const Vec6 s = svd.singularValues();
        const double cond = s(0) / s(5);
        const double w_manip = std::fabs(pa10_det_jacobian(&sv.kp, &fk));
        const bool damped = w_manip < sv.dp.w_t;
        if (!(cond < 1e3) && !damped)
            continue;
        const kin_vec6 &xk = w.x[k % w.x.size()];
        const Vec6 x = kin_to_vec6(xk);

        kin_vec6 qd_f;
        double lambda_f = 0.0;
        if (pa10_ik_dls(&sv.kp, &fk, PA10_POINT_FLANGE, &sv.dp, &xk, &qd_f, &lambda_f) == KIN_OK) {
            double lambda_e = 0.0;
            const Vec6 qd_e = eigen_dls(J, x, sv.dp, &lambda_e);
            const Vec6 qf = kin_to_vec6(qd_f);
            const double rel = (qd_e - qf).norm() / std::max(qf.norm(), 1e-300);
            if (!(rel <= kTolRel) || std::fabs(lambda_e - lambda_f) > 1e-12 * sv.dp.lambda0)
                throw BenchError{"Eigen DLS differs from pa10_ik_dls (relative " + std::to_string(rel) +
                                 ", lambda " + std::to_string(lambda_e) + " vs " +
                                 std::to_string(lambda_f) + ") at " + pose_str(q)};
            worst_dls_eig = std::max(worst_dls_eig, rel);
            n_dls_checked++;
            n_damped_checked += lambda_f > 0.0;
            /* KDL's wdls is undamped while its smallest singular value is
             * above eps: it must then give J^-1 x like the firmware. */
            if (lambda_f == 0.0 && cond < 1e3) {
                sv.wdls_kdl.CartToJnt(qk, w.x_kdl[k % w.x.size()], qd_kdl);
                const double rk = (qd_kdl.data - qf).norm() / std::max(qf.norm(), 1e-300);
                if (!(rk <= kTolRel))
                    throw BenchError{"KDL wdls differs from pa10_ik_dls (relative " +
                                     std::to_string(rk) + ") at " + pose_str(q)};
                worst_dls_kdl = std::max(worst_dls_kdl, rk);
            }
        }
        if (cond < 1e3) {
            kin_vec6 qa;
            kin_adjoint_info info;
            if (pa10_ik_adjoint(&sv.kp, &fk, PA10_POINT_FLANGE, &sv.ap, &xk, &qa, &info) != KIN_OK)
                throw BenchError{"pa10_ik_adjoint failed at " + pose_str(q)};
            const Vec6 qa_e = eigen_adjoint(J, x, sv.ap);
            const Vec6 qf = kin_to_vec6(qa);
            const double rel = (qa_e - qf).norm() / std::max(qf.norm(), 1e-300);
            if (!(rel <= kTolRel))
                throw BenchError{"Eigen adjoint differs from pa10_ik_adjoint (relative " +
                                 std::to_string(rel) + ", case " + std::to_string(info.kind) +
                                 ") at " + pose_str(q)};
            worst_adj_eig = std::max(worst_adj_eig, rel);
            n_adj_checked++;
        }
    }
    if (n_dls_checked < 100 || n_damped_checked < 1 || n_adj_checked < 100)
        throw BenchError{"too few poses for the solution checks (dls " + std::to_string(n_dls_checked) +
                         ", damped " + std::to_string(n_damped_checked) + ", adjoint " +
                         std::to_string(n_adj_checked) + ")"};

    json v;
    v["poses"] = poses.size();
    v["fk_max_abs_diff_kdl"] = worst_fk_kdl;
    v["fk_max_abs_diff_eigen"] = worst_fk_eig;
    v["jacobian_max_abs_diff_kdl"] = worst_jac_kdl;
    v["jacobian_max_abs_diff_eigen"] = worst_jac_eig;
    v["dls_poses_checked"] = n_dls_checked;
    v["dls_damped_poses_checked"] = n_damped_checked;
    v["dls_max_rel_diff_eigen"] = worst_dls_eig;
    v["dls_max_rel_diff_kdl_wdls_undamped"] = worst_dls_kdl;
    v["adjoint_poses_checked"] = n_adj_checked;
    v["adjoint_max_rel_diff_eigen"] = worst_adj_eig;
    v["tolerances"] = {{"pose", kTolPose}, {"jacobian", kTolJac}, {"solution_rel", kTolRel},
                       {"solutions_checked_where", "cond(J) < 1e3, or DLS damped (w < w_t)"}};
    return v;
}

/* ---- timing ------------------------------------------------------------------ */

struct Stats {
    double median_ns = 0, p99_ns = 0;
    size_t calls = 0;
};

inline double now_ns()
{
    timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) * 1e9 + static_cast<double>(t.tv_nsec);
}

/* Quantile by nearest rank on a sorted copy. */
double quantile(std::vector<double> v, double p)
{
    std::sort(v.begin(), v.end());
    size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size())));
    k = std::min(std::max<size_t>(k, 1), v.size());
    return v[k - 1];
}

/* Per-call samples of one case, appended round after round. */
struct Samples {
    std::vector<double> per_call;   /* [ns], one per group */

    template <class F>
    void measure(size_t begin, size_t end, F &&call)
    {
        for (size_t g = begin; g + kGroup <= end; g += kGroup) {
            const double t0 = now_ns();
            for (int k = 0; k < kGroup; k++)
                call(g + static_cast<size_t>(k));
            asm volatile("" ::: "memory");
            const double t1 = now_ns();
            per_call.push_back((t1 - t0) / kGroup);
        }
    }

    Stats stats() const
    {
        Stats s;
        s.median_ns = quantile(per_call, 0.5);
        s.p99_ns = quantile(per_call, 0.99);
        s.calls = per_call.size() * kGroup;
        return s;
    }
};

double timer_overhead_ns()
{
    std::vector<double> d(20000);
    for (double &x : d) {
        const double t0 = now_ns();
        asm volatile("" ::: "memory");
        x = now_ns() - t0;
    }
    return quantile(d, 0.5);
}

json to_json(const Stats &s)
{
    return {{"median_ns", s.median_ns}, {"p99_ns", s.p99_ns}, {"calls", s.calls}};
}

/* ---- machine ------------------------------------------------------------------ */

std::string cpu_model()
{
    std::ifstream f("/proc/cpuinfo");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) {
            const size_t c = line.find(':');
            if (c != std::string::npos)
                return line.substr(line.find_first_not_of(" \t", c + 1));
        }
    return "unknown";
}

std::string utc_now()
{
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

/* Pins the process to CPU 0 so that a migration does not land in a sample.
 * Returns the CPU or -1 when not allowed (e.g. a restricted container). */
int pin_cpu0()
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(0, &set);
    return sched_setaffinity(0, sizeof set, &set) == 0 ? 0 : -1;
}

/* ---- the run ------------------------------------------------------------------ */

const char *const kCases[] = {"fk", "fk_jac", "dls_step", "adjoint_step"};

struct Results {
    Stats modicas[4], eigen[4], kdl[3];
};

/*
 * All cases run in kRounds interleaved rounds, each round over the next slice
 * of the poses, so that a slow stretch of the machine (frequency change, a
 * neighbour on the host) is shared by all cases instead of landing on one.
 * Every case sees every pose exactly once in the measurement, after a warm-up
 * pass of kWarmup calls per case.
 */
constexpr int kRounds = 10;
constexpr size_t kWarmup = 20000;

Results run_all(Solvers &sv, const Workload &w)
{
    const size_t n = w.q.size();
    const pa10_kin_params *kp = &sv.kp;
    const EigenArm &arm = sv.arm;
    KDL::Frame f;
    KDL::Jacobian jk(PA10_NJ);
    KDL::JntArray qd_kdl(PA10_NJ);

    /* firmware/kin */
    auto mod_fk = [&](size_t i) {
        pa10_fk fk;
        pa10_fk_compute(kp, w.q[i].data(), &fk);
        do_not_optimize(fk);
    };
    auto mod_fk_jac = [&](size_t i) {
        pa10_fk fk;
        kin_mat6 J;
        pa10_fk_compute(kp, w.q[i].data(), &fk);
        pa10_jacobian(&fk, PA10_POINT_FLANGE, &J);
        do_not_optimize(J);
    };
    auto mod_dls = [&](size_t i) {
        pa10_fk fk;
        kin_vec6 qd;
        double lambda;
        pa10_fk_compute(kp, w.q[i].data(), &fk);
        pa10_ik_dls(kp, &fk, PA10_POINT_FLANGE, &sv.dp, &w.x[i], &qd, &lambda);
        do_not_optimize(qd);
    };
    auto mod_adj = [&](size_t i) {
        pa10_fk fk;
        kin_vec6 qd;
        kin_adjoint_info info;
        pa10_fk_compute(kp, w.q[i].data(), &fk);
        pa10_ik_adjoint(kp, &fk, PA10_POINT_FLANGE, &sv.ap, &w.x[i], &qd, &info);
        do_not_optimize(qd);
    };
    /* Eigen */
    auto eig_fk = [&](size_t i) {
        const Mat4 T = arm.fk(w.q[i].data());
        do_not_optimize(T);
    };
    auto eig_fk_jac = [&](size_t i) {
        Mat4 T;
        Mat6 J;
        arm.fk_jac(w.q[i].data(), &T, &J);
        do_not_optimize(T);
        do_not_optimize(J);
    };
    auto eig_dls = [&](size_t i) {
        Mat4 T;
        Mat6 J;
        arm.fk_jac(w.q[i].data(), &T, &J);
        const Vec6 qd = eigen_dls(J, w.x_eig[i], sv.dp, nullptr);
        do_not_optimize(T);
        do_not_optimize(qd);
    };
    auto eig_adj = [&](size_t i) {
        Mat4 T;
        Mat6 J;
        arm.fk_jac(w.q[i].data(), &T, &J);
        const Vec6 qd = eigen_adjoint(J, w.x_eig[i], sv.ap);
        do_not_optimize(T);
        do_not_optimize(qd);
    };
    /* KDL (the solvers pre-allocate; these calls do not allocate) */
    auto kdl_fk = [&](size_t i) {
        sv.fk_kdl.JntToCart(w.q_kdl[i], f);
        do_not_optimize(f);
    };
    auto kdl_fk_jac = [&](size_t i) {
        sv.fk_kdl.JntToCart(w.q_kdl[i], f);
        sv.jac_kdl.JntToJac(w.q_kdl[i], jk);
        do_not_optimize(f);
        do_not_optimize(*jk.data.data());
    };
    auto kdl_dls = [&](size_t i) {
        sv.fk_kdl.JntToCart(w.q_kdl[i], f);
        sv.wdls_kdl.CartToJnt(w.q_kdl[i], w.x_kdl[i], qd_kdl);
        do_not_optimize(f);
        do_not_optimize(*qd_kdl.data.data());
    };

    Samples sm[4], se[4], sk[3];
    auto round = [&](size_t b, size_t e) {
        sm[0].measure(b, e, mod_fk);
        se[0].measure(b, e, eig_fk);
        sk[0].measure(b, e, kdl_fk);
        sm[1].measure(b, e, mod_fk_jac);
        se[1].measure(b, e, eig_fk_jac);
        sk[1].measure(b, e, kdl_fk_jac);
        sm[2].measure(b, e, mod_dls);
        se[2].measure(b, e, eig_dls);
        sk[2].measure(b, e, kdl_dls);
        sm[3].measure(b, e, mod_adj);
        se[3].measure(b, e, eig_adj);
    };

    /* warm-up: caches, branch predictors, clock frequency; then discard */
    round(0, std::min(n, kWarmup));
    for (auto *group : {sm, se})
        for (int c = 0; c < 4; c++)
            group[c].per_call.clear();
    for (auto &s : sk)
        s.per_call.clear();

    const size_t slice = (n / kRounds + kGroup - 1) / kGroup * kGroup;
    for (size_t b = 0; b < n; b += slice)
        round(b, std::min(n, b + slice));

    Results r;
    for (int c = 0; c < 4; c++) {
        r.modicas[c] = sm[c].stats();
        r.eigen[c] = se[c].stats();
        if (c < 3)
            r.kdl[c] = sk[c].stats();
    }
    return r;
}

/* How the random poses fall into the adjoint cases (context for the timing:
 * the restricted branch costs a little more). */
json adjoint_case_mix(const Solvers &sv, const Workload &w)
{
    size_t count[5] = {0, 0, 0, 0, 0};
    for (size_t i = 0; i < w.q.size(); i++) {
        pa10_fk fk;
        kin_vec6 qd;
        kin_adjoint_info info;
        pa10_fk_compute(&sv.kp, w.q[i].data(), &fk);
        if (pa10_ik_adjoint(&sv.kp, &fk, PA10_POINT_FLANGE, &sv.ap, &w.x[i], &qd, &info) == KIN_OK)
            count[info.kind]++;
    }
    return {{"zero", count[ADJ_ZERO]},         {"exact", count[ADJ_EXACT]},
            {"restricted", count[ADJ_RESTRICTED]}, {"type_a", count[ADJ_TYPE_A]},
            {"type_b", count[ADJ_TYPE_B]}};
}

void print_table(const Results &r, double adj_ratio_kdl)
{
    std::printf("\nbench_kin: ns per call, median / p99 (groups of %d calls)\n\n", kGroup);
    std::printf("%-13s %19s %19s %19s %9s %9s\n", "case", "modicas", "eigen", "kdl", "eigen/mod",
                "kdl/mod");
    for (int c = 0; c < 4; c++) {
        char mod[32], eig[32], kdl[32], rk[16];
        std::snprintf(mod, sizeof mod, "%.0f / %.0f", r.modicas[c].median_ns, r.modicas[c].p99_ns);
        std::snprintf(eig, sizeof eig, "%.0f / %.0f", r.eigen[c].median_ns, r.eigen[c].p99_ns);
        if (c < 3) {
            std::snprintf(kdl, sizeof kdl, "%.0f / %.0f", r.kdl[c].median_ns, r.kdl[c].p99_ns);
            std::snprintf(rk, sizeof rk, "%.1fx", r.kdl[c].median_ns / r.modicas[c].median_ns);
        } else {
            std::snprintf(kdl, sizeof kdl, "(none)");
            std::snprintf(rk, sizeof rk, "%.1fx*", adj_ratio_kdl);
        }
        std::printf("%-13s %19s %19s %19s %8.1fx %9s\n", kCases[c], mod, eig, kdl,
                    r.eigen[c].median_ns / r.modicas[c].median_ns, rk);
    }
    std::printf("* KDL has no adjoint solver: its wdls step (FK + wdls) against the adjoint step.\n\n");

    const double adj = r.modicas[3].median_ns;
    std::printf("%-52s %12s %8s %s\n", "target", "measured", "limit", "");
    std::printf("%-52s %9.0f ns %5.0f ns %s\n", "adjoint step, median", adj, kTargetAdjointNs,
                adj <= kTargetAdjointNs ? "PASS" : "MISS");
    std::printf("%-52s %11.1fx %7.0fx %s\n", "KDL wdls step / adjoint step (medians)", adj_ratio_kdl,
                kTargetVsKdl, adj_ratio_kdl >= kTargetVsKdl ? "PASS" : "MISS");
}

} // namespace

int main(int argc, char **argv)
{
    CLI::App app{"bench_kin: timing of firmware/kin against Eigen and Orocos KDL (a benchmark:\n"
                 "a missed target is reported, not an error). Exit codes: 0 done (PASS or MISS);\n"
                 "1 the implementations disagree at start, or the output cannot be written;\n"
                 "2 bad command line."};
    app.name("bench_kin");
    std::string out_path;
    size_t calls = 200000;
    uint64_t seed = 20240611;
    app.add_option("--out", out_path, "JSON result file (directories are created)")->required();
    app.add_option("--calls", calls, "calls per case, at least 100000")
        ->check(CLI::Range(kMinCalls, static_cast<size_t>(100000000)));
    app.add_option("--seed", seed, "seed of the random poses");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp &e) {
        return app.exit(e);
    } catch (const CLI::ParseError &e) {
        std::fprintf(stderr, "bench_kin: %s\n", e.what());
        return 2;
    }
    calls = (calls + kGroup - 1) / kGroup * kGroup;

    try {
        const int cpu = pin_cpu0();
        if (cpu < 0)
            std::perror("bench_kin: sched_setaffinity(CPU 0) (continuing unpinned)");

        pa10_kin_params kp;
        pa10_kin_params_default(&kp);
        Solvers sv(kp);
        const Workload w = make_workload(calls, seed);

        const json verification = verify(sv, w);
        std::printf("bench_kin: implementations agree (FK to %.1e, J to %.1e, DLS to %.1e, adjoint to %.1e)\n",
                    std::max(verification["fk_max_abs_diff_kdl"].get<double>(),
                             verification["fk_max_abs_diff_eigen"].get<double>()),
                    std::max(verification["jacobian_max_abs_diff_kdl"].get<double>(),
                             verification["jacobian_max_abs_diff_eigen"].get<double>()),
                    verification["dls_max_rel_diff_eigen"].get<double>(),
                    verification["adjoint_max_rel_diff_eigen"].get<double>());

        const double overhead = timer_overhead_ns();
        const Results r = run_all(sv, w);
        const double adj_ratio_kdl = r.kdl[2].median_ns / r.modicas[3].median_ns;

        json out;
        out["benchmark"] = "bench_kin";
        out["machine"] = {{"cpu_model", cpu_model()},
                          {"date_utc", utc_now()},
                          {"pinned_cpu", cpu >= 0 ? json(cpu) : json(nullptr)},
                          {"compiler", __VERSION__},
                          {"kdl_version", KDL_VERSION_STRING},
                          {"eigen_version", std::to_string(EIGEN_WORLD_VERSION) + "." +
                                                std::to_string(EIGEN_MAJOR_VERSION) + "." +
                                                std::to_string(EIGEN_MINOR_VERSION)}};
        out["method"] = {
            {"timing", "clock_gettime(CLOCK_MONOTONIC) around groups of consecutive calls; "
                       "per call = group time / group size; median and p99 over the groups"},
            {"group_size", kGroup},
            {"timer_overhead_ns_per_group", overhead},
            {"warmup_calls_per_case", std::min(calls, kWarmup)},
            {"rounds", kRounds},
            {"order", "cases interleaved in rounds over slices of the poses; each pose once per case"},
            {"poses", "uniform within the joint limits of pa10-6c.md, pre-generated, the same for all"},
            {"twists", "uniform, |v_i| <= 0.1 m/s, |w_i| <= 0.5 rad/s, flange, base frame"},
            {"seed", seed},
            {"point", "flange"}};
        out["verification"] = verification;
        out["adjoint_case_mix"] = adjoint_case_mix(sv, w);

        json jm, je, jk, rk, re;
        for (int c = 0; c < 4; c++) {
            jm[kCases[c]] = to_json(r.modicas[c]);
            je[kCases[c]] = to_json(r.eigen[c]);
            jk[kCases[c]] = c < 3 ? to_json(r.kdl[c]) : json(nullptr);
            rk[kCases[c]] = (c < 3 ? r.kdl[c].median_ns : r.kdl[2].median_ns) / r.modicas[c].median_ns;
            re[kCases[c]] = r.eigen[c].median_ns / r.modicas[c].median_ns;
        }
        out["modicas"] = jm;
        out["eigen"] = je;
        out["kdl"] = jk;
        out["ratio_vs_kdl"] = rk;
        out["ratio_vs_eigen"] = re;
        out["targets"] = {
            {"adjoint_step_median_ns", {{"measured", r.modicas[3].median_ns},
                                        {"limit", kTargetAdjointNs},
                                        {"pass", r.modicas[3].median_ns <= kTargetAdjointNs}}},
            {"kdl_wdls_over_adjoint_step", {{"measured", adj_ratio_kdl},
                                            {"limit", kTargetVsKdl},
                                            {"pass", adj_ratio_kdl >= kTargetVsKdl}}}};
        out["notes"] = {
            "ratios are other/modicas of the medians: > 1 means firmware/kin is faster",
            "kdl.adjoint_step is null: KDL has no adjoint solver; ratio_vs_kdl.adjoint_step is "
            "KDL's wdls step (FK + ChainIkSolverVel_wdls) over the firmware's adjoint step, the "
            "comparison the target names",
            "KDL wdls: lambda = sqrt(lambda0) (KDL squares it), eps 1e-5, identity weights; it "
            "damps only below eps, so its numbers differ from (6.34) near singularities but its "
            "cost does not",
            "Eigen adjoint forms adj(J) = det(J) J^-1 by FullPivLU and fails at det J = 0; the "
            "firmware's closed form does not"};

        const std::filesystem::path p(out_path);
        if (p.has_parent_path())
            std::filesystem::create_directories(p.parent_path());
        std::ofstream f(out_path);
        f << out.dump(2) << '\n';
        f.close();
        if (!f)
            throw BenchError{"cannot write " + out_path};

        print_table(r, adj_ratio_kdl);
        std::printf("\nbench_kin: %zu calls per case on %s, pinned to CPU %s; JSON in %s\n", calls,
                    cpu_model().c_str(), cpu >= 0 ? "0" : "none", out_path.c_str());
    } catch (const BenchError &e) {
        std::fprintf(stderr, "bench_kin: %s\n", e.message.c_str());
        return 1;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "bench_kin: %s\n", e.what());
        return 1;
    }
    return 0;
}
