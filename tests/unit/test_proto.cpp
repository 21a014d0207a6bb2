// test_proto.cpp - the command protocol's codec (firmware/comm/proto.c,
// proto/commands.def): every MDL entry round trip through the host's
// encoder (by the MDL's type definition and field names) and the target's
// decoder, the golden byte vectors in tests/golden/, hand-computed packets,
// and the host-side guards against a target whose MDL differs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include "comm/cpm_wire.h"
#include "kin/kin_quat.h"
}

namespace {

std::string hex(const uint8_t *b, int n) {
  static const char *d = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < n; i++) {
    s += d[b[i] >> 4];
    s += d[b[i] & 15];
  }
  return s;
}

std::vector<uint8_t> unhex(const std::string &s) {
  std::vector<uint8_t> v;
  for (size_t i = 0; i + 1 < s.size(); i += 2) v.push_back(static_cast<uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
  return v;
}

std::vector<uint8_t> encode(const proto_entry *e, const proto_record &r) {
  std::vector<uint8_t> b(PROTO_PACKET_MAX);
  int n = proto_encode_record(e, &r, b.data(), b.size());
  EXPECT_GT(n, 0) << e->tag;
  b.resize(n > 0 ? static_cast<size_t>(n) : 0);
  return b;
}

// Element i of field f of a record, as a number.
double elem(const proto_field &f, const proto_record &r, int i) {
  const unsigned char *p = reinterpret_cast<const unsigned char *>(&r) + f.off;
  switch (f.store) {
  case PS_U8: return p[i];
  case PS_U32: { uint32_t x; std::memcpy(&x, p + 4 * i, 4); return x; }
  case PS_U64: { uint64_t x; std::memcpy(&x, p + 8 * i, 8); return static_cast<double>(x); }
  case PS_ENUM: { unsigned x; std::memcpy(&x, p + sizeof(unsigned) * i, sizeof x); return x; }
  default: { double x; std::memcpy(&x, p + 8 * i, 8); return x; }
  }
}

int count_of(const proto_field &f, const proto_record &r) {
  if (!f.var) return f.n;
  return reinterpret_cast<const unsigned char *>(&r)[f.count_off];
}

// The record's fields as named values, the way a host gives them.
struct Named {
  std::vector<std::vector<double>> store;
  std::vector<proto_named> v;
  std::string str;
};

Named named_of(const proto_entry *e, const proto_record &r) {
  Named n;
  n.store.resize(static_cast<size_t>(e->nfields));
  for (int k = 0; k < e->nfields; k++) {
    const proto_field &f = e->fields[k];
    if (f.wire == PW_STR) {
      n.str = reinterpret_cast<const char *>(&r) + f.off;
      continue;
    }
    for (int i = 0; i < count_of(f, r); i++) n.store[static_cast<size_t>(k)].push_back(elem(f, r, i));
  }
  for (int k = 0; k < e->nfields; k++) {
    const proto_field &f = e->fields[k];
    const auto &s = n.store[static_cast<size_t>(k)];
    n.v.push_back(proto_named{f.name, s.data(), static_cast<int>(s.size()), f.wire == PW_STR ? n.str.c_str() : nullptr});
  }
  return n;
}

proto_layout layout_of(const proto_entry *e) {
  char td[PROTO_TYPEDEF_MAX];
  EXPECT_EQ(proto_typedef_string(e, td, sizeof td), 0);
  proto_layout L;
  char why[200] = "";
  EXPECT_EQ(proto_layout_parse(td, &L, why, sizeof why), 0) << e->tag << ": " << why << " in " << td;
  return L;
}

void expect_same_fields(const proto_entry *e, const proto_record &a, const proto_record &b) {
  for (int k = 0; k < e->nfields; k++) {
    const proto_field &f = e->fields[k];
    if (f.wire == PW_STR) {
      EXPECT_STREQ(reinterpret_cast<const char *>(&a) + f.off, reinterpret_cast<const char *>(&b) + f.off) << e->tag;
      continue;
    }
    ASSERT_EQ(count_of(f, a), count_of(f, b)) << e->tag << "." << f.name;
    for (int i = 0; i < count_of(f, a); i++)
      EXPECT_EQ(elem(f, a, i), elem(f, b, i)) << e->tag << "." << f.name << "[" << i << "]";
  }
}

TEST(Proto, TableIsConsistent) {
  ASSERT_GT(proto_entry_count(), 30);
  std::map<int, std::string> ids;
  std::map<std::string, int> tags;
  int kinds[CMD__COUNT] = {0};
  for (int i = 0; i < proto_entry_count(); i++) {
    const proto_entry *e = proto_entry_at(i);
    EXPECT_TRUE(ids.emplace(e->id, e->tag).second) << "ID 0x" << std::hex << e->id << " twice";
    EXPECT_TRUE(tags.emplace(e->tag, e->id).second) << e->tag << " twice";
    EXPECT_EQ(proto_find_id(e->id), e);
    EXPECT_EQ(proto_find_tag(e->tag), e);
    if (e->cls == PC_COMMAND) {
      ASSERT_GT(e->kind, CMD_NONE);
      ASSERT_LT(e->kind, CMD__COUNT);
      kinds[e->kind]++;
      EXPECT_EQ(e->id, (e->kind << 8) | e->instance) << e->tag << ": IDs are (kind << 8) | instance";
      EXPECT_GE(proto_payload_size(e), 0) << e->tag;
      EXPECT_LE(proto_payload_size(e) + PROTO_HEADER_SIZE, PROTO_PACKET_MAX) << e->tag;
    } else if (e->cls == PC_ACK) {
      EXPECT_EQ(e->id, 0xF000 | e->kind);
    } else {
      EXPECT_EQ(e->id, 0xE000 | e->kind);
    }
  }
  // All of Table 4.1 is in the protocol.
  for (int k = CMD_ABORT; k < CMD__COUNT; k++) EXPECT_GE(kinds[k], 1) << cmd_name(static_cast<cmd_kind>(k));
  // The instances the thesis names (Fig. 4.2, 4.2.2.1).
  for (const char *t : {"PTP_Q", "PTP_QVA", "LIN_R", "LIN_RPY", "GET_JOINTS", "GET_TCP", "SET_TCP", "SET_IK",
                        "START_CFG", "INIT_CFG"})
    EXPECT_NE(proto_find_tag(t), nullptr) << t;
  for (int a = ACK_CMD_DONE; a <= ACK_INIT_DONE; a++) EXPECT_NE(proto_entry_of_ack(a), nullptr);
}

// Host encoder (MDL type definition, by field name) == target's compiled
// encoder, byte for byte; the target's decoder gives the values back.
TEST(Proto, EveryCommandInstanceRoundTrips) {
  int n = 0;
  for (int i = 0; i < proto_entry_count(); i++) {
    const proto_entry *e = proto_entry_at(i);
    if (e->cls != PC_COMMAND) continue;
    SCOPED_TRACE(e->tag);
    proto_record ex;
    proto_example(e, &ex);
    auto a = encode(e, ex);
    ASSERT_EQ(static_cast<int>(a.size()), PROTO_HEADER_SIZE + proto_payload_size(e));

    proto_layout L = layout_of(e);
    Named nv = named_of(e, ex);
    std::vector<uint8_t> b(PROTO_PACKET_MAX);
    char why[200] = "";
    int nb = proto_layout_encode(&L, e->id, nv.v.data(), static_cast<int>(nv.v.size()), b.data(), b.size(), why,
                                 sizeof why);
    ASSERT_GT(nb, 0) << why;
    b.resize(static_cast<size_t>(nb));
    EXPECT_EQ(hex(a.data(), static_cast<int>(a.size())), hex(b.data(), nb));

    command c;
    ASSERT_EQ(cpm_decode_command(a.data(), a.size(), &c, why, sizeof why), ERR_NONE) << why;
    EXPECT_EQ(c.kind, e->kind);
    EXPECT_EQ(c.instance, e->instance);
    EXPECT_EQ(cpm_entry_of_command(&c), e);
    proto_record got = ex;
    cpm_to_wire(&c, &got.cmd);
    if (!(e->kind == CMD_LIN && e->instance == 1)) expect_same_fields(e, ex, got);
    // What the instance implies.
    switch (e->kind) {
    case CMD_PTP: EXPECT_EQ(c.u.ptp.has_profile, e->instance ? 3 : 0); break;
    case CMD_GET: EXPECT_EQ(c.u.get.var, e->instance); break;
    case CMD_SET: EXPECT_EQ(c.u.set.var, e->instance); break;
    case CMD_LIN:
      if (e->instance == 1) {
        kin_mat3 R;
        kin_rpy_to_rot(ex.cmd.u.lin.rpy[0], ex.cmd.u.lin.rpy[1], ex.cmd.u.lin.rpy[2], &R);
        for (int k = 0; k < 9; k++) EXPECT_DOUBLE_EQ(c.u.lin.R[k], (&R.m[0][0])[k]);
        for (int k = 0; k < 3; k++) EXPECT_EQ(c.u.lin.p[k], ex.cmd.u.lin.p[k]);
      }
      break;
    case CMD_INIT:
      if (e->instance == 0) {
        EXPECT_TRUE(std::isnan(c.u.config.tcp[0]) && std::isnan(c.u.config.tool_mass));  // keep
        EXPECT_EQ(c.u.config.loops, 0);
      }
      break;
    default: break;
    }
    // And back: the target's own encoder of the decoded command.
    std::vector<uint8_t> again(PROTO_PACKET_MAX);
    int na = cpm_encode_command(&c, again.data(), again.size());
    ASSERT_GT(na, 0);
    if (e->kind == CMD_LIN && e->instance == 1) {
      command c2;
      ASSERT_EQ(cpm_decode_command(again.data(), static_cast<size_t>(na), &c2, why, sizeof why), ERR_NONE);
      for (int k = 0; k < 9; k++) EXPECT_NEAR(c2.u.lin.R[k], c.u.lin.R[k], 1e-12);
    } else {
      EXPECT_EQ(hex(again.data(), na), hex(a.data(), static_cast<int>(a.size())));
    }
    n++;
  }
  EXPECT_EQ(n, 28);  // SET_PATIENT and SET_POINTER added (issue 11)
}

TEST(Proto, EveryAckAndTelemetryPacketRoundTrips) {
  for (int i = 0; i < proto_entry_count(); i++) {
    const proto_entry *e = proto_entry_at(i);
    if (e->cls == PC_COMMAND) continue;
    SCOPED_TRACE(e->tag);
    proto_record ex;
    proto_example(e, &ex);
    auto a = encode(e, ex);
    proto_record back;
    const proto_entry *be = nullptr;
    char why[200] = "";
    ASSERT_EQ(proto_decode_record(a.data(), a.size(), &be, &back, why, sizeof why), ERR_NONE) << why;
    EXPECT_EQ(be, e);
    expect_same_fields(e, ex, back);
    // The target's encoders from the structs give the same bytes.
    std::vector<uint8_t> b(PROTO_PACKET_MAX);
    int nb = e->cls == PC_ACK ? (ex.ack.kind = static_cast<uint16_t>(e->kind), proto_encode_ack(&ex.ack, b.data(), b.size()))
                              : proto_encode_telemetry(e->kind, &ex.tel, b.data(), b.size());
    ASSERT_GT(nb, 0);
    EXPECT_EQ(hex(b.data(), nb), hex(a.data(), static_cast<int>(a.size())));
    // The host decodes by the MDL type definition, by name.
    proto_layout L = layout_of(e);
    proto_values v;
    ASSERT_EQ(proto_layout_decode(&L, e->id, a.data(), a.size(), &v, why, sizeof why), 0) << why;
    for (int k = 0; k < e->nfields; k++) {
      const proto_field &f = e->fields[k];
      if (f.wire == PW_STR) {
        EXPECT_STREQ(v.str, reinterpret_cast<const char *>(&ex) + f.off);
        continue;
      }
      int n = 0;
      const double *x = proto_values_get(&L, &v, f.name, &n);
      ASSERT_NE(x, nullptr) << f.name;
      ASSERT_EQ(n, count_of(f, ex));
      for (int j = 0; j < n; j++) EXPECT_EQ(x[j], elem(f, ex, j)) << f.name;
    }
    if (e->cls == PC_ACK) {
      ack ad;
      ASSERT_EQ(cpm_decode_ack(a.data(), a.size(), &ad), 0);
      EXPECT_EQ(ad.kind, e->kind);
      EXPECT_EQ(ad.seq, ex.ack.seq);
    } else {
      telemetry_sample s;
      int loop = -1;
      ASSERT_EQ(cpm_decode_telemetry(a.data(), a.size(), &loop, &s), 0);
      EXPECT_EQ(loop, e->kind);
      EXPECT_EQ(s.tick, ex.tel.tick);
    }
  }
}

TEST(Proto, GoldenVectorsMatchTheEncoder) {
  std::ifstream in(std::string(MODICAS_SOURCE_DIR) + "/tests/golden/protocol.golden");
  ASSERT_TRUE(in) << "tests/golden/protocol.golden missing";
  std::map<std::string, std::pair<int, std::string>> golden;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string tag, id, h;
    ss >> tag >> id >> h;
    golden[tag] = {std::stoi(id, nullptr, 16), h};
  }
  EXPECT_EQ(static_cast<int>(golden.size()), proto_entry_count());
  for (int i = 0; i < proto_entry_count(); i++) {
    const proto_entry *e = proto_entry_at(i);
    SCOPED_TRACE(e->tag);
    auto it = golden.find(e->tag);
    ASSERT_NE(it, golden.end());
    EXPECT_EQ(it->second.first, e->id);
    proto_record ex;
    proto_example(e, &ex);
    auto a = encode(e, ex);
    EXPECT_EQ(hex(a.data(), static_cast<int>(a.size())), it->second.second);
    // and the golden bytes decode to the example
    auto g = unhex(it->second.second);
    proto_record back;
    const proto_entry *be = nullptr;
    char why[200] = "";
    ASSERT_EQ(proto_decode_record(g.data(), g.size(), &be, &back, why, sizeof why), ERR_NONE) << why;
    expect_same_fields(e, ex, back);
  }
}

// Packets written out by hand from docs/protocol.md, independent of the codec.
TEST(Proto, HandWrittenPacketsFollowTheDocumentedLayout) {
  const uint16_t probe = 1;
  ASSERT_EQ(*reinterpret_cast<const uint8_t *>(&probe), 1) << "this test assumes a little-endian host";
  auto packet = [](uint16_t id, const std::vector<uint8_t> &payload) {
    std::vector<uint8_t> p;
    uint32_t n = static_cast<uint32_t>(payload.size());
    for (int i = 0; i < 4; i++) p.push_back(static_cast<uint8_t>(n >> (8 * i)));
    p.push_back(static_cast<uint8_t>(id & 0xff));
    p.push_back(static_cast<uint8_t>(id >> 8));
    p.insert(p.end(), payload.begin(), payload.end());
    return p;
  };
  auto f64 = [](std::vector<uint8_t> &out, double d) {
    uint8_t b[8];
    std::memcpy(b, &d, 8);
    out.insert(out.end(), b, b + 8);
  };
  // ABORT: six bytes, size 0, ID 0x0100.
  {
    command c{};
    c.kind = CMD_ABORT;
    uint8_t b[16];
    ASSERT_EQ(cpm_encode_command(&c, b, sizeof b), 6);
    EXPECT_EQ(hex(b, 6), "000000000001");
  }
  // PTP(q) to 0 30 90 0 60 0 deg.
  {
    command c{};
    c.kind = CMD_PTP;
    double q[6] = {0, 30, 90, 0, 60, 0};
    std::vector<uint8_t> pl;
    for (int i = 0; i < 6; i++) {
      c.u.ptp.q[i] = q[i] * M_PI / 180;
      f64(pl, c.u.ptp.q[i]);
    }
    auto want = packet(0x0900, pl);
    uint8_t b[128];
    int n = cpm_encode_command(&c, b, sizeof b);
    ASSERT_EQ(n, 54);
    EXPECT_EQ(hex(b, n), hex(want.data(), static_cast<int>(want.size())));
    EXPECT_EQ(hex(b, 6), "300000000009");
  }
  // CVEL in the TCP frame: six f64 then the frame byte.
  {
    command c{};
    c.kind = CMD_CVEL;
    std::vector<uint8_t> pl;
    for (int i = 0; i < 6; i++) {
      c.u.cvel.twist[i] = 0.01 * (i + 1);
      f64(pl, c.u.cvel.twist[i]);
    }
    c.u.cvel.frame = CMD_FRAME_TCP;
    pl.push_back(1);
    auto want = packet(0x0200, pl);
    uint8_t b[128];
    int n = cpm_encode_command(&c, b, sizeof b);
    EXPECT_EQ(hex(b, n), hex(want.data(), static_cast<int>(want.size())));
  }
  // CMD-FAIL: seq u32, cmd u16, tick u64, code u16, reason (u8 length + bytes).
  {
    ack a{};
    a.kind = ACK_CMD_FAIL;
    a.seq = 0x01020304;
    a.cmd = CMD_PTP;
    a.tick = 5;
    a.code = ERR_JOINT_LIMIT;
    std::strcpy(a.reason, "no");
    uint8_t b[256];
    int n = cpm_encode_ack(&a, b, sizeof b);
    std::vector<uint8_t> pl = {0x04, 0x03, 0x02, 0x01, 9, 0, 5, 0, 0, 0, 0, 0, 0, 0, 3, 0, 2, 'n', 'o'};
    auto want = packet(0xF002, pl);
    EXPECT_EQ(hex(b, n), hex(want.data(), static_cast<int>(want.size())));
  }
  // CMD-DONE of a GET with two values: the data is a u8 count, then f64s.
  {
    ack a{};
    a.kind = ACK_CMD_DONE;
    a.seq = 7;
    a.cmd = CMD_GET;
    a.tick = 1;
    a.ndata = 2;
    a.data[0] = 1.5;
    a.data[1] = -2.0;
    uint8_t b[256];
    int n = cpm_encode_ack(&a, b, sizeof b);
    std::vector<uint8_t> pl = {7, 0, 0, 0, 4, 0, 1, 0, 0, 0, 0, 0, 0, 0, 2};
    f64(pl, 1.5);
    f64(pl, -2.0);
    auto want = packet(0xF001, pl);
    EXPECT_EQ(hex(b, n), hex(want.data(), static_cast<int>(want.size())));
  }
}

// The host encodes from the MDL it received: a target whose type
// definition differs gives an error naming the field, never other bytes.
TEST(Proto, HostEncoderRefusesAnMdlItDoesNotMatch) {
  const double q[6] = {0, 0.1, 0.2, 0.3, 0.4, 0.5};
  const double v[6] = {1, 1, 1, 1, 1, 1};
  proto_named only_q[] = {{"q", q, 6, nullptr}};
  proto_named q5[] = {{"q", q, 5, nullptr}};
  proto_named extra[] = {{"q", q, 6, nullptr}, {"speed", v, 1, nullptr}};
  uint8_t buf[512];
  char why[200];
  proto_layout L;
  ASSERT_EQ(proto_layout_parse("q:f64[6]@rad,vmax:f64[6]@rad/s", &L, why, sizeof why), 0);
  EXPECT_LT(proto_layout_encode(&L, 0x0901, only_q, 1, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_NE(std::string(why).find("vmax"), std::string::npos) << why;
  ASSERT_EQ(proto_layout_parse("q:f64[6]@rad", &L, why, sizeof why), 0);
  EXPECT_LT(proto_layout_encode(&L, 0x0900, q5, 1, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_NE(std::string(why).find("6"), std::string::npos) << why;
  EXPECT_LT(proto_layout_encode(&L, 0x0900, extra, 2, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_NE(std::string(why).find("speed"), std::string::npos) << why;
  EXPECT_EQ(proto_layout_encode(&L, 0x0900, only_q, 1, buf, sizeof buf, why, sizeof why), 54);
  // integers must be integral and fit
  ASSERT_EQ(proto_layout_parse("frame:u8", &L, why, sizeof why), 0);
  const double half = 0.5, big = 256, neg = -1, ok = 255;
  proto_named f1[] = {{"frame", &half, 1, nullptr}};
  proto_named f2[] = {{"frame", &big, 1, nullptr}};
  proto_named f3[] = {{"frame", &neg, 1, nullptr}};
  proto_named f4[] = {{"frame", &ok, 1, nullptr}};
  EXPECT_LT(proto_layout_encode(&L, 0x0200, f1, 1, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_LT(proto_layout_encode(&L, 0x0200, f2, 1, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_LT(proto_layout_encode(&L, 0x0200, f3, 1, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_EQ(proto_layout_encode(&L, 0x0200, f4, 1, buf, sizeof buf, why, sizeof why), 7);
  // 2^64 does not fit a u64 (found by the fuzzer: it was converted unchecked)
  ASSERT_EQ(proto_layout_parse("tick:u64", &L, why, sizeof why), 0);
  const double two64 = 18446744073709551616.0, two53 = 9007199254740992.0;
  proto_named t1[] = {{"tick", &two64, 1, nullptr}};
  proto_named t2[] = {{"tick", &two53, 1, nullptr}};
  EXPECT_LT(proto_layout_encode(&L, 0xE000, t1, 1, buf, sizeof buf, why, sizeof why), 0);
  EXPECT_EQ(proto_layout_encode(&L, 0xE000, t2, 1, buf, sizeof buf, why, sizeof why), 14);
  // malformed type definitions
  for (const char *bad : {"q", "q:", "q:f65", "q:f64[0]", "q:f64[", "q:f64[6", "q:f64[6]x", "1q:f64", "q:f64,q:f64",
                          "s:str", "s:str[<=3],t:str[<=3]", "q:f64[<=300]", "q:f64[9999]", "q:f64,", ",q:f64"}) {
    proto_layout B;
    EXPECT_EQ(proto_layout_parse(bad, &B, why, sizeof why), -1) << "accepted '" << bad << "'";
  }
  ASSERT_EQ(proto_layout_parse("", &L, why, sizeof why), 0);
  EXPECT_EQ(L.nfields, 0);
}

// The decoder's structural refusals, each its own code (the CPM's state
// and plausibility refusals are in test_proto_cpm.cpp).
TEST(Proto, DecoderRefusesMalformedPackets) {
  command c;
  char why[200];
  uint8_t ok[64];
  command ptp{};
  ptp.kind = CMD_PTP;
  int n = cpm_encode_command(&ptp, ok, sizeof ok);
  ASSERT_EQ(n, 54);
  auto dec = [&](const std::vector<uint8_t> &p) {
    cmd_error rc = cpm_decode_command(p.data(), p.size(), &c, why, sizeof why);
    if (rc != ERR_NONE) {
      EXPECT_EQ(c.kind, CMD_NONE);
    }
    return rc;
  };
  std::vector<uint8_t> good(ok, ok + n);
  EXPECT_EQ(dec(good), ERR_NONE);
  EXPECT_EQ(dec({}), ERR_TRUNCATED);
  EXPECT_EQ(dec(std::vector<uint8_t>(good.begin(), good.begin() + 5)), ERR_TRUNCATED);
  std::vector<uint8_t> cut(good.begin(), good.end() - 8);  // size field still says 48
  EXPECT_EQ(dec(cut), ERR_SIZE_MISMATCH);
  std::vector<uint8_t> longer = good;
  longer.push_back(0);  // one byte more than the size field says
  EXPECT_EQ(dec(longer), ERR_SIZE_MISMATCH);
  std::vector<uint8_t> huge(PROTO_PACKET_MAX + 1, 0);
  EXPECT_EQ(dec(huge), ERR_OVERSIZED);
  std::vector<uint8_t> unknown = {0, 0, 0, 0, 0x77, 0x77};
  EXPECT_EQ(dec(unknown), ERR_UNKNOWN_ID);
  std::vector<uint8_t> ack_id = {0, 0, 0, 0, 0x01, 0xF0};  // an ack is not a command
  EXPECT_EQ(dec(ack_id), ERR_UNKNOWN_ID);
  std::vector<uint8_t> short_pl = {40, 0, 0, 0, 0x00, 0x09};  // consistent size, too short for PTP_Q
  short_pl.resize(46, 0);
  EXPECT_EQ(dec(short_pl), ERR_TRUNCATED);
  std::vector<uint8_t> long_pl = {56, 0, 0, 0, 0x00, 0x09};
  long_pl.resize(62, 0);
  EXPECT_EQ(dec(long_pl), ERR_OVERSIZED);
  for (double bad : {NAN, INFINITY, -INFINITY}) {
    std::vector<uint8_t> p = good;
    std::memcpy(p.data() + 6 + 8 * 3, &bad, 8);
    EXPECT_EQ(dec(p), ERR_NOT_FINITE);
  }
  // integer fields outside their range
  command u{};
  u.kind = CMD_UNLOCK;
  uint8_t b[256];
  n = cpm_encode_command(&u, b, sizeof b);
  b[6 + 2] = 2;
  EXPECT_EQ(cpm_decode_command(b, static_cast<size_t>(n), &c, why, sizeof why), ERR_OUT_OF_RANGE);
  command cv{};
  cv.kind = CMD_CVEL;
  n = cpm_encode_command(&cv, b, sizeof b);
  b[n - 1] = 7;  // frame
  EXPECT_EQ(cpm_decode_command(b, static_cast<size_t>(n), &c, why, sizeof why), ERR_OUT_OF_RANGE);
  // INIT_CFG: all-NaN keeps; a half-NaN field is not finite.
  command ic{};
  ic.kind = CMD_INIT;
  for (double &x : ic.u.config.tcp) x = NAN;
  ic.u.config.tool_mass = 1.0;
  for (double &x : ic.u.config.tool_com) x = NAN;
  n = cpm_encode_command(&ic, b, sizeof b);
  ASSERT_GT(n, 0);
  ASSERT_EQ(cpm_decode_command(b, static_cast<size_t>(n), &c, why, sizeof why), ERR_NONE) << why;
  EXPECT_EQ(c.instance, 1);
  EXPECT_TRUE(std::isnan(c.u.config.tcp[0]));
  EXPECT_EQ(c.u.config.tool_mass, 1.0);
  ic.u.config.tool_com[0] = 0.01;
  n = cpm_encode_command(&ic, b, sizeof b);
  EXPECT_EQ(cpm_decode_command(b, static_cast<size_t>(n), &c, why, sizeof why), ERR_NOT_FINITE);
}

}  // namespace
