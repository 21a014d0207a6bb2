// The virtual cone's apex on the MuJoCo plant (5.8.6.2, (5.24), (5.25)): the
// demo's entry point. The hand pushes down and sideways into the apex; once
// the TCP is there it must stand still (no chatter across the cone's axis,
// which the surgeon feels as a buzz), and a push back out (+z, the cone's
// opening) must move it out smoothly. The oracle is the telemetry (the TCP
// from the plant's joints) against the cone's geometry, known here
// independently, and the controller's own |e_Vp| (vf_e_pos).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "runtime_harness.hpp"

extern "C" {
#include "vf/vf_bound.h"
}

using namespace modicas_test;

namespace {

// The demo's cone (scenarios/demo.scn): apex E = (620, 0, 330) mm, l1 = -z
// (toward the apex, the cone opens upward), half-angle 25 deg, mu_V = 2 mm.
const Eigen::Vector3d kApex(0.620, 0.0, 0.330);
const Eigen::Vector3d kOpen(0.0, 0.0, 1.0);
const double kPhi = 25.0 * M_PI / 180.0;

// Seconds after the GVF command: the push into the apex (down and sideways,
// 8 N down, 3.6 N sideways, well inside the apex's polar cone) for 4 s,
// arrival about 1.5 s after its start; then out along +z for 1.5 s. A hand
// does not change its force in a millisecond: the turn from in to out is a
// ramp over 0.3 s (a step would deflect the servo-held arm by itself).
std::string coneScenario() {
  std::string s =
      "@0 INIT tcp=0,0,100,0,0,0 mass=0.15 com=0,0,50\n"
      "@1 START\n"
      "@2 UNLOCK\n"
      "t=0.3 PTP -90 20 90 0 70 0 vmax=25 amax=50 wait\n"
      "done+0.2 LIN 635 10 390 180 0 -90 wait\n"
      "done+0.3 GVF cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2\n"
      "+0.3 HAND wrench -3 -2 -8 0 0 0\n"
      "+4.0 HAND wrench -3 -2 -8 0 0 0\n";
  const double f0[3] = {-3, -2, -8}, f1[3] = {0, 0, 8};
  char line[160];
  for (int k = 1; k <= 30; k++) {
    double a = k / 30.0;
    std::snprintf(line, sizeof line, "+0.01 HAND wrench %.3f %.3f %.3f 0 0 0\n",
                  f0[0] + (f1[0] - f0[0]) * a, f0[1] + (f1[1] - f0[1]) * a,
                  f0[2] + (f1[2] - f0[2]) * a);
    s += line;
  }
  return s + "+1.2 HAND switch 0\n+0.3 EXIT\n";
}

Eigen::Vector3d tcp(const telemetry_sample &s) { return {s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]}; }

// Distance outside the cone's surface (> 0 outside; behind the apex, the
// distance to the apex).
double outside(const Eigen::Vector3d &p) {
  Eigen::Vector3d x = p - kApex;
  double h = x.dot(kOpen), rho = (x - h * kOpen).norm();
  if (h * std::cos(kPhi) + rho * std::sin(kPhi) < 0.0) return x.norm();
  return rho * std::cos(kPhi) - h * std::sin(kPhi);
}

// Upward crossings of a threshold: each is one spike of a chatter.
int crossings(const std::vector<double> &x, double thr) {
  int n = 0;
  for (size_t i = 1; i < x.size(); i++)
    if (x[i] > thr && x[i - 1] <= thr) n++;
  return n;
}

}  // namespace

TEST(ConeApex, PushedIntoTheApexTheToolStandsStillAndLeavesItSmoothly) {
  RunResult r = runScenario("mujoco", coneScenario(), {}, 30.0);
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;

  // The GVF phases from the telemetry: the first sample in guidance and the
  // hand's pushes (the wrench at the TCP follows the scenario's lines).
  std::vector<const telemetry_sample *> g;
  for (const auto &s : r.tel)
    if (s.state == SYS_RUNNING && s.substate == ROB_GVF) g.push_back(&s);
  ASSERT_GT(g.size(), 5000u);
  const double t_gvf = g.front()->t;
  const double t_in = t_gvf + 0.3, t_out = t_in + 4.0, t_end = t_out + 1.5;

  // Arrival: the TCP within 0.5 mm of the apex.
  double t_arr = -1.0;
  for (const auto *s : g)
    if (s->t > t_in && (tcp(*s) - kApex).norm() < 0.5e-3) {
      t_arr = s->t;
      break;
    }
  ASSERT_GT(t_arr, 0.0) << "the TCP never reached the apex";
  ASSERT_LT(t_arr, t_out - 2.0) << "arrived too late for 2 s of pushing at the apex";

  // At the apex, pushed into it: from 0.2 s after arrival until the push ends.
  std::vector<Eigen::Vector3d> p;
  std::vector<double> t, e;
  double worst_out = 0.0, worst_far = 0.0;
  for (const auto *s : g) {
    worst_out = std::max(worst_out, outside(tcp(*s)));
    if (s->t < t_arr + 0.2 || s->t >= t_out) continue;
    p.push_back(tcp(*s));
    t.push_back(s->t);
    e.push_back(s->vf_e_pos);
    worst_far = std::max(worst_far, (tcp(*s) - kApex).norm());
  }
  ASSERT_GT(p.size(), 1500u);
  // TCP speed over 10 ms (10 cycles at 1 kHz: the plant's micrometre
  // vibration would dominate a single-cycle difference)
  double v_max = 0.0, v_sum = 0.0;
  int nv = 0;
  for (size_t i = 10; i < p.size(); i++) {
    double v = (p[i] - p[i - 10]).norm() / (t[i] - t[i - 10]);
    v_max = std::max(v_max, v);
    v_sum += v;
    nv++;
  }
  const double e_max = *std::max_element(e.begin(), e.end());
  const int spikes = crossings(e, 0.05e-3);
  std::printf(
      "cone apex, pushed in for %.1f s: TCP speed max %.3f mean %.3f mm/s, |e_Vp| max %.4f mm, "
      "%d spikes above 0.05 mm, at most %.4f mm from the apex\n",
      t_out - t_arr, v_max * 1e3, v_sum / nv * 1e3, e_max * 1e3, spikes, worst_far * 1e3);
  EXPECT_LT(v_max, 1.0e-3) << "the TCP moves at the apex: " << v_max * 1e3 << " mm/s";
  EXPECT_LE(spikes, 1) << "vf_e_pos chatters at the apex";
  EXPECT_LT(e_max, 0.05e-3);
  EXPECT_LT(worst_far, 0.2e-3);

  // Out along the opening: it moves, inside the cone, without a spike of
  // |e_Vp| and with the height rising in every 10 ms once the ramp is over.
  std::vector<double> z, eo;
  double z0 = 0.0, z1 = 0.0, dz_min = 1.0;
  for (const auto *s : g) {
    if (s->t < t_out) z0 = s->tcp_p[2];
    if (s->t < t_out || s->t >= t_end) continue;
    z.push_back(s->tcp_p[2]);
    eo.push_back(s->vf_e_pos);
    z1 = s->tcp_p[2];
  }
  for (size_t i = 300 + 10; i < z.size(); i += 10) dz_min = std::min(dz_min, z[i] - z[i - 10]);
  const double eo_max = *std::max_element(eo.begin(), eo.end());
  std::printf("cone apex, pushed out: rose %.1f mm in 1.5 s, smallest rise per 10 ms after "
              "0.3 s %.4f mm, |e_Vp| max %.4f mm; outside the cone at most %.4f mm\n",
              (z1 - z0) * 1e3, dz_min * 1e3, eo_max * 1e3, worst_out * 1e3);
  EXPECT_GT(z1 - z0, 0.02) << "the push out did not move the TCP out of the apex";
  EXPECT_GT(dz_min, 0.0);
  EXPECT_EQ(crossings(eo, 0.05e-3), 0);
  EXPECT_LT(worst_out, 0.5e-3);
}

// The apex constraint's split (VF_G_APEX): n . v = |w| with w = v - Pi_K(v),
// Pi_K(v) = v - (n . v) n in the tangent cone K and orthogonal to w (Moreau),
// checked against a brute-force projection onto K.
TEST(ConeApex, TangentConeSplitIsMoreaus) {
  vf_constraint c{};
  c.geom = VF_G_APEX;
  c.c = {{0.62, 0.0, 0.33}};
  c.a = {{0.0, 0.0, 1.0}};
  c.r = kPhi;
  const kin_vec3 p = {{0.6201, 0.0002, 0.3305}};
  auto inK = [](const Eigen::Vector3d &v, double tol) {
    double va = v.z(), rho = std::hypot(v.x(), v.y());
    return rho <= std::tan(kPhi) * va + tol;
  };
  unsigned seed = 12345;
  auto rnd = [&]() {
    seed = seed * 1103515245u + 12345u;
    return ((seed >> 8) & 0xffff) / 32768.0 - 1.0;
  };
  for (int k = 0; k < 2000; k++) {
    Eigen::Vector3d v(rnd(), rnd(), rnd());
    kin_vec3 vk = {{v.x(), v.y(), v.z()}}, n;
    double d;
    vf_constraint_eval(&c, &p, &vk, &d, &n);
    EXPECT_NEAR(d, (Eigen::Vector3d(p.v[0], p.v[1], p.v[2]) - Eigen::Vector3d(0.62, 0, 0.33)).norm(),
                1e-15);
    Eigen::Vector3d nn(n.v[0], n.v[1], n.v[2]);
    ASSERT_NEAR(nn.norm(), 1.0, 1e-12);
    double vn = nn.dot(v);
    if (inK(v, 0.0)) {
      EXPECT_LE(vn, 1e-15);  // in K: untouched
      continue;
    }
    Eigen::Vector3d t = v - vn * nn;  // what the clamp keeps at T = 0
    EXPECT_GT(vn, 0.0);
    EXPECT_TRUE(inK(t, 1e-12));
    EXPECT_NEAR(t.dot(nn), 0.0, 1e-12);
    // the nearest point of K to v, by brute force over the generators and the apex
    double best = v.norm();
    for (int i = 0; i < 3600; i++) {
      double th = 2 * M_PI * i / 3600.0;
      Eigen::Vector3d g(std::sin(kPhi) * std::cos(th), std::sin(kPhi) * std::sin(th),
                        std::cos(kPhi));
      double s = std::max(0.0, g.dot(v));
      best = std::min(best, (v - s * g).norm());
    }
    EXPECT_NEAR(vn, best, 1e-4 * v.norm());  // the sampling of the generators
    EXPECT_LE(vn, best + 1e-12);
  }
}
