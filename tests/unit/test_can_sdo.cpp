// The expedited SDO codec (hal/can_sdo.c) and the fault classification
// (hal/can_fault.c): the bytes of CiA 301, error frames into bus events,
// fault texts that name the joint and the cause.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

extern "C" {
#include "can_fault.h"
#include "can_profile.h"
#include "can_sdo.h"
}

namespace {
can_sdo req(can_sdo_kind k, uint16_t idx, uint8_t sub, uint8_t size = 0, uint32_t v = 0) {
  can_sdo s{};
  s.kind = k;
  s.index = idx;
  s.sub = sub;
  s.size = size;
  s.value = v;
  return s;
}
}  // namespace

TEST(CanSdo, UploadRequestBytes) {
  uint8_t b[8];
  can_sdo s = req(CAN_SDO_UPLOAD_REQ, 0x1018, 2);
  ASSERT_EQ(can_sdo_encode(&s, b), 0);
  const uint8_t want[8] = {0x40, 0x18, 0x10, 0x02, 0, 0, 0, 0};
  EXPECT_EQ(std::memcmp(b, want, 8), 0);
  can_sdo d;
  ASSERT_EQ(can_sdo_decode_request(b, 8, &d), 0);
  EXPECT_EQ(d.kind, CAN_SDO_UPLOAD_REQ);
  EXPECT_EQ(d.index, 0x1018);
  EXPECT_EQ(d.sub, 2);
}

TEST(CanSdo, ExpeditedDownloadCommandSpecifierDependsOnTheSize) {
  const uint8_t ccs[5] = {0, 0x2F, 0x2B, 0x27, 0x23};
  for (uint8_t n = 1; n <= 4; n++) {
    uint8_t b[8];
    can_sdo s = req(CAN_SDO_DOWNLOAD_REQ, 0x6060, 0, n, 0xA1B2C3D4u);
    ASSERT_EQ(can_sdo_encode(&s, b), 0);
    EXPECT_EQ(b[0], ccs[n]) << (int)n;
    can_sdo d;
    ASSERT_EQ(can_sdo_decode_request(b, 8, &d), 0);
    EXPECT_EQ(d.kind, CAN_SDO_DOWNLOAD_REQ);
    EXPECT_EQ(d.size, n);
    uint32_t mask = n == 4 ? 0xFFFFFFFFu : ((1u << (8 * n)) - 1u);
    EXPECT_EQ(d.value, 0xA1B2C3D4u & mask);
    for (int i = 4 + n; i < 8; i++) EXPECT_EQ(b[i], 0) << "unused bytes are 0";
  }
}

TEST(CanSdo, ResponsesAndAbort) {
  uint8_t b[8];
  can_sdo s = req(CAN_SDO_UPLOAD_RSP, 0x1000, 0, 4, CANP_DRIVE_DEVICE_TYPE);
  ASSERT_EQ(can_sdo_encode(&s, b), 0);
  EXPECT_EQ(b[0], 0x43);
  can_sdo d;
  ASSERT_EQ(can_sdo_decode_response(b, 8, &d), 0);
  EXPECT_EQ(d.kind, CAN_SDO_UPLOAD_RSP);
  EXPECT_EQ(d.value, CANP_DRIVE_DEVICE_TYPE);
  s = req(CAN_SDO_UPLOAD_RSP, 0x6061, 0, 1, 9);
  can_sdo_encode(&s, b);
  EXPECT_EQ(b[0], 0x4F);
  s = req(CAN_SDO_DOWNLOAD_RSP, 0x1017, 0);
  can_sdo_encode(&s, b);
  EXPECT_EQ(b[0], 0x60);
  can_sdo_decode_response(b, 8, &d);
  EXPECT_EQ(d.kind, CAN_SDO_DOWNLOAD_RSP);
  EXPECT_EQ(d.index, 0x1017);
  s = req(CAN_SDO_ABORT, 0x6060, 0);
  s.abort_code = CAN_SDO_ABORT_RANGE;
  can_sdo_encode(&s, b);
  const uint8_t want[8] = {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06};
  EXPECT_EQ(std::memcmp(b, want, 8), 0);
  can_sdo_decode_response(b, 8, &d);
  EXPECT_EQ(d.kind, CAN_SDO_ABORT);
  EXPECT_EQ(d.abort_code, 0x06090030u);
  EXPECT_STREQ(can_sdo_abort_text(d.abort_code), "value range of parameter exceeded");
}

TEST(CanSdo, RejectsShortFramesAndFlagsSegmentedTransfers) {
  uint8_t b[8] = {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0};
  can_sdo d;
  EXPECT_EQ(can_sdo_decode_request(b, 7, &d), -1);
  EXPECT_EQ(d.kind, CAN_SDO_INVALID);
  uint8_t seg[8] = {0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0};  // segmented upload response
  ASSERT_EQ(can_sdo_decode_response(seg, 8, &d), 0);
  EXPECT_EQ(d.kind, CAN_SDO_UNSUPPORTED);
  uint8_t dl[8] = {0x21, 0x08, 0x10, 0x00, 20, 0, 0, 0};  // segmented download initiate
  ASSERT_EQ(can_sdo_decode_request(dl, 8, &d), 0);
  EXPECT_EQ(d.kind, CAN_SDO_UNSUPPORTED);
  uint8_t bad[8] = {0xE0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(can_sdo_decode_request(bad, 8, &d), -1);
  can_sdo s = req(CAN_SDO_DOWNLOAD_REQ, 0x6060, 0, 5, 0);
  EXPECT_EQ(can_sdo_encode(&s, b), -1);
}

// ---- fault classification -----------------------------------------------------------

namespace {
can_msg errFrame(uint32_t cls, uint8_t ctrl = 0) {
  can_msg m{};
  m.flags = CAN_MSG_ERR;
  m.id = cls;
  m.len = 8;
  m.data[1] = ctrl;
  return m;
}
}  // namespace

TEST(CanFaultClassify, ErrorFramesBecomeBusEvents) {
  can_msg m = errFrame(CANF_ERR_BUSOFF);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)CAN_BUS_BUS_OFF);
  m = errFrame(CANF_ERR_RESTARTED);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)CAN_BUS_RESTARTED);
  m = errFrame(CANF_ERR_CRTL, CANF_CRTL_TX_PASSIVE);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)CAN_BUS_PASSIVE);
  m = errFrame(CANF_ERR_CRTL, CANF_CRTL_RX_PASSIVE | CANF_CRTL_RX_WARNING);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)(CAN_BUS_PASSIVE | CAN_BUS_WARNING));
  m = errFrame(CANF_ERR_CRTL, CANF_CRTL_ACTIVE);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)CAN_BUS_ACTIVE);
  m = errFrame(CANF_ERR_CRTL, CANF_CRTL_RX_OVERFLOW);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)CAN_BUS_OVERFLOW);
  m = errFrame(CANF_ERR_ACK | CANF_ERR_PROT);
  EXPECT_EQ(can_fault_classify(&m), (uint32_t)(CAN_BUS_NO_ACK | CAN_BUS_ERROR));
  can_msg data{};
  data.id = CANF_ERR_BUSOFF;  // a data frame with that id is no error frame
  EXPECT_EQ(can_fault_classify(&data), 0u);
  char buf[64];
  EXPECT_STREQ(can_bus_events_str(CAN_BUS_BUS_OFF | CAN_BUS_PASSIVE, buf, sizeof buf),
               "bus-off|error-passive");
  EXPECT_STREQ(can_bus_events_str(0, buf, sizeof buf), "none");
}

TEST(CanFaultClassify, EmcyCodesHaveNames) {
  EXPECT_STREQ(can_emcy_text(CANP_EMCY_RPDO_TIMEOUT), "RPDO timeout: set points missed, drive braked");
  EXPECT_STREQ(can_emcy_text(0x2310), "continuous over-current");
  EXPECT_STREQ(can_emcy_text(0x2399), "current");  // by its class
  EXPECT_STREQ(can_emcy_text(0xFF01), "brake fault");
}

TEST(CanFaultClassify, EveryCauseNamesTheNodeTheJointAndTheCause) {
  struct {
    can_fault_event e;
    const char *text;
  } cases[] = {
      {{CANF_TPDO_MISSING, 3, 0, 3, 0, 0}, "drive E1 (node 3): no TPDO for 3 cycles"},
      {{CANF_TPDO_STALE, 1, 0, 3, 0, 0}, "drive S1 (node 1): TPDO stale (answers an older SYNC) for 3 cycles"},
      {{CANF_HEARTBEAT_LOST, 5, 0, 262, 0, 0}, "drive W2 (node 5): heartbeat lost (none for 262 ms, consumer time 250 ms)"},
      {{CANF_NMT_STATE, 6, 0x7F, 0, 0, 0}, "drive W3 (node 6): NMT state pre-operational (0x7f), expected operational"},
      {{CANF_BOOTUP, 2, 0, 0, 0, 0}, "drive S2 (node 2): restarted (boot-up message)"},
      {{CANF_EMCY, 4, 0x4310, 0, 0, 0}, "drive W1 (node 4): EMCY 0x4310 drive over-temperature"},
      {{CANF_WATCHDOG, 4, 0x8250, 0, 0, 0}, "drive W1 (node 4): EMCY 0x8250 RPDO timeout: set points missed, drive braked"},
      {{CANF_DRIVE_FAULT, 2, 0, 0, 0, 0}, "drive S2 (node 2): statusword reports FAULT (no EMCY seen)"},
      {{CANF_TPDO_MISSING, 16, 0, 3, 0, 0}, "FT sensor (node 16): no TPDO for 3 cycles"},
      {{CANF_BUS_OFF, 0, 0, 0, 0, 0}, "bus: bus-off (CAN controller stopped)"},
      {{CANF_ERROR_PASSIVE, 0, 0, 0, 0, 0}, "bus: error-passive (error counters >= 128)"},
      {{CANF_TX_FAILED, 0, 0, 105, 0, 0}, "bus: frame could not be sent (errno 105)"},
      // an axis of the multi-axis device: node 1, the axis names the joint
      {{CANF_TPDO_STALE, 1, 0, 3, 0, 3}, "axis E1 (node 1, axis 3): TPDO stale (answers an older SYNC) for 3 cycles"},
      {{CANF_EMCY, 1, 0x2310, 0, 0, 6}, "axis W3 (node 1, axis 6): EMCY 0x2310 continuous over-current"},
  };
  for (const auto &c : cases) {
    char buf[160];
    can_fault_format(&c.e, buf, sizeof buf);
    EXPECT_STREQ(buf, c.text);
  }
  EXPECT_STREQ(can_node_name(3), "E1");
  EXPECT_STREQ(can_fault_cause_name(CANF_HEARTBEAT_LOST), "heartbeat lost");
}
