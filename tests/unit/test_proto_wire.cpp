// test_proto_wire.cpp - libmodicas_proto against the firmware (issue 12, 1):
// the names of proto/names.def against the firmware's own name functions,
// the CPM's translation (firmware/comm/cpm_wire.h) both ways, and the one
// text parser (proto/proto_text.h): its fixture classes against the
// firmware's vf_spec_* helpers and its roll-pitch-yaw against kin, bit for
// bit (the two are separate code; the firmware's is the oracle).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

extern "C" {
#include "comm/cpm_wire.h"
#include "control/tcl_rob.h"
#include "core/command.h"
#include "kin/kin_quat.h"
#include "proto_text.h"
#include "vf/vf_spec.h"
}

namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ProtoWire, NamesAgreeWithTheFirmware) {
  for (int k = 0; k < CMD__COUNT; k++)
    EXPECT_STREQ(proto_cmd_name(k), cmd_name(static_cast<cmd_kind>(k))) << k;
  for (int s = 0; s < SYS__COUNT; s++)
    EXPECT_STREQ(proto_state_name(s), sys_state_name(static_cast<sys_state>(s))) << s;
  for (int s = 0; s < ROB__COUNT; s++)
    EXPECT_STREQ(proto_substate_name(s), rob_substate_name(static_cast<rob_substate>(s))) << s;
  for (int e = 0; e <= ERR_OUT_OF_RANGE; e++)
    EXPECT_STREQ(proto_error_name(e), cmd_error_name(static_cast<cmd_error>(e))) << e;
  // Outside the tables: "?" on both sides.
  EXPECT_STREQ(proto_cmd_name(CMD__COUNT), "?");
  EXPECT_STREQ(proto_state_name(SYS__COUNT), "?");
  EXPECT_STREQ(proto_substate_name(ROB__COUNT), "?");
  EXPECT_STREQ(proto_error_name(ERR_OUT_OF_RANGE + 1), "?");
  EXPECT_STREQ(proto_error_name(-1), "?");
  // The acknowledgements as docs/protocol.md spells them.
  EXPECT_STREQ(proto_ack_name(ACK_CMD_DONE), "CMD-DONE");
  EXPECT_STREQ(proto_ack_name(ACK_CMD_FAIL), "CMD-FAIL");
  EXPECT_STREQ(proto_ack_name(ACK_TSK_DONE), "TSK-DONE");
  EXPECT_STREQ(proto_ack_name(ACK_INIT_DONE), "INIT-DONE");
  EXPECT_STREQ(proto_ack_name(0), "?");
  // Reverse look-ups, case-insensitive.
  EXPECT_EQ(proto_cmd_from_name("ptp"), CMD_PTP);
  EXPECT_EQ(proto_cmd_from_name("UNLOCK"), CMD_UNLOCK);
  EXPECT_EQ(proto_cmd_from_name("nope"), -1);
  EXPECT_EQ(proto_var_from_name("Timing"), VAR_TIMING);
  EXPECT_EQ(proto_var_from_name(nullptr), -1);
}

proto_command parse(const std::string &line) {
  proto_command w;
  char err[256] = "";
  EXPECT_EQ(proto_text_command(line.c_str(), &w, err, sizeof err), 0) << line << ": " << err;
  return w;
}

command parse_fw(const std::string &line) {
  command c;
  proto_command w = parse(line);
  cpm_from_wire(&w, &c);
  return c;
}

void expect_same_spec(const vf_spec &a, const vf_spec &b, const std::string &what) {
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << what << ": the text parser's fixture differs from vf_spec_*";
}

TEST(ProtoText, FixtureClassesAreTheFirmwaresBitForBit) {
  // at= pose, mm and deg, as docs/scenario.md writes it.
  const double at[6] = {120, -35.5, 610, 10, -20, 33};
  kin_pose T;
  kin_pose_from_xyz_rpy(at[0] * 1e-3, at[1] * 1e-3, at[2] * 1e-3, at[3] * kDeg, at[4] * kDeg, at[5] * kDeg, &T);
  const std::string ats = "at=120,-35.5,610,10,-20,33";
  double l[3] = {0, 0.6, 0.8}, l2[3] = {1, 0, 0}, a[3] = {0, 0, 1}, a2[3] = {0, 1, 0};
  vf_spec want;

  vf_spec_target(&want, &T);
  expect_same_spec(parse_fw("GVF target " + ats).u.gvf, want, "target");

  vf_spec_axis(&want, &T, l, 40 * 1e-3, 0.2 * (40 * 1e-3));
  expect_same_spec(parse_fw("GVF axis l=0,3,4 r=40 " + ats).u.gvf, want, "axis");

  vf_spec_rot_axis(&want, &T, a, 30 * kDeg, 5 * kDeg);
  expect_same_spec(parse_fw("GVF rotaxis a=0,0,2 rur=30 muur=5 " + ats).u.gvf, want, "rotaxis");

  vf_spec_plane_circle(&want, &T, l, l2, 50 * 1e-3, 10 * 1e-3);
  expect_same_spec(parse_fw("GVF plane l=0,3,4 l2=1,0,0 r=50 mu=10 " + ats).u.gvf, want, "plane");

  vf_spec_plane_square(&want, &T, l, l2, 50 * 1e-3, 30 * 1e-3, 10 * 1e-3);
  expect_same_spec(parse_fw("GVF square l=0,3,4 l2=1,0,0 r=50 r2=30 mu=10 " + ats).u.gvf, want, "square");

  vf_spec_rot_two_axes(&want, &T, a, a2, 20 * kDeg, 4 * kDeg);
  expect_same_spec(parse_fw("GVF rot2 a=0,0,1 a2=0,1,0 rur=20 " + ats).u.gvf, want, "rot2");

  vf_spec_tube(&want, &T, l, 2 * 1e-3, 0.2 * (2 * 1e-3), 60 * 1e-3, 0.2 * (60 * 1e-3));
  expect_same_spec(parse_fw("GVF tube l=0,3,4 rv=2 r=60 " + ats).u.gvf, want, "tube");

  vf_spec_cone(&want, &T, l, 25 * kDeg, 3 * 1e-3);
  expect_same_spec(parse_fw("GVF cone l=0,3,4 phi=25 muv=3 " + ats).u.gvf, want, "cone");

  // the edge's arithmetic: mm * 1e-3 (not the nearest double of 0.52)
  const double pts[3][3] = {{500 * 1e-3, 0 * 1e-3, 400 * 1e-3},
                            {520 * 1e-3, 10 * 1e-3, 380 * 1e-3},
                            {550 * 1e-3, 30 * 1e-3, 350 * 1e-3}};
  vf_spec_spline(&want, &T.R, pts, 3, 4 * 1e-3);
  expect_same_spec(parse_fw("GVF spline pts=500,0,400;520,10,380;550,30,350 mu=4 " + ats).u.gvf, want, "spline");

  vf_spec_free(&want);
  want.flags |= VF_F_TARGET_AT_TCP;
  expect_same_spec(parse_fw("GVF free").u.gvf, want, "free");

  // The options after the class.
  vf_spec_axis(&want, &T, l, 0, 0);
  want.frame = VF_FRAME_TCP;
  want.comp = VF_COMP_NONE;
  want.ik = VF_IK_ADJOINT;
  want.k_d = 0.5;
  want.k_v[0] = 7;
  want.k_v[1] = 8;
  want.e_thr[0] = 3 * 1e-3;
  want.e_thr[1] = 4 * kDeg;
  for (int i = 0; i < 6; i++) want.c_u[i] = 0.5, want.c_v[i] = 0.25;
  expect_same_spec(
      parse_fw("GVF axis l=0,3,4 frame=tcp comp=none ik=adjoint kd=0.5 kv=7,8 thr=3,4 cu=0.5 cv=0.25 " + ats).u.gvf,
      want, "options");
}

TEST(ProtoText, LinKeepsItsAnglesAndTheCpmMakesTheFirmwaresMatrix) {
  proto_command w = parse("LIN 500 -100 300 10 20 -30 wait");
  EXPECT_EQ(w.kind, PROTO_CMD_LIN);
  EXPECT_EQ(w.instance, 1);
  EXPECT_EQ(w.wait, 1);
  EXPECT_EQ(w.u.lin.rpy[0], 10 * kDeg);
  EXPECT_EQ(w.u.lin.rpy[2], -30 * kDeg);
  command c;
  cpm_from_wire(&w, &c);
  kin_mat3 R;
  kin_rpy_to_rot(10 * kDeg, 20 * kDeg, -30 * kDeg, &R);
  EXPECT_EQ(std::memcmp(c.u.lin.R, R.m, sizeof R.m), 0);
  EXPECT_EQ(c.u.lin.p[0], 0.5);
  // LINR: the matrix as given.
  proto_command r = parse("LINR 500 0 300 1 0 0 0 -1 0 0 0 -1");
  EXPECT_EQ(r.instance, 0);
  EXPECT_EQ(r.u.lin.R[4], -1.0);
}

TEST(ProtoText, SyntaxErrorsNameTheProblem) {
  proto_command w;
  char err[256];
  EXPECT_NE(proto_text_command("PTP 1 2 3", &w, err, sizeof err), 0);
  EXPECT_NE(std::string(err).find("PTP needs 6 numbers"), std::string::npos) << err;
  EXPECT_NE(proto_text_command("FLY", &w, err, sizeof err), 0);
  EXPECT_NE(std::string(err).find("unknown command"), std::string::npos) << err;
  EXPECT_NE(proto_text_command("PTP 0 0 0 0 0 0 vmax=10", &w, err, sizeof err), 0);
  EXPECT_NE(proto_text_command("GVF axis bogus=1", &w, err, sizeof err), 0);
  EXPECT_NE(proto_text_command("SET hand switch 2", &w, err, sizeof err), 0);
}

TEST(ProtoText, HandWords) {
  char buf[] = "HAND wrench 1 2 3 0.1 0.2 0.3 extra";
  char *words[PROTO_TEXT_MAX_WORDS];
  int n = proto_text_split(buf, words, PROTO_TEXT_MAX_WORDS);
  ASSERT_EQ(n, 9);
  proto_text_hand h;
  int next = 0;
  char err[128];
  ASSERT_EQ(proto_text_hand_words(words, n, 1, &h, &next, err, sizeof err), 0) << err;
  EXPECT_EQ(h.wrench_on, 1);
  EXPECT_EQ(h.switch_pressed, 1);
  EXPECT_EQ(h.wrench[5], 0.3);
  EXPECT_EQ(next, 8);
}

// Every example record of the table: firmware command -> wire -> firmware
// command is the identity on what the entry carries (the bytes agree).
TEST(CpmWire, CommandsCrossTheTranslationUnchanged) {
  int n = 0;
  for (int i = 0; i < proto_entry_count(); i++) {
    const proto_entry *e = proto_entry_at(i);
    if (e->cls != PC_COMMAND) continue;
    proto_record ex;
    proto_example(e, &ex);
    ex.cmd.kind = static_cast<uint16_t>(e->kind);
    ex.cmd.instance = e->instance;
    if (e->kind == PROTO_CMD_PTP) ex.cmd.u.ptp.has_profile = e->instance ? 3 : 0;
    if (e->kind == PROTO_CMD_GET) ex.cmd.u.get.var = static_cast<uint8_t>(e->instance);
    if (e->kind == PROTO_CMD_SET) ex.cmd.u.set.var = static_cast<uint8_t>(e->instance);
    uint8_t a[PROTO_PACKET_MAX], b[PROTO_PACKET_MAX];
    int na = proto_encode_command(&ex.cmd, a, sizeof a);
    ASSERT_GT(na, 0) << e->tag;
    command c;
    char why[200] = "";
    ASSERT_EQ(cpm_decode_command(a, static_cast<size_t>(na), &c, why, sizeof why), ERR_NONE) << e->tag << why;
    EXPECT_EQ(static_cast<int>(c.kind), e->kind) << e->tag;
    int nb = cpm_encode_command(&c, b, sizeof b);
    ASSERT_EQ(nb, na) << e->tag;
    if (e->kind == PROTO_CMD_LIN && e->instance == 1) {
      // roll-pitch-yaw -> matrix -> roll-pitch-yaw: the same rotation to
      // rounding (the angles may be another triple of it: pitch > 90 deg)
      proto_command w;
      ASSERT_EQ(proto_decode_command(b, static_cast<size_t>(nb), &w, why, sizeof why), PROTO_ERR_NONE);
      kin_mat3 R1, R2;
      kin_rpy_to_rot(w.u.lin.rpy[0], w.u.lin.rpy[1], w.u.lin.rpy[2], &R1);
      kin_rpy_to_rot(ex.cmd.u.lin.rpy[0], ex.cmd.u.lin.rpy[1], ex.cmd.u.lin.rpy[2], &R2);
      for (int k = 0; k < 9; k++) EXPECT_NEAR((&R1.m[0][0])[k], (&R2.m[0][0])[k], 1e-12) << k;
    } else {
      EXPECT_EQ(std::memcmp(a, b, static_cast<size_t>(na)), 0) << e->tag;
    }
    n++;
  }
  EXPECT_EQ(n, 28);  // SET_PATIENT and SET_POINTER added (issue 11)
}

TEST(CpmWire, AcksAndTelemetryCrossUnchanged) {
  ack a{};
  a.kind = ACK_CMD_FAIL;
  a.cmd = CMD_PTP;
  a.seq = 77;
  a.host = 5;
  a.code = ERR_JOINT_LIMIT;
  a.tick = 123456789012ull;
  a.ndata = 2;
  a.data[0] = 1.5;
  a.data[1] = -2.25;
  std::snprintf(a.reason, sizeof a.reason, "joint 3 beyond its limit");
  proto_ack w;
  cpm_ack_to_wire(&a, &w);
  EXPECT_EQ(w.kind, PROTO_ACK_CMD_FAIL);
  EXPECT_EQ(w.code, static_cast<uint32_t>(PROTO_ERR_JOINT_LIMIT));
  ack back;
  cpm_ack_from_wire(&w, &back);
  EXPECT_EQ(std::memcmp(&a, &back, sizeof a), 0);

  telemetry_sample s{};
  s.tick = 42;
  s.t = 0.042;
  s.state = SYS_RUNNING;
  s.substate = ROB_GVF;
  for (int i = 0; i < 6; i++) s.q[i] = 0.1 * i, s.wrench_sensor[i] = -i;
  s.tcp_q[0] = 1;
  s.faults = 0x5;
  s.gvf_comp = 0x21;
  s.switches = 3;
  proto_telemetry tw;
  cpm_tel_to_wire(&s, &tw);
  EXPECT_EQ(tw.substate, PROTO_SUB_GVF);
  EXPECT_EQ(tw.q[5], 0.5);
  telemetry_sample sb;
  cpm_tel_from_wire(&tw, &sb);
  EXPECT_EQ(std::memcmp(&s, &sb, sizeof s), 0);
}

}  // namespace
