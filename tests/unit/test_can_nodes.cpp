// The virtual nodes of pa10-sim without a bus (sim_hal/pa10-sim): the object
// dictionary and its SDO server, CiA 301's PDO mapping rules, the drive's
// PA10 semantics (3-cycle watchdog, brakes, servo-ON), the FT node, and the
// fault injection lines.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <string>

extern "C" {
#include "can_pdo.h"
#include "can_profile.h"
#include "can_sdo.h"
#include "hal.h"
#include "pa10-sim/drive_node.h"
#include "pa10-sim/faults.h"
#include "pa10-sim/fts_node.h"
}

namespace {

// One SDO request to a node, the answer decoded.
can_sdo sdo(node_base *b, can_sdo q) {
  can_msg m{}, r{};
  m.id = CANP_COB_SDO_RX + b->id;
  m.len = 8;
  can_sdo_encode(&q, m.data);
  can_sdo out{};
  if (!node_base_sdo(b, &m, &r)) return out;
  EXPECT_EQ(r.id, CANP_COB_SDO_TX + b->id);
  can_sdo_decode_response(r.data, r.len, &out);
  return out;
}
can_sdo rd(node_base *b, uint16_t idx, uint8_t sub) {
  can_sdo q{};
  q.kind = CAN_SDO_UPLOAD_REQ;
  q.index = idx;
  q.sub = sub;
  return sdo(b, q);
}
can_sdo wr(node_base *b, uint16_t idx, uint8_t sub, uint8_t size, uint32_t v) {
  can_sdo q{};
  q.kind = CAN_SDO_DOWNLOAD_REQ;
  q.index = idx;
  q.sub = sub;
  q.size = size;
  q.value = v;
  return sdo(b, q);
}

// A drive, operational, fed one set point per SYNC by the test.
struct Drive {
  drive_node d;
  uint8_t counter = 0, sync = 0;
  Drive() {
    drive_node_init(&d, 2, 1);
    can_msg boot;
    drive_node_nmt(&d, CANP_NMT_START, &boot);
  }
  void setpoint(uint16_t cw, double qd, uint8_t pa10) {
    canp_drive_rx rx{cw, canp_rads_to_vel(qd), pa10, ++counter};
    can_msg m{};
    m.id = CANP_COB_RPDO1 + d.base.id;
    m.len = 8;
    canp_pack_drive_rx(&rx, m.data);
    EXPECT_EQ(drive_node_rpdo(&d, &m), 0);
  }
  // SYNC; returns the joint command, *emcy_code the EMCY raised (or -1)
  drive_joint_cmd step(int *emcy_code = nullptr) {
    drive_joint_cmd c;
    can_msg e{};
    sync = canp_sync_next(sync);
    int raised = drive_node_sync(&d, sync, &c, &e);
    if (emcy_code) *emcy_code = raised ? can_get_u16(e.data) : -1;
    can_msg t;
    drive_node_report(&d, 0.1, 0.0, c.brake_release ? 0 : HAL_DRV_BRAKE_ON, 0, &t);
    return c;
  }
  void enable() {
    for (int k = 0; k < 3; k++) {
      uint16_t cw = cia402_next_controlword(d.state, CIA402_OPERATION_ENABLED, 0);
      setpoint(cw, 0.0, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
      step();
    }
  }
};

}  // namespace

// ---- dictionary and SDO server ------------------------------------------------------

TEST(CanNodeOd, IdentityDeviceTypeAndNameByExpeditedSdo) {
  drive_node d;
  drive_node_init(&d, 2, 0);
  EXPECT_EQ(rd(&d.base, CANP_OD_DEVICE_TYPE, 0).value, CANP_DRIVE_DEVICE_TYPE);
  EXPECT_EQ(rd(&d.base, CANP_OD_IDENTITY, 1).value, CANP_VENDOR_ID);
  EXPECT_EQ(rd(&d.base, CANP_OD_IDENTITY, 2).value, CANP_DRIVE_PRODUCT);
  can_sdo n = rd(&d.base, CANP_OD_DEVICE_NAME, 0);
  EXPECT_EQ(n.kind, CAN_SDO_UPLOAD_RSP);
  EXPECT_EQ(n.value, (uint32_t)('P' | ('A' << 8) | ('1' << 16) | ('0' << 24)));
  EXPECT_EQ(rd(&d.base, CANP_OD_SUPPORTED_MODES, 0).value, CANP_SUPPORTED_MODES_CSV);
}

TEST(CanNodeOd, AbortsForWhatTheDictionaryRefuses) {
  drive_node d;
  drive_node_init(&d, 0, 0);
  EXPECT_EQ(rd(&d.base, 0x5FFF, 0).abort_code, CAN_SDO_ABORT_NO_OBJECT);
  EXPECT_EQ(rd(&d.base, CANP_OD_IDENTITY, 9).abort_code, CAN_SDO_ABORT_NO_SUB);
  EXPECT_EQ(wr(&d.base, CANP_OD_DEVICE_TYPE, 0, 4, 1).abort_code, CAN_SDO_ABORT_READ_ONLY);
  EXPECT_EQ(wr(&d.base, CANP_OD_MODES, 0, 1, 3).abort_code, CAN_SDO_ABORT_RANGE);  // only csv
  EXPECT_EQ(wr(&d.base, CANP_OD_MODES, 0, 1, CANP_MODE_CSV).kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(&d.base, CANP_OD_HB_PRODUCER, 0, 4, 100).abort_code, CAN_SDO_ABORT_LENGTH);
  EXPECT_EQ(wr(&d.base, CANP_OD_PA10_COMMAND, 0, 1, 7).abort_code, CAN_SDO_ABORT_HIGH);
  // 0x1019 only while 0x1006 = 0 (CiA 301)
  EXPECT_EQ(wr(&d.base, CANP_OD_CYCLE_PERIOD, 0, 4, 4000).kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(&d.base, CANP_OD_SYNC_OVERFLOW, 0, 1, 240).abort_code, CAN_SDO_ABORT_STATE);
  EXPECT_EQ(wr(&d.base, CANP_OD_CYCLE_PERIOD, 0, 4, 0).kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(&d.base, CANP_OD_SYNC_OVERFLOW, 0, 1, 240).kind, CAN_SDO_DOWNLOAD_RSP);
}

TEST(CanNodeOd, MappingChangesOnlyWithThePdoInvalidAndTheCountZero) {
  drive_node d;
  drive_node_init(&d, 0, 0);
  node_base *b = &d.base;
  uint32_t cob = CANP_COB_RPDO1 + 1;
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 1, 4, CANP_MAP(CANP_OD_CONTROLWORD, 0, 16)).abort_code,
            CAN_SDO_ABORT_STATE);  // PDO valid
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_COMM, 1, 4, cob | CANP_COB_PDO_DISABLED).kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 1, 4, CANP_MAP(CANP_OD_CONTROLWORD, 0, 16)).abort_code,
            CAN_SDO_ABORT_STATE);  // count not 0
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 0, 1, 0).kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 1, 4, CANP_MAP(CANP_OD_STATUSWORD, 0, 16)).kind,
            CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 2, 4, CANP_MAP(CANP_OD_ERROR_CODE, 0, 16)).kind,
            CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 0, 1, 2).abort_code, CAN_SDO_ABORT_NOT_MAPPABLE);
  // nine bytes do not fit a classic frame
  for (uint8_t i = 1; i <= 3; i++)
    wr(b, CANP_OD_RPDO1_MAP, i, 4, CANP_MAP(CANP_OD_TARGET_VELOCITY, 0, 32));
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 0, 1, 3).abort_code, CAN_SDO_ABORT_PDO_LENGTH);
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_MAP, 0, 1, 2).kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_COMM, 1, 4, cob).kind, CAN_SDO_DOWNLOAD_RSP);
  // a valid PDO keeps its COB-ID
  EXPECT_EQ(wr(b, CANP_OD_RPDO1_COMM, 1, 4, cob + 1).abort_code, CAN_SDO_ABORT_RANGE);
}

TEST(CanNodeOd, GroupRpdoWithDummiesPicksTheDrivesOwnSlot) {
  drive_node d;
  drive_node_init(&d, 2, 1);  // E1: slot 2 of the 48-byte group RPDO
  node_base *b = &d.base;
  ASSERT_EQ(wr(b, CANP_OD_RPDO1_COMM, 1, 4, CANP_COB_RPDO_GROUP | CANP_COB_PDO_DISABLED).kind,
            CAN_SDO_DOWNLOAD_RSP);
  ASSERT_EQ(wr(b, CANP_OD_RPDO1_MAP, 0, 1, 0).kind, CAN_SDO_DOWNLOAD_RSP);
  uint32_t map[14];
  int n = 0;
  for (int k = 0; k < 2; k++) map[n++] = CANP_MAP_DUMMY32, map[n++] = CANP_MAP_DUMMY32;
  map[n++] = CANP_MAP(CANP_OD_CONTROLWORD, 0, 16);
  map[n++] = CANP_MAP(CANP_OD_TARGET_VELOCITY, 0, 32);
  map[n++] = CANP_MAP(CANP_OD_PA10_COMMAND, 0, 8);
  map[n++] = CANP_MAP(CANP_OD_PA10_COUNTER, 0, 8);
  for (int k = 3; k < 6; k++) map[n++] = CANP_MAP_DUMMY32, map[n++] = CANP_MAP_DUMMY32;
  for (int i = 0; i < n; i++)
    ASSERT_EQ(wr(b, CANP_OD_RPDO1_MAP, (uint8_t)(i + 1), 4, map[i]).kind, CAN_SDO_DOWNLOAD_RSP);
  ASSERT_EQ(wr(b, CANP_OD_RPDO1_MAP, 0, 1, (uint32_t)n).kind, CAN_SDO_DOWNLOAD_RSP);
  ASSERT_EQ(wr(b, CANP_OD_RPDO1_COMM, 1, 4, CANP_COB_RPDO_GROUP).kind, CAN_SDO_DOWNLOAD_RSP);
  can_msg boot, m{};
  drive_node_nmt(&d, CANP_NMT_START, &boot);
  m.id = CANP_COB_RPDO_GROUP;
  m.len = 48;
  m.flags = CAN_MSG_FD | CAN_MSG_BRS;
  for (int j = 0; j < 6; j++) {
    canp_drive_rx rx{(uint16_t)(0x0006 + j), 1000 * (j + 1), (uint8_t)(j & 3), (uint8_t)(10 + j)};
    canp_pack_drive_rx(&rx, m.data + 8 * j);
  }
  ASSERT_EQ(drive_node_rpdo(&d, &m), 0);
  EXPECT_EQ(d.cw, 0x0008);
  EXPECT_EQ(d.target_vel, 3000);
  EXPECT_EQ(d.pa10, 2);
  EXPECT_EQ(d.counter, 12);
  m.len = 24;  // shorter than the mapping: not processed
  EXPECT_EQ(drive_node_rpdo(&d, &m), -1);
}

// ---- the drive's PA10 semantics ------------------------------------------------------

TEST(CanDriveNode, ServoRunsOnlyInOperationEnabledWithServoOn) {
  Drive t;
  EXPECT_EQ(t.d.state, CIA402_SWITCH_ON_DISABLED);
  t.enable();
  EXPECT_EQ(t.d.state, CIA402_OPERATION_ENABLED);
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.3, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  drive_joint_cmd c = t.step();
  EXPECT_TRUE(c.servo);
  EXPECT_TRUE(c.brake_release);
  EXPECT_NEAR(c.qd, 0.3, 1e-6);
  // servo-ON cleared while the controlword still says enable: servo off
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.3, CANP_PA10_BRAKE_RELEASE);
  c = t.step();
  EXPECT_FALSE(c.servo);
  EXPECT_EQ(t.d.state, CIA402_SWITCHED_ON);
}

TEST(CanDriveNode, BrakeFollowsTheBitOfEverySetPoint) {
  Drive t;
  t.enable();
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.0, CANP_PA10_SERVO_ON);
  EXPECT_FALSE(t.step().brake_release);
  EXPECT_TRUE(t.d.sw & CANP_SW_BRAKE_APPLIED);
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.0, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  EXPECT_TRUE(t.step().brake_release);
  EXPECT_FALSE(t.d.sw & CANP_SW_BRAKE_APPLIED);
  // emergency mode: servo off, brake released
  t.setpoint(CANP_CW_SHUTDOWN, 0.0, CANP_PA10_BRAKE_RELEASE);
  drive_joint_cmd c = t.step();
  EXPECT_FALSE(c.servo);
  EXPECT_TRUE(c.brake_release);
}

TEST(CanDriveNode, ThreeSyncsWithoutASetPointStopBrakeAndRaiseEmcy8250) {
  Drive t;
  t.enable();
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.2, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  int emcy;
  EXPECT_TRUE(t.step(&emcy).servo);
  EXPECT_EQ(emcy, -1);
  EXPECT_TRUE(t.step(&emcy).servo);  // 1 missed: keeps the last set point
  EXPECT_EQ(emcy, -1);
  EXPECT_TRUE(t.step(&emcy).servo);  // 2 missed
  drive_joint_cmd c = t.step(&emcy);  // 3 missed: the watchdog
  EXPECT_EQ(emcy, CANP_EMCY_RPDO_TIMEOUT);
  EXPECT_FALSE(c.servo);
  EXPECT_FALSE(c.brake_release);
  EXPECT_EQ(t.d.state, CIA402_FAULT);
  EXPECT_TRUE(t.d.sw & CANP_SW_FAULT);
  EXPECT_EQ(t.d.err_code, CANP_EMCY_RPDO_TIMEOUT);
  EXPECT_TRUE(t.d.base.err_reg & CANP_ERR_REG_COMM);
  // set points alone do not clear it; the fault reset edge does, with EMCY 0
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.2, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  t.step(&emcy);
  EXPECT_EQ(t.d.state, CIA402_FAULT);
  t.setpoint(CANP_CW_FAULT_RESET, 0.0, 0);
  t.step(&emcy);
  EXPECT_EQ(t.d.state, CIA402_SWITCH_ON_DISABLED);
  EXPECT_EQ(emcy, CANP_EMCY_NONE);
  EXPECT_EQ(t.d.base.err_reg, 0);
}

TEST(CanDriveNode, ADuplicateOrOlderSetPointIsNoNewOne) {
  Drive t;
  t.enable();
  canp_drive_rx rx{CANP_CW_ENABLE_OP_CMD, 0, CANP_PA10_SERVO_ON, t.counter};  // same counter again
  can_msg m{};
  m.id = CANP_COB_RPDO1 + t.d.base.id;
  m.len = 8;
  canp_pack_drive_rx(&rx, m.data);
  EXPECT_EQ(drive_node_rpdo(&t.d, &m), -1);
  EXPECT_EQ(t.d.rx_stale, 1u);
}

TEST(CanDriveNode, TheStatuswordEchoesTheSyncCounter) {
  Drive t;
  t.enable();
  for (int k = 0; k < 6; k++) {
    t.setpoint(CANP_CW_ENABLE_OP_CMD, 0, CANP_PA10_SERVO_ON);
    t.step();
    EXPECT_EQ((t.d.sw & CANP_SW_SYNC_ECHO_MASK) >> CANP_SW_SYNC_ECHO_SHIFT, t.sync & 3u);
  }
}

TEST(CanDriveNode, LeavingOperationalDisablesAndStopsTheWatchdog) {
  Drive t;
  t.enable();
  can_msg boot;
  drive_node_nmt(&t.d, CANP_NMT_PREOP, &boot);
  EXPECT_EQ(t.d.state, CIA402_SWITCHED_ON);
  int emcy;
  for (int k = 0; k < 5; k++) {
    drive_joint_cmd c = t.step(&emcy);
    EXPECT_FALSE(c.servo);
    EXPECT_EQ(emcy, -1);
  }
  EXPECT_NE(t.d.state, CIA402_FAULT);
}

TEST(CanDriveNode, SoftwareLimitsStopMotionOutward) {
  Drive t;
  t.enable();
  t.d.pos = t.d.lim[1];
  t.setpoint(CANP_CW_ENABLE_OP_CMD, 0.5, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  drive_joint_cmd c;
  can_msg e;
  t.sync = canp_sync_next(t.sync);
  drive_node_sync(&t.d, t.sync, &c, &e);
  EXPECT_EQ(c.qd, 0.0);
  t.setpoint(CANP_CW_ENABLE_OP_CMD, -0.5, CANP_PA10_SERVO_ON | CANP_PA10_BRAKE_RELEASE);
  drive_node_sync(&t.d, t.sync, &c, &e);
  EXPECT_NEAR(c.qd, -0.5, 1e-6);
}

TEST(CanDriveNode, ResetNodeSendsBootUpAndRestoresDefaults) {
  Drive t;
  t.enable();
  wr(&t.d.base, CANP_OD_HB_PRODUCER, 0, 2, 100);
  can_msg boot{};
  EXPECT_EQ(drive_node_nmt(&t.d, CANP_NMT_RESET_NODE, &boot), 1);
  EXPECT_EQ(boot.id, CANP_COB_HEARTBEAT + t.d.base.id);
  EXPECT_EQ(boot.data[0], CANP_NMT_BOOTUP);
  EXPECT_EQ(t.d.base.nmt, CANP_NMT_PREOPERATIONAL);
  EXPECT_EQ(t.d.base.hb_ms, 0);
  EXPECT_EQ(t.d.state, CIA402_SWITCH_ON_DISABLED);
}

// ---- the FT node --------------------------------------------------------------------

TEST(CanFtsNode, SendsItsSampleEachSyncInCountsOfItsScale) {
  fts_node f;
  fts_node_init(&f, 1);
  can_msg boot;
  fts_node_nmt(&f, CANP_NMT_START, &boot);
  hal_fts_sample s{};
  s.raw[0] = 10.0;
  s.raw[3] = -0.5;
  s.status = HAL_FTS_VALID;
  s.switches = 2;
  can_msg out[2];
  ASSERT_EQ(fts_node_sync(&f, 9, &s, 1, 0, out), 2);
  canp_fts_tx x{};
  ASSERT_EQ(canp_unpack_fts_tpdo1(out[0].data, out[0].len, &x), 0);
  ASSERT_EQ(canp_unpack_fts_tpdo2(out[1].data, out[1].len, &x), 0);
  EXPECT_EQ(out[0].id, CANP_COB_TPDO1 + CANP_NODE_FTS);
  EXPECT_EQ(out[1].id, CANP_COB_TPDO2 + CANP_NODE_FTS);
  EXPECT_EQ(x.raw[0], 500);   // 10 N / 0.02 N
  EXPECT_EQ(x.raw[3], -500);  // -0.5 N m / 0.001 N m
  EXPECT_EQ(x.status, CANP_FTS_ST_VALID);
  EXPECT_EQ(x.switches, 2);
  EXPECT_EQ(x.sample, 9);
  // out of range: saturated; NaN: not valid
  s.raw[1] = 1e4;
  s.raw[2] = NAN;
  ASSERT_EQ(fts_node_sync(&f, 10, &s, 1, 0, out), 2);
  canp_unpack_fts_tpdo1(out[0].data, out[0].len, &x);
  EXPECT_EQ(x.status & CANP_FTS_ST_SATURATED, CANP_FTS_ST_SATURATED);
  EXPECT_EQ(x.status & CANP_FTS_ST_VALID, 0);
  // the scale factors are readable (REAL32)
  can_sdo r = rd(&f.base, CANP_OD_FTS_SCALE, 1);
  float scale;
  std::memcpy(&scale, &r.value, 4);
  EXPECT_FLOAT_EQ(scale, 0.02f);
}

// ---- fault injection lines -----------------------------------------------------------

TEST(CanSimFaults, LinesParse) {
  fi_event e;
  int got;
  char err[200];
  ASSERT_EQ(fi_parse_line("at 2.5 silent E1 0.5", &e, &got, err, sizeof err), 0);
  EXPECT_EQ(got, 1);
  EXPECT_EQ(e.kind, FI_SILENT);
  EXPECT_EQ(e.node, 2);
  EXPECT_DOUBLE_EQ(e.at, 2.5);
  EXPECT_DOUBLE_EQ(e.duration, 0.5);
  ASSERT_EQ(fi_parse_line("emcy 4 0x2310 # over-current", &e, &got, err, sizeof err), 0);
  EXPECT_EQ(e.kind, FI_EMCY);
  EXPECT_EQ(e.node, 3);
  EXPECT_EQ(e.code, 0x2310u);
  EXPECT_DOUBLE_EQ(e.at, 0.0);
  ASSERT_EQ(fi_parse_line("at 1 heartbeat-stop fts", &e, &got, err, sizeof err), 0);
  EXPECT_EQ(e.node, FI_NODE_FTS);
  EXPECT_GE(e.duration, FI_FOREVER);
  ASSERT_EQ(fi_parse_line("at 1 delay-tpdo S1 2 0.3", &e, &got, err, sizeof err), 0);
  EXPECT_EQ(e.count, 2);
  ASSERT_EQ(fi_parse_line("at 1 hand 0 0 -10 0 0 0", &e, &got, err, sizeof err), 0);
  EXPECT_EQ(e.hand_on, 1);
  EXPECT_DOUBLE_EQ(e.wrench[2], -10.0);
  ASSERT_EQ(fi_parse_line("   # only a comment", &e, &got, err, sizeof err), 0);
  EXPECT_EQ(got, 0);
}

TEST(CanSimFaults, BadLinesSayWhatIsWrong) {
  fi_event e;
  int got;
  char err[200];
  EXPECT_EQ(fi_parse_line("at 1 silent X9", &e, &got, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("'X9' is not a node"), std::string::npos) << err;
  EXPECT_EQ(fi_parse_line("at 1 emcy S1 0", &e, &got, err, sizeof err), -1);
  EXPECT_EQ(fi_parse_line("at -1 silent S1", &e, &got, err, sizeof err), -1);
  EXPECT_EQ(fi_parse_line("drop-rpdo fts 3", &e, &got, err, sizeof err), -1);
  EXPECT_EQ(fi_parse_line("melt S1", &e, &got, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("unknown fault 'melt'"), std::string::npos);
  EXPECT_EQ(fi_parse_line("bus-off", &e, &got, err, sizeof err), -1);
}

TEST(CanSimFaults, AFileParsesAndAnErrorNamesItsLine) {
  char path[] = "/tmp/can_faults_XXXXXX";
  int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const char text[] = "# faults\nat 0.5 emcy S2 0x2310\n\nat 1 bus-off 0.2\nat 2 explode W1\n";
  ASSERT_EQ(write(fd, text, sizeof text - 1), (ssize_t)(sizeof text - 1));
  close(fd);
  fi_event ev[FI_MAX];
  int n = 0;
  char err[200];
  EXPECT_EQ(fi_parse_file(path, ev, FI_MAX, &n, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find(":5: unknown fault 'explode'"), std::string::npos) << err;
  // without the bad line
  fd = open(path, O_WRONLY | O_TRUNC);
  ssize_t good = (ssize_t)std::string(text).find("at 2");
  ASSERT_EQ(write(fd, text, (size_t)good), good);
  close(fd);
  n = 0;
  ASSERT_EQ(fi_parse_file(path, ev, FI_MAX, &n, err, sizeof err), 0) << err;
  unlink(path);
  ASSERT_EQ(n, 2);
  EXPECT_EQ(ev[0].kind, FI_EMCY);
  EXPECT_EQ(ev[0].line, 2);
  EXPECT_EQ(ev[1].kind, FI_BUS_OFF);
  EXPECT_DOUBLE_EQ(ev[1].duration, 0.2);
}
