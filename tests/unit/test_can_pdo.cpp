// The profile's frame codecs and wire units (hal/can_pdo.c), the bus-time
// formulas of the budget (hal/can_budget.c) and the interface spec of
// pa10_can: exact bytes, round trips, saturation, the numbers of
// docs/can-profile.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

extern "C" {
#include "can_budget.h"
#include "can_pdo.h"
#include "can_profile.h"
#include "pa10_can.h"
}

TEST(CanPdo, DriveRpdoHasTheDocumentedBytes) {
  canp_drive_rx rx{0x000F, -1000000, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE, 0x42};
  uint8_t b[8];
  canp_pack_drive_rx(&rx, b);
  const uint8_t want[8] = {0x0F, 0x00, 0xC0, 0xBD, 0xF0, 0xFF, 0x03, 0x42};
  EXPECT_EQ(std::memcmp(b, want, 8), 0);
  canp_drive_rx back;
  ASSERT_EQ(canp_unpack_drive_rx(b, 8, &back), 0);
  EXPECT_EQ(back.controlword, 0x000F);
  EXPECT_EQ(back.target_velocity, -1000000);
  EXPECT_EQ(back.pa10, 3);
  EXPECT_EQ(back.counter, 0x42);
  EXPECT_EQ(canp_unpack_drive_rx(b, 7, &back), -1);
  EXPECT_EQ(back.controlword, 0);  // zeroed on error
}

TEST(CanPdo, DriveTpdoRoundTripsAndCarriesTheEchoInTheStatusword) {
  canp_drive_tx tx{(uint16_t)(0x0127 | (2u << CANP_SW_SYNC_ECHO_SHIFT)), 1570796, -523};
  uint8_t b[8];
  canp_pack_drive_tx(&tx, b);
  EXPECT_EQ(b[0], 0x27);
  EXPECT_EQ(b[1], 0x81);  // bit 8 brake, bits 14-15 = 2
  canp_drive_tx back;
  ASSERT_EQ(canp_unpack_drive_tx(b, 8, &back), 0);
  EXPECT_EQ(back.statusword, tx.statusword);
  EXPECT_EQ(back.position, 1570796);
  EXPECT_EQ(back.velocity, -523);
  EXPECT_EQ(canp_unpack_drive_tx(b, 4, &back), -1);
}

TEST(CanPdo, FtSampleClassicHalvesAndFdFrameRoundTrip) {
  canp_fts_tx s{{100, -200, 300, -4, 5, -32768}, CANP_FTS_ST_VALID, 3, 17};
  uint8_t a[8], b[8], f[16];
  canp_pack_fts_tpdo1(&s, a);
  canp_pack_fts_tpdo2(&s, b);
  canp_pack_fts_fd(&s, f);
  EXPECT_EQ(a[6], CANP_FTS_ST_VALID);
  EXPECT_EQ(a[7], 17);
  EXPECT_EQ(b[6], 3);
  EXPECT_EQ(b[7], 17);
  canp_fts_tx x{};
  ASSERT_EQ(canp_unpack_fts_tpdo1(a, 8, &x), 0);
  ASSERT_EQ(canp_unpack_fts_tpdo2(b, 8, &x), 0);
  for (int i = 0; i < 6; i++) EXPECT_EQ(x.raw[i], s.raw[i]);
  EXPECT_EQ(x.switches, 3);
  canp_fts_tx y{};
  ASSERT_EQ(canp_unpack_fts_fd(f, 16, &y), 0);
  for (int i = 0; i < 6; i++) EXPECT_EQ(y.raw[i], s.raw[i]);
  EXPECT_EQ(y.status, s.status);
  EXPECT_EQ(y.sample, 17);
  EXPECT_EQ(canp_unpack_fts_fd(f, 8, &y), -1);
}

TEST(CanPdo, SyncNmtHeartbeatEmcyFrames) {
  can_msg m;
  canp_sync_msg(7, 0, &m);
  EXPECT_EQ(m.id, 0x080u);
  EXPECT_EQ(m.len, 1);
  EXPECT_EQ(m.data[0], 7);
  EXPECT_EQ(m.flags, 0);
  canp_sync_msg(7, 1, &m);
  EXPECT_EQ(m.flags, CAN_MSG_FD | CAN_MSG_BRS);
  canp_nmt_msg(CANP_NMT_START, 0, &m);
  EXPECT_EQ(m.id, 0u);
  EXPECT_EQ(m.len, 2);
  EXPECT_EQ(m.data[0], 0x01);
  canp_heartbeat_msg(16, CANP_NMT_OPERATIONAL, &m);
  EXPECT_EQ(m.id, 0x710u);
  EXPECT_EQ(m.data[0], 0x05);
  canp_emcy_msg(3, 0x8250, 0x11, 3, &m);
  EXPECT_EQ(m.id, 0x083u);
  EXPECT_EQ(m.len, 8);
  uint16_t code;
  uint8_t reg, detail;
  ASSERT_EQ(canp_parse_emcy(&m, &code, &reg, &detail), 0);
  EXPECT_EQ(code, 0x8250);
  EXPECT_EQ(reg, 0x11);
  EXPECT_EQ(detail, 3);
  m.len = 2;
  EXPECT_EQ(canp_parse_emcy(&m, &code, &reg, &detail), -1);
}

TEST(CanPdo, SyncCounterRunsOneTo240) {
  EXPECT_EQ(canp_sync_next(0), 1);
  EXPECT_EQ(canp_sync_next(1), 2);
  EXPECT_EQ(canp_sync_next(239), 240);
  EXPECT_EQ(canp_sync_next(240), 1);
  // 240 is a multiple of 4: the statusword's 2-bit echo stays continuous
  EXPECT_EQ(CANP_SYNC_OVERFLOW % 4, 0u);
}

TEST(CanPdo, WireUnitsRoundSaturateAndMapNanToZero) {
  EXPECT_EQ(canp_rad_to_pos(1.5707963), 1570796);
  EXPECT_EQ(canp_rad_to_pos(-0.0000014), -1);
  EXPECT_EQ(canp_rad_to_pos(1e9), INT32_MAX);
  EXPECT_EQ(canp_rad_to_pos(-1e9), INT32_MIN);
  EXPECT_EQ(canp_rad_to_pos(NAN), 0);
  EXPECT_DOUBLE_EQ(canp_pos_to_rad(1000000), 1.0);
  EXPECT_EQ(canp_rads_to_vel(0.5), 500000);
  EXPECT_EQ(canp_rads_to_vel16(6.2832), 6283);   // the wrist's 360 deg/s fits
  EXPECT_EQ(canp_rads_to_vel16(40.0), INT16_MAX);
  EXPECT_NEAR(canp_vel16_to_rads(-1000), -1.0, 1e-12);
  int sat = 0;
  EXPECT_EQ(canp_raw_to_counts(10.0, 0.02, &sat), 500);
  EXPECT_EQ(sat, 0);
  EXPECT_EQ(canp_raw_to_counts(1000.0, 0.02, &sat), INT16_MAX);
  EXPECT_EQ(sat, 1);
}

TEST(CanPdo, FdLengthsRoundUpToValidDlcs) {
  EXPECT_EQ(can_fd_len_round(8), 8);
  EXPECT_EQ(can_fd_len_round(9), 12);
  EXPECT_EQ(can_fd_len_round(16), 16);
  EXPECT_EQ(can_fd_len_round(33), 48);
  EXPECT_EQ(can_fd_len_round(64), 64);
  EXPECT_EQ(can_fd_len_round(65), 0);
}

// ---- bus budget (docs/can-profile.md) -----------------------------------------------

TEST(CanBudget, ClassicFrameBitsWorstCaseAndUnstuffed) {
  EXPECT_EQ(can_classic_bits(0, 1), 55u);   // the SYNC without counter
  EXPECT_EQ(can_classic_bits(1, 1), 65u);   // SYNC with counter, heartbeat
  EXPECT_EQ(can_classic_bits(8, 1), 135u);  // a PDO
  EXPECT_EQ(can_classic_bits(8, 0), 111u);
}

TEST(CanBudget, FdFrameBits) {
  unsigned a, d;
  can_fd_bits(8, 1, &a, &d);
  EXPECT_EQ(a, 33u);
  EXPECT_EQ(d, 114u);
  can_fd_bits(48, 1, &a, &d);
  EXPECT_EQ(d, 519u);
  can_fd_bits(16, 0, &a, &d);
  EXPECT_EQ(a, 29u);
  EXPECT_EQ(d, 5u + 128 + 4 + 17 + 6 + 1);
}

TEST(CanBudget, ClassicProfileFitsAbout250HzAtHalfLoad) {
  // SYNC (1 byte) + 6 RPDO + 6 TPDO + 2 FT TPDO, all 8 bytes
  double bits = can_classic_bits(1, 1) + 14 * can_classic_bits(8, 1);
  EXPECT_DOUBLE_EQ(bits, 1955.0);
  EXPECT_NEAR(100.0 * bits * 250 / 1e6, 48.9, 0.05);
  EXPECT_NEAR(0.5e6 / bits, 255.8, 0.1);
}

TEST(CanBudget, FdProfileFits1kHzAtHalfLoadWith8MbitData) {
  auto cycle = [](double data_bps) {
    return can_fd_time(1, 1e6, data_bps, 1) + can_fd_time(48, 1e6, data_bps, 1) +
           6 * can_fd_time(8, 1e6, data_bps, 1) + can_fd_time(16, 1e6, data_bps, 1);
  };
  EXPECT_LT(cycle(8e6) * 1000.0, 0.50);   // 1 kHz under 50 %
  EXPECT_GT(cycle(5e6) * 1000.0, 0.50);   // 5 Mbit/s: not quite
  EXPECT_NEAR(0.5 / cycle(5e6), 854.0, 2.0);
}

// ---- the interface spec of pa10_can -----------------------------------------------

TEST(CanSpec, InterfaceAndOptions) {
  pa10_can_spec s;
  char err[200];
  ASSERT_EQ(pa10_can_parse_spec("vcan0", &s, err, sizeof err), 0);
  EXPECT_STREQ(s.iface, "vcan0");
  EXPECT_EQ(s.fd, 0);
  EXPECT_EQ(s.lockstep, 0);
  ASSERT_EQ(pa10_can_parse_spec("can1,lockstep,fd", &s, err, sizeof err), 0);
  EXPECT_STREQ(s.iface, "can1");
  EXPECT_EQ(s.fd, 1);
  EXPECT_EQ(s.lockstep, 1);
  EXPECT_EQ(pa10_can_parse_spec("vcan0,fast", &s, err, sizeof err), -1);
  EXPECT_NE(std::strstr(err, "unknown CAN option 'fast'"), nullptr) << err;
  EXPECT_EQ(pa10_can_parse_spec("", &s, err, sizeof err), -1);
  EXPECT_EQ(pa10_can_parse_spec(",fd", &s, err, sizeof err), -1);
  EXPECT_EQ(pa10_can_parse_spec("averyveryverylongname0", &s, err, sizeof err), -1);
}

// The multi-axis device's 32-byte RPDO, bytes written out by hand.
TEST(CanPdo, MultiAxisRpdoPacksControlwordsVelocities24CommandAndCounter) {
  canp_drive_rx rx[6] = {};
  for (int k = 0; k < 6; k++) {
    rx[k].controlword = (uint16_t)(0x000F + k);
    rx[k].pa10 = CANP_PA10_SERVO_ON;
    rx[k].counter = 0x5A;
  }
  rx[0].target_velocity = -2;          // 0xFFFFFE
  rx[2].target_velocity = 0x123456;
  rx[3].target_velocity = 9000000;     // beyond INTEGER24: saturates at 0x7FFFFF
  rx[4].target_velocity = -9000000;    // ... and at -0x7FFFFF = 0x800001
  rx[1].pa10 |= CANP_PA10_BRAKE_RELEASE;
  rx[5].pa10 |= CANP_PA10_BRAKE_RELEASE;
  uint8_t out[32];
  canp_pack_maxis_rx(rx, out);
  const uint8_t want[32] = {0x0F, 0x00, 0xFE, 0xFF, 0xFF,  0x10, 0x00, 0x00, 0x00, 0x00,
                            0x11, 0x00, 0x56, 0x34, 0x12,  0x12, 0x00, 0xFF, 0xFF, 0x7F,
                            0x13, 0x00, 0x01, 0x00, 0x80,  0x14, 0x00, 0x00, 0x00, 0x00,
                            0x01 | 0x04 | 0x40, 0x5A};
  for (int i = 0; i < 32; i++) EXPECT_EQ(out[i], want[i]) << "byte " << i;
  canp_drive_rx back[6];
  ASSERT_EQ(canp_unpack_maxis_rx(out, 32, back), 0);
  EXPECT_EQ(back[0].target_velocity, -2);
  EXPECT_EQ(back[2].target_velocity, 0x123456);
  EXPECT_EQ(back[3].target_velocity, 8388607);
  EXPECT_EQ(back[4].target_velocity, -8388607);
  EXPECT_EQ(back[1].pa10, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  EXPECT_EQ(back[2].pa10, CANP_PA10_SERVO_ON);
  EXPECT_EQ(back[5].counter, 0x5A);
  EXPECT_EQ(canp_unpack_maxis_rx(out, 31, back), -1);
}
