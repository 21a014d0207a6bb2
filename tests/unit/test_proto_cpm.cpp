// test_proto_cpm.cpp - the malformed-packet corpus against the real network
// path of the CPM (cpm_handle_packet: decoder + state + owner +
// plausibility) on a real runtime (the `ideal` HAL): every case is refused
// with its own CMD-FAIL code, and nothing changes - not the state the cycle
// publishes, not the command queue, not the parser's parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

extern "C" {
#include "comm/cpm.h"
#include "comm/cpm_packet.h"
#include "comm/cpm_wire.h"
#include "core/config.h"
#include "core/scenario.h"
#include "core/runtime.h"
}

namespace {

constexpr uint32_t kOwner = 7, kOther = 8;

struct Target {
  std::unique_ptr<modicas_runtime> rt{new modicas_runtime};
  cpm parser;
  uint32_t seq = 100;

  Target() {
    modicas_config cfg;
    config_defaults(&cfg);
    std::strcpy(cfg.hal, "ideal");
    char err[256];
    EXPECT_EQ(runtime_open(rt.get(), &cfg, err, sizeof err), 0) << err;
    cpm_init(&parser, rt.get());
  }
  ~Target() { runtime_close(rt.get()); }

  // One cycle, then the plant steps by one period (as the sim executive does).
  void cycle() {
    runtime_cycle(rt.get());
    if (rt->hal->caps & HAL_CAP_SIM) hal_sim_step(rt->hal, rt->dt);
  }

  std::vector<uint8_t> pkt(const command &c) {
    std::vector<uint8_t> b(PROTO_PACKET_MAX);
    int n = cpm_encode_command(&c, b.data(), b.size());
    EXPECT_GT(n, 0);
    b.resize(static_cast<size_t>(n));
    return b;
  }
  cmd_error send(const std::vector<uint8_t> &p, uint32_t host = kOwner, uint8_t flags = 0, ack *fail = nullptr) {
    ack f;
    return cpm_handle_packet(&parser, p.data(), p.size(), host, ++seq, flags, fail ? fail : &f, nullptr);
  }
  // Hands a good command over and lets the cycle take it.
  void accept(const command &c) {
    ack f;
    ASSERT_EQ(send(pkt(c), kOwner, 0, &f), ERR_NONE) << f.reason;
    for (int i = 0; i < 3; i++) cycle();
    ack a;
    while (runtime_pop_ack(rt.get(), &a)) ASSERT_NE(a.kind, ACK_CMD_FAIL) << a.reason;
    telemetry_sample s;
    while (runtime_pop_telemetry(rt.get(), &s)) {
    }
  }
  void to_running() {
    command c{};
    c.kind = CMD_INIT;
    for (double &x : c.u.config.tcp) x = NAN;
    c.u.config.tool_mass = NAN;
    for (double &x : c.u.config.tool_com) x = NAN;
    accept(c);
    ASSERT_EQ(rt->state, SYS_WAIT);
    c = command{};
    c.kind = CMD_START;
    accept(c);
    c = command{};
    c.kind = CMD_UNLOCK;
    std::memset(c.u.unlock.release, 1, 6);
    accept(c);
    ASSERT_EQ(rt->state, SYS_RUNNING);
  }
};

struct Case {
  std::string name;
  std::vector<uint8_t> packet;
  cmd_error want;
  uint32_t host = kOwner;
  uint8_t flags = 0;
};

// Every case against one target; asserts that nothing changed.
void run_cases(Target &t, const std::vector<Case> &cases) {
  for (const auto &c : cases) {
    SCOPED_TRACE(c.name);
    runtime_snapshot before, after;
    runtime_snapshot_read(t.rt.get(), &before);
    ctl_params p_before = t.parser.p;
    uint32_t q_before = spsc_count(&t.rt->cmd_q);
    uint64_t accepted = t.parser.accepted;
    ack fail;
    cmd_error rc = t.send(c.packet, c.host, c.flags, &fail);
    EXPECT_EQ(rc, c.want) << cmd_error_name(rc) << ": " << fail.reason;
    EXPECT_EQ(fail.kind, ACK_CMD_FAIL);
    EXPECT_EQ(fail.code, c.want);
    EXPECT_EQ(fail.seq, t.seq);
    EXPECT_GT(std::strlen(fail.reason), 0u);
    runtime_snapshot_read(t.rt.get(), &after);
    EXPECT_EQ(std::memcmp(&before, &after, sizeof before), 0) << "the published state changed";
    EXPECT_EQ(std::memcmp(&p_before, &t.parser.p, sizeof p_before), 0) << "the parser's parameters changed";
    EXPECT_EQ(spsc_count(&t.rt->cmd_q), q_before) << "something reached the command queue";
    EXPECT_EQ(t.parser.accepted, accepted);
  }
  // The cycle still runs as before and the queue holds nothing for it.
  t.cycle();
  ack a;
  while (runtime_pop_ack(t.rt.get(), &a)) EXPECT_NE(a.kind, ACK_CMD_DONE) << "a refused command was taken";
}

std::vector<uint8_t> with_payload(uint16_t id, std::vector<uint8_t> pl) {
  std::vector<uint8_t> p;
  uint32_t n = static_cast<uint32_t>(pl.size());
  for (int i = 0; i < 4; i++) p.push_back(static_cast<uint8_t>(n >> (8 * i)));
  p.push_back(static_cast<uint8_t>(id & 0xff));
  p.push_back(static_cast<uint8_t>(id >> 8));
  p.insert(p.end(), pl.begin(), pl.end());
  return p;
}

std::vector<uint8_t> poke_f64(std::vector<uint8_t> p, size_t index, double v) {
  std::memcpy(p.data() + PROTO_HEADER_SIZE + 8 * index, &v, 8);
  return p;
}

TEST(ProtoCpm, MalformedPacketsInConfiguration) {
  Target t;
  ASSERT_EQ(t.rt->state, SYS_CONFIG);
  command ptp{};
  ptp.kind = CMD_PTP;
  auto good = t.pkt(ptp);
  auto cut = good;
  cut.resize(cut.size() - 1);
  auto extra = good;
  extra.push_back(0);
  command start{};
  start.kind = CMD_START;
  command init{};
  init.kind = CMD_INIT;
  for (double &x : init.u.config.tcp) x = NAN;
  init.u.config.tool_mass = 30.0;  // above 20 kg
  for (double &x : init.u.config.tool_com) x = NAN;
  command init_half = init;
  init_half.u.config.tool_mass = NAN;
  init_half.u.config.tcp[0] = 0.01;  // tcp_p given, tcp_rpy all NaN: not finite
  run_cases(t, {
                   {"empty", {}, ERR_TRUNCATED},
                   {"shorter than the header", {1, 0, 0}, ERR_TRUNCATED},
                   {"oversized", std::vector<uint8_t>(PROTO_PACKET_MAX + 10, 0), ERR_OVERSIZED},
                   {"size field larger than the bytes", cut, ERR_SIZE_MISMATCH},
                   {"size field smaller than the bytes", extra, ERR_SIZE_MISMATCH},
                   {"unknown ID", with_payload(0x7777, {}), ERR_UNKNOWN_ID},
                   {"an ack ID", with_payload(0xF001, {}), ERR_UNKNOWN_ID},
                   {"PTP_Q payload too short", with_payload(0x0900, std::vector<uint8_t>(40, 0)), ERR_TRUNCATED},
                   {"PTP_Q payload too long", with_payload(0x0900, std::vector<uint8_t>(56, 0)), ERR_OVERSIZED},
                   {"NaN", poke_f64(good, 2, NAN), ERR_NOT_FINITE},
                   {"Inf", poke_f64(good, 4, -INFINITY), ERR_NOT_FINITE},
                   {"unknown flag bits", t.pkt(init), ERR_OUT_OF_RANGE, kOwner, 0x80},
                   {"host id 0", t.pkt(init), ERR_BAD_ARGUMENT, 0},
                   {"START before INIT", t.pkt(start), ERR_WRONG_STATE},
                   {"PTP before INIT", good, ERR_WRONG_STATE},
                   {"INIT with a 30 kg tool", t.pkt(init), ERR_BAD_ARGUMENT},
                   {"INIT with half a TCP", t.pkt(init_half), ERR_NOT_FINITE},
               });
  EXPECT_EQ(t.rt->state, SYS_CONFIG);
  EXPECT_EQ(t.rt->owner, 0u);
}

TEST(ProtoCpm, MalformedAndImplausibleCommandsInRunning) {
  Target t;
  t.to_running();
  command ptp{};
  ptp.kind = CMD_PTP;
  ptp.u.ptp.q[1] = 0.5;
  ptp.u.ptp.q[2] = 1.5;
  ptp.u.ptp.q[4] = 1.0;
  command far = ptp;
  far.u.ptp.q[0] = 3.2;  // beyond 177 deg
  command fast = ptp;
  fast.u.ptp.has_profile = 3;
  for (int i = 0; i < 6; i++) {
    fast.u.ptp.vmax[i] = 0.1;
    fast.u.ptp.amax[i] = 0.1;
  }
  fast.u.ptp.vmax[3] = 50.0;  // rad/s, far above the hard limit
  command jv{};
  jv.kind = CMD_JVEL;
  jv.u.jvel.qd[0] = 3.0;  // rad/s, above 30 deg/s
  command lin{};
  lin.kind = CMD_LIN;
  lin.u.lin.p[1] = 0.6;
  lin.u.lin.p[2] = 0.3;
  for (int i = 0; i < 9; i++) lin.u.lin.R[i] = 0.5;  // not a rotation
  command lin_far{};
  lin_far.kind = CMD_LIN;
  lin_far.u.lin.p[0] = 5.0;  // 5 m away
  lin_far.u.lin.R[0] = 1;
  lin_far.u.lin.R[4] = -1;
  lin_far.u.lin.R[8] = -1;
  command unlock{};
  unlock.kind = CMD_UNLOCK;
  auto unlock_bad = t.pkt(unlock);
  unlock_bad[PROTO_HEADER_SIZE + 3] = 9;
  command setik{};
  setik.kind = CMD_SET;
  setik.u.set.var = VAR_IK;
  auto setik_bad = t.pkt(setik);
  setik_bad[PROTO_HEADER_SIZE] = 5;
  command init{};
  init.kind = CMD_INIT;
  for (double &x : init.u.config.tcp) x = NAN;
  init.u.config.tool_mass = NAN;
  for (double &x : init.u.config.tool_com) x = NAN;
  command stop{};
  stop.kind = CMD_STOP;
  run_cases(t, {
                   {"joint target beyond its limit", t.pkt(far), ERR_JOINT_LIMIT},
                   {"PTP profile above the hard limit", t.pkt(fast), ERR_VEL_LIMIT},
                   {"JVEL above the hard limit", t.pkt(jv), ERR_VEL_LIMIT},
                   {"LIN to a matrix that is not a rotation", t.pkt(lin), ERR_BAD_ARGUMENT},
                   {"LIN outside the workspace", t.pkt(lin_far), ERR_WORKSPACE},
                   {"UNLOCK with a 9", unlock_bad, ERR_OUT_OF_RANGE},
                   {"SET_IK 5", setik_bad, ERR_OUT_OF_RANGE},
                   {"INIT while running", t.pkt(init), ERR_WRONG_STATE},
                   {"STOP from another host", t.pkt(stop), ERR_NOT_OWNER, kOther},
                   {"PTP from another host", t.pkt(ptp), ERR_NOT_OWNER, kOther},
               });
  EXPECT_EQ(t.rt->state, SYS_RUNNING);
  EXPECT_EQ(t.rt->owner, kOwner);
  // ... and the same PTP from the owner is taken.
  ack f;
  EXPECT_EQ(t.send(t.pkt(ptp), kOwner, PROTO_FLAG_WAIT, &f), ERR_NONE) << f.reason;
  command got;
  auto again = t.pkt(ptp);
  EXPECT_EQ(cpm_handle_packet(&t.parser, again.data(), again.size(), kOwner, 5, PROTO_FLAG_WAIT, &f, &got), ERR_NONE);
  EXPECT_EQ(got.wait, 1);
  EXPECT_EQ(got.host, kOwner);
  EXPECT_EQ(got.seq, 5u);
}

// The comm side's host-lost signal: a fault in RUNNING (ramp, then WAIT),
// only for the owner, nothing in WAIT.
TEST(ProtoCpm, HostLostIsAFaultOnlyForTheOwnerInRunning) {
  Target t;
  t.to_running();
  command lost{};
  lost.kind = CMD_INTERNAL_HOST_LOST;
  lost.host = kOther;
  ASSERT_TRUE(runtime_submit(t.rt.get(), &lost));
  t.cycle();
  EXPECT_EQ(t.rt->faults, 0u) << "another host's loss is not a fault";
  lost.host = kOwner;
  ASSERT_TRUE(runtime_submit(t.rt.get(), &lost));
  t.cycle();
  EXPECT_TRUE(t.rt->faults & FAULT_HOST_LOST);
  for (int i = 0; i < 2000 && t.rt->state == SYS_RUNNING; i++) t.cycle();
  EXPECT_EQ(t.rt->state, SYS_WAIT);
  bool told = false;
  ack a;
  while (runtime_pop_ack(t.rt.get(), &a))
    if (a.kind == ACK_CMD_FAIL && a.seq == 0 && a.code == ERR_FAULT_ACTIVE) told = true;
  EXPECT_TRUE(told) << "hosts are told by an unsolicited CMD-FAIL";
}

// START with a configuration switches the task loops (START_CFG).
TEST(ProtoCpm, StartWithAConfigurationSetsTheLoops) {
  Target t;
  command c{};
  c.kind = CMD_INIT;
  for (double &x : c.u.config.tcp) x = NAN;
  c.u.config.tool_mass = NAN;
  for (double &x : c.u.config.tool_com) x = NAN;
  t.accept(c);
  ASSERT_TRUE(t.rt->task[TASK_HPL_FTS].enabled);
  std::vector<uint8_t> p = with_payload(0x0C01, {1});  // TCL-ROB only
  ack f;
  ASSERT_EQ(t.send(p, kOwner, 0, &f), ERR_NONE) << f.reason;
  t.cycle();
  EXPECT_EQ(t.rt->state, SYS_RUNNING);
  EXPECT_FALSE(t.rt->task[TASK_HPL_FTS].enabled);
  EXPECT_FALSE(t.rt->task[TASK_HPL_FTS].running);
  EXPECT_FALSE(t.rt->task[TASK_HPL_NAV].running);
}


// SET hand: the simulated surgeon as a protocol command (what a DDS host
// sends in the demo). Checked by the CPM like any command, taken by the
// cycle (so the plant, stepped by the same thread, sees a whole hand), and
// refused on a HAL that drives real hardware.
command hand_cmd(const char *text) {
  command c;
  char err[256] = "";
  EXPECT_EQ(scenario_parse_command(text, &c, err, sizeof err), 0) << text << ": " << err;
  return c;
}

TEST(ProtoCpm, SimHandIsACheckedCommandTakenByTheCycle) {
  Target t;
  t.to_running();
  double w[6];
  t.accept(hand_cmd("SET hand wrench 10 -20 30 0.5 0 -1"));
  for (int i = 0; i < 5; i++) t.cycle();
  ASSERT_EQ(hal_sim_true_wrench(t.rt->hal, w), HAL_OK);
  const double want[6] = {10, -20, 30, 0.5, 0, -1};
  for (int i = 0; i < 6; i++) EXPECT_DOUBLE_EQ(w[i], want[i]) << i;
  // The switch reaches HPL-FTS and the telemetry.
  EXPECT_EQ(t.rt->fts.out.switches, 1);

  // Refused, and nothing changes: the plant's hand stays as it was.
  command bad_mode = hand_cmd("SET hand off");
  bad_mode.u.set.v[0] = 2;
  command bad_sw = hand_cmd("SET hand switch 1");
  bad_sw.u.set.v[7] = 4;
  command too_hard = hand_cmd("SET hand wrench 0 0 -250 0 0 0");
  command nan_w = hand_cmd("SET hand wrench 0 0 1 0 0 0");
  nan_w.u.set.v[3] = NAN;
  run_cases(t, {{"mode 2", t.pkt(bad_mode), ERR_OUT_OF_RANGE},
                {"switches 4", t.pkt(bad_sw), ERR_OUT_OF_RANGE},
                {"250 N", t.pkt(too_hard), ERR_BAD_ARGUMENT},
                {"NaN", t.pkt(nan_w), ERR_NOT_FINITE}});
  ASSERT_EQ(hal_sim_true_wrench(t.rt->hal, w), HAL_OK);
  for (int i = 0; i < 6; i++) EXPECT_DOUBLE_EQ(w[i], want[i]) << i;

  // On a HAL without a simulated plant (the caps a real arm has).
  uint32_t caps = t.rt->hal->caps;
  t.rt->hal->caps &= ~static_cast<uint32_t>(HAL_CAP_SIM);
  run_cases(t, {{"real hardware", t.pkt(hand_cmd("SET hand off")), ERR_NOT_AVAILABLE}});
  t.rt->hal->caps = caps;

  // Letting go: nobody touches the handle, switches released.
  t.accept(hand_cmd("SET hand off"));
  for (int i = 0; i < 5; i++) t.cycle();
  ASSERT_EQ(hal_sim_true_wrench(t.rt->hal, w), HAL_OK);
  for (int i = 0; i < 6; i++) EXPECT_EQ(w[i], 0.0) << i;
  EXPECT_EQ(t.rt->fts.out.switches, 0);
}

TEST(ProtoCpm, SimHandSyntaxErrorsAreClear) {
  command c;
  char err[256];
  for (const char *bad : {"SET hand", "SET hand wrench 1 2 3", "SET hand switch 2", "SET hand push 1",
                          "SET hand off now", "SET hand wrench 1 2 3 4 5 x"}) {
    err[0] = '\0';
    EXPECT_NE(scenario_parse_command(bad, &c, err, sizeof err), 0) << bad;
    EXPECT_GT(std::strlen(err), 0u) << bad;
  }
  std::unique_ptr<scenario> sc(new scenario);
  EXPECT_NE(scenario_parse(sc.get(), "@1 HAND switch 1 extra\n", "t.scn", err, sizeof err), 0);
  EXPECT_NE(std::string(err).find("unexpected"), std::string::npos) << err;
}

}  // namespace
