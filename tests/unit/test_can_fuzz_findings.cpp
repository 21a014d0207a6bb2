// test_can_fuzz_findings.cpp - the CAN receive path's bugs that fuzzing found
// (tests/fuzz/fuzz_can_frames.c, fuzz_can_master.c; the inputs are in
// tests/fuzz/can_frames/regress and tests/fuzz/can_master/regress), each
// pinned by a test of its own.
#include <gtest/gtest.h>

#include <linux/can.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "can_fake_bus.hpp"

extern "C" {
#include "can_io.h"
#include "can_pdo.h"
#include "can_profile.h"
#include "hal.h"
#include "pa10_can.h"
}

namespace {

canfd_frame g_frame;
size_t g_size;

ssize_t one_frame(int, void *buf, size_t len, int) {
  size_t n = g_size < len ? g_size : len;
  std::memcpy(buf, &g_frame, n);
  return (ssize_t)n;
}

int recv_with(size_t size, uint8_t len, can_msg *m) {
  std::memset(&g_frame, 0, sizeof g_frame);
  g_frame.can_id = 0x190;
  g_frame.len = len;
  for (int i = 0; i < 64; i++) g_frame.data[i] = (uint8_t)(i + 1);
  g_size = size;
  can_sys sys = can_sys_libc;
  sys.recv = one_frame;
  can_port p{&sys, 3, 1, 7, CANFD_MTU};
  return can_port_recv(&p, m);
}

}  // namespace

// fuzz_can_frames found: an FD frame of 49 bytes came through as a can_msg,
// whose contract is "a valid FD length" (0..8, 12, 16, 20, 24, 32, 48, 64).
TEST(CanFuzzFindings, RecvRefusesLengthsNoFrameCanHave) {
  can_msg m;
  const uint8_t fd_ok[] = {0, 1, 8, 12, 16, 20, 24, 32, 48, 64};
  for (uint8_t len : fd_ok) {
    ASSERT_EQ(recv_with(CANFD_MTU, len, &m), 1) << int(len);
    EXPECT_EQ(m.len, len);
    EXPECT_TRUE(m.flags & CAN_MSG_FD);
  }
  for (unsigned len = 0; len <= 255; len++) {
    bool valid = len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 ||
                 len == 48 || len == 64;
    EXPECT_EQ(recv_with(CANFD_MTU, (uint8_t)len, &m), valid ? 1 : -EPROTO) << len;
    EXPECT_EQ(recv_with(CAN_MTU, (uint8_t)len, &m), len <= 8 ? 1 : -EPROTO) << len;
  }
  EXPECT_EQ(recv_with(CAN_MTU + 1, 8, &m), -EPROTO);
}

// fuzz_can_master found: a remote frame (RTR) to 0x183 was taken as drive
// E1's TPDO, so any node asking for E1's PDO moved the master's idea of the
// joint (a socket without filters, or a fake bus, passes RTR frames).
TEST(CanFuzzFindings, RemoteAndExtendedFramesAreNoNodesAnswer) {
  can_test::FakeBus b;
  ASSERT_EQ(can_test::install(b, {}, false, 0.004), "");
  hal_instance *h = hal_pa10_can_instance();
  hal_options o;
  hal_options_default(&o);
  o.control_period = 0.004;
  o.can_iface = "vcan0";
  testing::internal::CaptureStderr();
  ASSERT_EQ(hal_open(h, &o), HAL_OK);
  hal_robot_state st;
  hal_robot_command off;
  std::memset(&off, 0, sizeof off);
  ASSERT_EQ(hal_robot_read(h, &st), HAL_OK);
  const double q_e1 = st.q[2];  // 90 deg at the start pose
  EXPECT_NEAR(q_e1, M_PI / 2, 1e-5);
  for (int k = 0; k < 3; k++) {
    ASSERT_EQ(hal_robot_write(h, &off), HAL_OK);
    // after the nodes' TPDOs to this SYNC: a remote frame and an extended
    // frame on E1's TPDO id, both looking like a fresh answer at 0 rad
    can_msg m;
    std::memset(&m, 0, sizeof m);
    m.len = 8;
    uint8_t sync = 0;  // the counter of the SYNC the master just sent
    for (const auto &f : b.log)
      if (f.from_master && f.m.id == CANP_COB_SYNC) sync = f.m.data[0];
    can_put_u16(m.data, (uint16_t)(0x0140 | ((sync & 3u) << CANP_SW_SYNC_ECHO_SHIFT)));
    bus_sim *s = b.sim.get();
    m.id = CANP_COB_TPDO1 + 3;
    m.flags = CAN_MSG_RTR;
    s->out[(s->out_head + s->out_n++) % BUS_SIM_OUT_MAX] = m;
    m.id = 0x10000000u | (CANP_COB_TPDO1 + 3);
    m.flags = 0;
    s->out[(s->out_head + s->out_n++) % BUS_SIM_OUT_MAX] = m;
    b.logQueued();  // the capture's bookkeeping of the nodes' queue
    ASSERT_EQ(hal_robot_read(h, &st), HAL_OK);
    EXPECT_NEAR(st.q[2], q_e1, 1e-5) << "cycle " << k;
    EXPECT_EQ(st.drive[2] & HAL_DRV_FAULT, 0u);
  }
  pa10_can_stats stats;
  pa10_can_stats_get(&stats);
  EXPECT_GE(stats.rx_other, 6u);
  hal_close(h);
  testing::internal::GetCapturedStderr();
  can_test::uninstall(b);
}
