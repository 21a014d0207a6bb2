// Controller parameters (firmware/control/ctl_params.c): the defaults match
// the data sheet and the documented choices, the plausibility check, the
// stable error names, the shared inverse-kinematics dispatch.
#include <gtest/gtest.h>

#include <string>

#include "test_support.hpp"

extern "C" {
#include "control/ctl_params.h"
}

using namespace modicas_test;

TEST(ControlParams, DefaultsFollowTheDataSheetAndPassTheCheck) {
  ctl_params p;
  ctl_params_default(&p);
  char why[160] = "";
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_OK) << why;
  for (int i = 0; i < 6; i++) {
    EXPECT_NEAR(p.q_max[i], kLimitDeg[i] * kDeg, 1e-15) << i;
    EXPECT_NEAR(p.q_min[i], -kLimitDeg[i] * kDeg, 1e-15) << i;
    EXPECT_NEAR(p.qd_max[i], (i < 3 ? 30 : 60) * kDeg, 1e-15);
    EXPECT_NEAR(p.qdd_max[i], (i < 3 ? 100 : 200) * kDeg, 1e-15);
    EXPECT_LE(p.ptp_vmax[i], p.qd_max[i]);
    EXPECT_LE(p.ptp_amax[i], p.qdd_max[i]);
  }
  EXPECT_NEAR(p.q_margin, 2 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(p.v_max_tcp, 0.25);
  EXPECT_DOUBLE_EQ(p.v_max_coop, 0.25);
  EXPECT_DOUBLE_EQ(p.cmd_timeout, 0.1);
  EXPECT_DOUBLE_EQ(p.adj.dt, p.dt);
  EXPECT_EQ(p.kin.l2, 0.450);
}

TEST(ControlParams, CheckRejectsImplausibleSets) {
  char why[160];
  ctl_params p;
  ctl_params_default(&p);
  p.ptp_vmax[2] = 1.1 * p.qd_max[2];
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  EXPECT_NE(std::string(why).find("E1"), std::string::npos) << why;
  ctl_params_default(&p);
  p.dt = 0;
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  ctl_params_default(&p);
  p.kp_ptp = 1.0 / p.dt;  // unstable discrete loop
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  ctl_params_default(&p);
  p.q_min[5] = p.q_max[5];
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  ctl_params_default(&p);
  p.lin_v_max = 2 * p.v_max_tcp;
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  ctl_params_default(&p);
  p.meas_vel_factor = 0.9;  // would fault on every legal motion
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  EXPECT_EQ(ctl_params_check(nullptr, why, sizeof why), CTL_E_INVAL);
}

TEST(ControlParams, ErrorNamesAndReasonsAreStable) {
  EXPECT_STREQ(ctl_error_str(CTL_E_JOINT_LIMIT), "CTL_E_JOINT_LIMIT");
  EXPECT_STREQ(ctl_error_str(CTL_E_PATH_LIMIT), "CTL_E_PATH_LIMIT");
  EXPECT_STREQ(ctl_error_str(CTL_OK), "CTL_OK");
  EXPECT_STREQ(ctl_error_str(-99), "CTL_E_?");
  EXPECT_EQ(CTL_E_NOT_FINITE, -2);
  EXPECT_EQ(CTL_E_UNREACHABLE, -9);
  EXPECT_STREQ(ctl_joint_name(4), "W2");
  EXPECT_STREQ(ctl_joint_name(6), "?");
  char why[12];
  EXPECT_EQ(ctl_reject(why, sizeof why, CTL_E_VEL_LIMIT, "joint %s is far too fast", "S1"),
            CTL_E_VEL_LIMIT);
  EXPECT_STREQ(why, "joint S1 is");  // cut and terminated
  EXPECT_EQ(ctl_reject(nullptr, 0, CTL_E_WORKSPACE, "x"), CTL_E_WORKSPACE);
}

TEST(ControlParams, IkDispatchRealisesTheTwistWithBothMethods) {
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0, 0, 0.1, 0, 0, 0);
  pa10_fk fk = fkOf(p.kin, deg({0, 15, 100, 0, -25, 0}));
  kin_mat6 J;
  pa10_jacobian(&fk, PA10_POINT_TCP, &J);
  // lateral motion at the working pose: needs about 6 rad per m, which the
  // adjoint's restriction (6.52) must not slow down with our defaults
  kin_vec6 x = {{0.2, 0, 0, 0, 0, 0}}, qd;
  for (ctl_ik_method m : {CTL_IK_DLS, CTL_IK_ADJOINT}) {
    ASSERT_EQ(ctl_ik(&p, m, &fk, &x, &qd), CTL_OK);
    EXPECT_LT((toEigen(J) * toEigen(qd) - toEigen(x)).norm(), 1e-9) << m;
  }
  x.v[0] = NAN;
  EXPECT_EQ(ctl_ik(&p, CTL_IK_DLS, &fk, &x, &qd), CTL_E_KIN);
}
