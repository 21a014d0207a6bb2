// The GVF specification (firmware/vf/vf_spec.c) and gvf_check: every class
// helper of thesis 5.8 gives an accepted spec; each kind of bad spec is
// refused with its stable codes (ctl_error and vf_check_code) and a reason.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "test_support.hpp"

extern "C" {
#include "core/command.h"
#include "vf/gvf.h"
}

using namespace modicas_test;

namespace {

using J6 = std::array<double, 6>;

struct Env {
  ctl_params p;
  gvf_params gp;
  ctl_joint_state js{};
  kin_pose T;
  Env() {
    ctl_params_default(&p);
    pa10_kin_set_tcp(&p.kin, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
    gvf_params_default(&gp);
    J6 q = deg({0, 30, 90, 0, 60, 0});
    for (int i = 0; i < 6; i++) js.q[i] = q[i];
    pa10_fk fk;
    if (pa10_fk_compute(&p.kin, js.q, &fk) != KIN_OK) std::abort();
    T = fk.base_T_tcp;
  }
  int check(const vf_spec &s, int *detail, std::string *why = nullptr) const {
    char b[200] = {0};
    int rc = gvf_check(&p, &gp, &s, &js, detail, b, sizeof b);
    if (why) *why = b;
    return rc;
  }
};

const double X[3] = {1, 0, 0}, Y[3] = {0, 1, 0}, Z[3] = {0, 0, 1};

std::vector<std::array<double, 3>> arc(const kin_pose &T, int n) {
  std::vector<std::array<double, 3>> pts;
  for (int i = 0; i < n; i++) {
    double a = 1.5 * i / (n - 1);
    pts.push_back({T.p.v[0] + 0.05 * std::sin(a), T.p.v[1] + 0.05 * (1 - std::cos(a)), T.p.v[2]});
  }
  return pts;
}

}  // namespace

TEST(VfSpec, LayoutIsFixedAndFitsTheCommand) {
  EXPECT_EQ(sizeof(vf_spec), 1192u);
  EXPECT_EQ(offsetof(vf_spec, target_p), 16u);
  EXPECT_EQ(offsetof(vf_spec, pts), 16u + 51u * 8u);
  command c;
  std::memset(&c, 0, sizeof c);
  vf_spec s;
  vf_spec_free(&s);
  c.u.gvf = s;  // u.gvf is the spec itself (command.h)
  EXPECT_EQ(c.u.gvf.trans, VF_T_FREE);
  EXPECT_GE(sizeof(c.u), sizeof(vf_spec));
}

TEST(VfSpec, EveryClassOf58IsAccepted) {
  Env e;
  std::vector<std::pair<const char *, vf_spec>> specs;
  vf_spec s;
  vf_spec_target(&s, &e.T);
  specs.push_back({"target", s});
  vf_spec_axis(&s, &e.T, Y, 0.05, 0.005);
  specs.push_back({"axis", s});
  vf_spec_axis(&s, &e.T, Y, 0.0, 0.0);
  specs.push_back({"axis unbounded", s});
  vf_spec_rot_axis(&s, &e.T, Z, 0.5, 0.1);
  specs.push_back({"rotate around an axis", s});
  vf_spec_plane_circle(&s, &e.T, X, Y, 0.03, 0.005);
  specs.push_back({"plane circle", s});
  vf_spec_plane_square(&s, &e.T, X, Y, 0.03, 0.02, 0.005);
  specs.push_back({"plane square", s});
  vf_spec_rot_two_axes(&s, &e.T, X, Y, 0.3, 0.05);
  specs.push_back({"rotate around two axes", s});
  vf_spec_tube(&s, &e.T, Y, 0.01, 0.003, 0.05, 0.005);
  specs.push_back({"tube", s});
  vf_spec_cone(&s, &e.T, Z, 0.4, 0.003);
  specs.push_back({"cone", s});
  auto pts = arc(e.T, 8);
  vf_spec_spline(&s, &e.T.R, reinterpret_cast<const double(*)[3]>(pts.data()), 8, 0.005);
  specs.push_back({"spline", s});
  vf_spec_free(&s);
  specs.push_back({"free", s});
  vf_spec_axis(&s, &e.T, Y, 0.05, 0.005);
  s.rot = VF_R_AXIS;  // a line with a rotation axis, sharing the target (5.8.3)
  std::memcpy(s.a[0], Z, sizeof Z);
  s.frame = VF_FRAME_TCP;
  s.flags |= VF_F_TARGET_AT_TCP;
  specs.push_back({"line + axis, TCP frame", s});
  for (auto &[name, sp] : specs) {
    int d = -1;
    std::string why;
    EXPECT_EQ(e.check(sp, &d, &why), CTL_OK) << name << ": " << why;
    EXPECT_EQ(d, VF_CHECK_OK) << name;
  }
  EXPECT_EQ(gvf_ik_method(&specs.back().second), CTL_IK_ADJOINT);
  vf_spec_free(&s);
  EXPECT_EQ(gvf_ik_method(&s), CTL_IK_DLS);
  s.ik = VF_IK_ADJOINT;
  EXPECT_EQ(gvf_ik_method(&s), CTL_IK_ADJOINT);
}

TEST(VfSpec, BadSpecsAreRefusedWithTheirCodes) {
  Env e;
  struct Case {
    const char *name;
    std::function<void(vf_spec &)> make;
    int ctl;
    int detail;
  };
  auto axis = [&](vf_spec &s) { vf_spec_axis(&s, &e.T, Y, 0.05, 0.005); };
  auto plane = [&](vf_spec &s) { vf_spec_plane_circle(&s, &e.T, X, Y, 0.03, 0.005); };
  auto tube = [&](vf_spec &s) { vf_spec_tube(&s, &e.T, Y, 0.01, 0.003, 0.05, 0.005); };
  auto cone = [&](vf_spec &s) { vf_spec_cone(&s, &e.T, Z, 0.4, 0.003); };
  auto rot = [&](vf_spec &s) { vf_spec_rot_axis(&s, &e.T, Z, 0.5, 0.1); };
  auto spline = [&](vf_spec &s, int n) {
    auto pts = arc(e.T, n);
    vf_spec_spline(&s, &e.T.R, reinterpret_cast<const double(*)[3]>(pts.data()), n, 0.005);
  };
  std::vector<Case> cases = {
      {"unknown translational class", [&](vf_spec &s) { axis(s); s.trans = 9; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"unknown rotational class", [&](vf_spec &s) { axis(s); s.rot = 7; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"unknown frame", [&](vf_spec &s) { axis(s); s.frame = 3; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"unknown compensation", [&](vf_spec &s) { axis(s); s.comp = 3; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"unknown ik", [&](vf_spec &s) { axis(s); s.ik = 3; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"unknown flag", [&](vf_spec &s) { axis(s); s.flags |= 1u << 20; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"square without a plane", [&](vf_spec &s) { axis(s); s.flags |= VF_F_SQUARE; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"rotational bound on a fixed orientation", [&](vf_spec &s) { axis(s); s.flags |= VF_F_BOUND_UR; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"reserved not zero", [&](vf_spec &s) { axis(s); s.reserved2 = 1; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"NaN target", [&](vf_spec &s) { axis(s); s.target_p[1] = NAN; }, CTL_E_NOT_FINITE, VF_CHECK_NOT_FINITE},
      {"Inf gain", [&](vf_spec &s) { axis(s); s.k_v[0] = INFINITY; }, CTL_E_NOT_FINITE, VF_CHECK_NOT_FINITE},
      {"NaN spline point", [&](vf_spec &s) { spline(s, 6); s.pts[3][2] = NAN; }, CTL_E_NOT_FINITE, VF_CHECK_NOT_FINITE},
      {"target not a rotation", [&](vf_spec &s) { axis(s); s.target_R[0] = 1.1; }, CTL_E_NOT_ROTATION, VF_CHECK_ROTATION},
      {"target a reflection", [&](vf_spec &s) { axis(s); for (int i = 0; i < 3; i++) s.target_R[3 * i] *= -1; }, CTL_E_NOT_ROTATION, VF_CHECK_ROTATION},
      {"l1 not a unit vector", [&](vf_spec &s) { axis(s); s.l[0][1] = 0.9; }, CTL_E_INVAL, VF_CHECK_UNIT},
      {"l1 zero", [&](vf_spec &s) { axis(s); s.l[0][1] = 0.0; }, CTL_E_INVAL, VF_CHECK_UNIT},
      {"alpha1 not a unit vector", [&](vf_spec &s) { rot(s); s.a[0][2] = 2.0; }, CTL_E_INVAL, VF_CHECK_UNIT},
      {"plane units parallel", [&](vf_spec &s) { plane(s); std::memcpy(s.l[1], X, sizeof X); }, CTL_E_INVAL, VF_CHECK_DEPENDENT},
      {"two axes parallel", [&](vf_spec &s) { vf_spec_rot_two_axes(&s, &e.T, X, X, 0.0, 0.0); }, CTL_E_INVAL, VF_CHECK_DEPENDENT},
      {"c_u zero", [&](vf_spec &s) { axis(s); s.c_u[1] = 0.0; }, CTL_E_INVAL, VF_CHECK_COMPLIANCE},
      {"c_u above 1", [&](vf_spec &s) { axis(s); s.c_u[0] = 1.5; }, CTL_E_INVAL, VF_CHECK_COMPLIANCE},
      {"c_v negative", [&](vf_spec &s) { axis(s); s.c_v[4] = -0.1; }, CTL_E_INVAL, VF_CHECK_COMPLIANCE},
      {"line boundary r_u zero", [&](vf_spec &s) { axis(s); s.r_u[0] = 0.0; }, CTL_E_INVAL, VF_CHECK_RADIUS},
      {"square second radius zero", [&](vf_spec &s) { vf_spec_plane_square(&s, &e.T, X, Y, 0.03, 0.02, 0.005); s.r_u[1] = 0; }, CTL_E_INVAL, VF_CHECK_RADIUS},
      {"mu_u not below r_u", [&](vf_spec &s) { axis(s); s.mu_u = 0.05; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"mu_u zero", [&](vf_spec &s) { axis(s); s.mu_u = 0.0; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"tube radius negative", [&](vf_spec &s) { tube(s); s.r_v = -0.01; }, CTL_E_INVAL, VF_CHECK_RADIUS},
      {"tube mu_v not below r_v", [&](vf_spec &s) { tube(s); s.mu_v = 0.02; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"rotational bound above pi", [&](vf_spec &s) { rot(s); s.r_ur = 4.0; }, CTL_E_INVAL, VF_CHECK_RADIUS},
      {"rotational mu not below r", [&](vf_spec &s) { rot(s); s.mu_ur = 0.5; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"cone half-angle zero", [&](vf_spec &s) { cone(s); s.cone_phi = 0.0; }, CTL_E_INVAL, VF_CHECK_ANGLE},
      {"cone half-angle 90 deg", [&](vf_spec &s) { cone(s); s.cone_phi = M_PI / 2; }, CTL_E_INVAL, VF_CHECK_ANGLE},
      {"cone wall transition zero", [&](vf_spec &s) { cone(s); s.mu_v = 0.0; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"approach transition zero", [&](vf_spec &s) { axis(s); s.mu_e[1] = 0.0; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"k_d = 1", [&](vf_spec &s) { axis(s); s.k_d = 1.0; }, CTL_E_INVAL, VF_CHECK_GAIN},
      {"k_d = 0", [&](vf_spec &s) { axis(s); s.k_d = 0.0; }, CTL_E_INVAL, VF_CHECK_GAIN},
      {"k_v negative", [&](vf_spec &s) { axis(s); s.k_v[1] = -1.0; }, CTL_E_INVAL, VF_CHECK_GAIN},
      {"k_v dt >= 1", [&](vf_spec &s) { axis(s); s.k_v[0] = 200.0; }, CTL_E_INVAL, VF_CHECK_GAIN},
      {"exponent n zero", [&](vf_spec &s) { tube(s); s.n_exp = 0; }, CTL_E_INVAL, VF_CHECK_GAIN},
      {"threshold zero", [&](vf_spec &s) { axis(s); s.e_thr[0] = 0.0; }, CTL_E_INVAL, VF_CHECK_THRESHOLD},
      {"autonomous for a target", [&](vf_spec &s) { vf_spec_target(&s, &e.T); s.comp = VF_COMP_AUTO; }, CTL_E_INVAL, VF_CHECK_COMP},
      {"spline with one point", [&](vf_spec &s) { spline(s, 2); s.n_pts = 1; }, CTL_E_INVAL, VF_CHECK_SPLINE_COUNT},
      {"spline with 33 points", [&](vf_spec &s) { spline(s, 6); s.n_pts = 33; }, CTL_E_INVAL, VF_CHECK_SPLINE_COUNT},
      {"spline points coincide", [&](vf_spec &s) { spline(s, 6); std::memcpy(s.pts[3], s.pts[2], sizeof s.pts[2]); }, CTL_E_INVAL, VF_CHECK_SPLINE_POINTS},
      {"spline cusp", [&](vf_spec &s) { spline(s, 3); std::memcpy(s.pts[2], s.pts[0], sizeof s.pts[0]); }, CTL_E_INVAL, VF_CHECK_SPLINE_SHAPE},
      {"spline shorter than its end transitions", [&](vf_spec &s) { spline(s, 4); s.mu_u = 0.05; }, CTL_E_INVAL, VF_CHECK_SPLINE_SHAPE},
      {"spline end transition zero", [&](vf_spec &s) { spline(s, 4); s.mu_u = 0.0; }, CTL_E_INVAL, VF_CHECK_TRANSITION},
      {"bound on the spline's tube without radius", [&](vf_spec &s) { spline(s, 4); s.flags |= VF_F_BOUND_V; }, CTL_E_INVAL, VF_CHECK_RADIUS},
      {"chord flag on a line", [&](vf_spec &s) { axis(s); s.flags |= VF_F_NO_CHORD; }, CTL_E_INVAL, VF_CHECK_KIND},
      {"target below the floor", [&](vf_spec &s) { axis(s); s.target_p[2] = -0.2; }, CTL_E_WORKSPACE, VF_CHECK_WORKSPACE},
      {"target out of reach", [&](vf_spec &s) { axis(s); s.target_p[0] = 2.0; }, CTL_E_WORKSPACE, VF_CHECK_WORKSPACE},
      {"spline point out of reach", [&](vf_spec &s) { spline(s, 5); s.pts[4][1] = 3.0; }, CTL_E_WORKSPACE, VF_CHECK_WORKSPACE},
  };
  for (auto &c : cases) {
    vf_spec s;
    c.make(s);
    int d = -1;
    std::string why;
    EXPECT_EQ(e.check(s, &d, &why), c.ctl) << c.name << ": " << why;
    EXPECT_EQ(d, c.detail) << c.name << ": " << vf_check_code_str(d) << " " << why;
    EXPECT_FALSE(why.empty()) << c.name;
    EXPECT_EQ(why.rfind("GVF: ", 0), 0u) << c.name << ": " << why;
  }
  // the measured state and the parameters
  vf_spec s;
  axis(s);
  Env bad = e;
  bad.js.q[2] = NAN;
  int d = -1;
  EXPECT_EQ(bad.check(s, &d), CTL_E_NOT_FINITE);
  EXPECT_EQ(d, VF_CHECK_NOT_FINITE);
  Env badp = e;
  badp.gp.k_force = 0.0;
  EXPECT_EQ(badp.check(s, &d), CTL_E_INVAL);
  char why[80];
  EXPECT_EQ(gvf_check(&e.p, &e.gp, nullptr, &e.js, &d, why, sizeof why), CTL_E_INVAL);
  EXPECT_STREQ(vf_check_code_str(VF_CHECK_SPLINE_SHAPE), "VF_CHECK_SPLINE_SHAPE");
  EXPECT_STREQ(vf_check_code_str(99), "VF_CHECK_?");
}

TEST(VfSpec, StartRefusesWhatTheCheckRefuses) {
  Env e;
  vf_spec s;
  vf_spec_spline(&s, &e.T.R, nullptr, 0, 0.005);
  auto st = std::make_unique<gvf_state>();
  gvf_init(st.get());
  EXPECT_EQ(gvf_start(st.get(), &e.p, &e.gp, &e.js, &s), CTL_E_INVAL);
  pa10_fk fk;
  pa10_fk_compute(&e.p.kin, e.js.q, &fk);
  double w[6] = {0}, qd[6];
  EXPECT_EQ(gvf_step(st.get(), &e.p, &e.gp, &e.js, &fk, w, 1, 0.0, qd, nullptr), CTL_E_INVAL);
  for (double x : qd) EXPECT_EQ(x, 0.0);
}
