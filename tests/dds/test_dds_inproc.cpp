// test_dds_inproc.cpp - the target's DDS end (firmware/comm/comm_dds.c)
// and libmodicas in one process over loopback: the real runtime on the
// `ideal` HAL, the sim-clock executive paced to real time in its own
// thread, the CPM / DTM callbacks wired as modicasd wires them.
#include <gtest/gtest.h>

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "comm/comm_dds.h"
#include "comm/cpm.h"
#include "comm/cpm_wire.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
#include "libmodicas.h"
}

#include "dds_env.hpp"

namespace {

const int kEnv = (dds_test::loopback_env(), 0);

struct Target {
  std::unique_ptr<modicas_runtime> rt{new modicas_runtime};
  std::unique_ptr<comm_dds> comm{new comm_dds};
  std::unique_ptr<scenario> sc{new scenario};
  std::unique_ptr<exec_stats> st{new exec_stats};
  cpm parser;
  exec_options eo{};
  std::thread th;
  std::atomic<bool> done{false};
  std::atomic<int> stop{0};
  int rc = -99;

  explicit Target(unsigned domain, double lease = 0.5, clock_mode clock = CLOCK_MODE_SIM,
                  double rate_hz = 1000) {
    modicas_config cfg;
    config_defaults(&cfg);
    std::strcpy(cfg.hal, "ideal");
    cfg.clock = clock;
    cfg.rate_hz = rate_hz;
    if (clock == CLOCK_MODE_REALTIME) cfg.overrun_limit = 1000000;  // no timing test here
    cfg.pace = 1.0;
    char err[512];
    EXPECT_EQ(runtime_open(rt.get(), &cfg, err, sizeof err), 0) << err;
    cpm_init(&parser, rt.get());
    comm_dds_options o;
    comm_dds_options_default(&o);
    o.domain = domain;
    std::snprintf(o.partition, sizeof o.partition, "%s", dds_test::partition().c_str());
    o.host_lease = lease;
    EXPECT_EQ(comm_dds_open(comm.get(), &o, rt.get(), err, sizeof err), 0) << err;
    sc->n = 0;
    eo.pace = 1.0;
    eo.max_time = 300;
    eo.on_ack = comm_dds_on_ack;
    eo.on_sample = comm_dds_on_sample;
    eo.user = comm.get();
    eo.poll = comm_dds_poll;
    eo.poll_user = comm.get();
    eo.stop = &stop;
    eo.no_mlock = 1;
    th = std::thread([this] {
      rc = executive_run(rt.get(), &parser, sc.get(), &eo, st.get());
      done = true;
    });
  }
  ~Target() {
    // The executive ends its run once the stop flag is set.
    stop = 1;
    th.join();
    comm_dds_close(comm.get());
    runtime_close(rt.get());
  }
};

struct Host {
  modicas_client *m = nullptr;
  int rc = -99;
  std::string err;
  Host(unsigned domain, uint32_t host_id, int commands = 1, double timeout = 5.0) {
    modicas_options o;
    modicas_options_default(&o);
    o.domain = domain;
    o.partition = dds_test::partition().c_str();
    o.host_id = host_id;
    o.commands = commands;
    o.connect_timeout_s = timeout;
    char e[512] = "";
    rc = modicas_open(&o, &m, e, sizeof e);
    err = e;
  }
  ~Host() { modicas_close(m); }
  int send(const char *tag, std::vector<proto_named> v = {}, unsigned flags = 0, modicas_result *res = nullptr,
           double timeout = 5.0) {
    modicas_result r;
    char e[512] = "";
    int x = modicas_send_named(m, tag, v.data(), static_cast<int>(v.size()), flags, timeout, res ? res : &r, e,
                               sizeof e);
    last_err = e;
    return x;
  }
  std::string last_err;
};

proto_named nv(const char *name, const std::vector<double> &v) {
  return proto_named{name, v.data(), static_cast<int>(v.size()), nullptr};
}

TEST(DdsInproc, TheHostReceivesTheMdlOfTheCompiledTable) {
  Target t(61, 0.4);
  Host h(61, 11, 0);
  ASSERT_EQ(h.rc, MODICAS_OK) << h.err;
  ASSERT_EQ(modicas_mdl_count(h.m), proto_entry_count());
  for (int i = 0; i < proto_entry_count(); i++) {
    const proto_entry *e = proto_entry_at(i);
    const modicas_mdl_entry *x = modicas_mdl_find(h.m, e->tag);
    ASSERT_NE(x, nullptr) << e->tag;
    char td[PROTO_TYPEDEF_MAX];
    proto_typedef_string(e, td, sizeof td);
    EXPECT_EQ(x->id, e->id);
    EXPECT_EQ(x->cls, e->cls);
    EXPECT_STREQ(x->typedef_text, td);
    EXPECT_STREQ(x->reply_text, e->reply);
  }
  EXPECT_DOUBLE_EQ(modicas_target_lease(h.m), 0.4);
  EXPECT_DOUBLE_EQ(modicas_target_period(h.m), 0.001);
}

TEST(DdsInproc, NoTargetIsReportedWithinTheTimeout) {
  double t0 = dds_test::now_s();
  Host h(62, 11, 1, 0.5);
  EXPECT_EQ(h.rc, MODICAS_E_NOTARGET) << h.err;
  EXPECT_LT(dds_test::now_s() - t0, 2.0);
  EXPECT_NE(h.err.find("domain 62"), std::string::npos) << h.err;
}

// Malformed packets sent over DDS: the real decoder answers CMD-FAIL with
// the case's code, and the state does not change.
TEST(DdsInproc, MalformedPacketsOverDdsAreRefusedWithTheirCodes) {
  Target t(63);
  Host h(63, 11);
  ASSERT_EQ(h.rc, MODICAS_OK) << h.err;
  auto state = [&] {
    modicas_result r;
    EXPECT_EQ(h.send("GET_STATE", {}, 0, &r), MODICAS_OK) << h.last_err;
    return std::vector<double>(r.done.data, r.done.data + r.done.ndata);
  };
  const auto before = state();
  ASSERT_EQ(before.size(), 5u);
  EXPECT_EQ(before[0], SYS_CONFIG);
  struct Case {
    const char *name;
    std::vector<uint8_t> p;
    uint8_t flags;
    cmd_error want;
  };
  std::vector<uint8_t> ptp(54, 0);
  ptp[0] = 48;
  ptp[5] = 0x09;
  std::vector<uint8_t> nan_ptp = ptp;
  double nan = NAN;
  std::memcpy(nan_ptp.data() + 6 + 16, &nan, 8);
  std::vector<uint8_t> cut = ptp;
  cut.resize(40);
  std::vector<uint8_t> init = {0, 0, 0, 0, 0x00, 0x06};
  std::vector<Case> cases = {
      {"shorter than the header", {1, 2, 3}, 0, ERR_TRUNCATED},
      {"size field disagrees", cut, 0, ERR_SIZE_MISMATCH},
      {"unknown ID", {0, 0, 0, 0, 0x34, 0x12}, 0, ERR_UNKNOWN_ID},
      {"payload too long", {1, 0, 0, 0, 0x00, 0x06, 0}, 0, ERR_OVERSIZED},
      {"NaN", nan_ptp, 0, ERR_NOT_FINITE},
      {"unknown flags", init, 0x40, ERR_OUT_OF_RANGE},
      {"PTP in CONFIGURATION", ptp, 0, ERR_WRONG_STATE},
  };
  for (const auto &c : cases) {
    modicas_result r;
    char e[256];
    int rc = modicas_send_packet(h.m, c.p.data(), c.p.size(), c.flags, 5.0, &r, e, sizeof e);
    EXPECT_EQ(rc, MODICAS_E_REFUSED) << c.name << ": " << e;
    EXPECT_EQ(r.done.kind, ACK_CMD_FAIL) << c.name;
    EXPECT_EQ(r.done.code, c.want) << c.name << ": " << r.done.reason;
  }
  EXPECT_EQ(state(), before);
  EXPECT_EQ(t.comm->st.refused, cases.size());
}

TEST(DdsInproc, OnlyTheInitHostCommandsAndAcksFindTheirClient) {
  Target t(64);
  Host a(64, 21), b(64, 22), a2(64, 21);
  ASSERT_EQ(a.rc, MODICAS_OK) << a.err;
  ASSERT_EQ(b.rc, MODICAS_OK) << b.err;
  ASSERT_EQ(a2.rc, MODICAS_OK) << a2.err;
  ASSERT_EQ(a.send("INIT"), MODICAS_OK) << a.last_err;
  modicas_result r;
  EXPECT_EQ(b.send("START", {}, 0, &r), MODICAS_E_REFUSED);
  EXPECT_EQ(r.done.code, ERR_NOT_OWNER) << r.done.reason;
  EXPECT_EQ(b.send("GET_JOINTS", {}, 0, &r), MODICAS_OK) << "GET is for everyone";
  // a and a2 are one host in two processes: both command; their sequence
  // numbers collide (both count from 1), their acks must not.
  EXPECT_EQ(a2.send("START"), MODICAS_OK) << a2.last_err;
  std::vector<double> all{1, 1, 1, 1, 1, 1};
  EXPECT_EQ(a.send("UNLOCK", {nv("release", all)}), MODICAS_OK) << a.last_err;
  for (int i = 0; i < 20; i++) {
    modicas_result ra, rb;
    ASSERT_EQ(a.send("GET_JOINTS", {}, 0, &ra), MODICAS_OK) << a.last_err;
    ASSERT_EQ(a2.send("GET_TCP", {}, 0, &rb), MODICAS_OK) << a2.last_err;
    EXPECT_EQ(ra.done.cmd, CMD_GET);
    int n = 0;
    EXPECT_NE(modicas_reply_get(&ra, "q", &n), nullptr);
    EXPECT_EQ(n, 6);
    EXPECT_NE(modicas_reply_get(&rb, "rpy", &n), nullptr);
  }
  // PTP with wait: CMD-DONE, then TSK-DONE when the arm is there.
  std::vector<double> q{0, 0.4, 1.4, 0, 1.0, 0};
  ASSERT_EQ(a.send("PTP_Q", {nv("q", q)}, MODICAS_WAIT, &r, 30), MODICAS_OK) << a.last_err;
  EXPECT_TRUE(r.got_task);
  EXPECT_EQ(r.task.kind, ACK_TSK_DONE);
  EXPECT_EQ(r.task.code, ERR_NONE);
  EXPECT_EQ(r.task.seq, r.done.seq);
  ASSERT_EQ(a.send("GET_JOINTS", {}, 0, &r), MODICAS_OK);
  int n = 0;
  const double *got = modicas_reply_get(&r, "q", &n);
  ASSERT_EQ(n, 6);
  for (int i = 0; i < 6; i++) EXPECT_NEAR(got[i], q[static_cast<size_t>(i)], 2e-3);
  EXPECT_EQ(a.send("EXIT"), MODICAS_OK);
  for (int i = 0; i < 300 && !t.done; i++) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(t.done);
  EXPECT_EQ(t.rc, 0);
}

TEST(DdsInproc, AHostMustUseTheTargetsMdl) {
  Target t(65);
  Host h(65, 31);
  ASSERT_EQ(h.rc, MODICAS_OK) << h.err;
  EXPECT_EQ(h.send("FLY"), MODICAS_E_MDL);
  EXPECT_NE(h.last_err.find("does not offer"), std::string::npos) << h.last_err;
  std::vector<double> q{0, 0, 0, 0, 0, 0}, v{1};
  EXPECT_EQ(h.send("PTP_Q", {nv("q", q), nv("speed", v)}), MODICAS_E_MDL);
  EXPECT_NE(h.last_err.find("speed"), std::string::npos) << h.last_err;
  EXPECT_EQ(h.send("PTP_QVA", {nv("q", q)}), MODICAS_E_MDL);
  EXPECT_NE(h.last_err.find("vmax"), std::string::npos) << h.last_err;
  // Nothing of that reached the target.
  EXPECT_EQ(t.comm->st.received, 0u);
  // A lease longer than the target accepts is refused before sending.
  modicas_options o;
  modicas_options_default(&o);
  o.domain = 65;
  o.partition = dds_test::partition().c_str();
  o.lease_s = 5.0;
  modicas_client *m = nullptr;
  char e[256];
  EXPECT_EQ(modicas_open(&o, &m, e, sizeof e), MODICAS_E_USAGE) << e;
  modicas_close(m);
}

TEST(DdsInproc, TelemetryComesEveryCycleWithoutGaps) {
  Target t(66);
  Host live(66, 41, 0), rec(66, 42, 0);
  ASSERT_EQ(live.rc, MODICAS_OK) << live.err;
  ASSERT_EQ(rec.rc, MODICAS_OK) << rec.err;
  char e[256];
  ASSERT_EQ(modicas_drm_start(live.m, 0, 1, nullptr, nullptr, e, sizeof e), MODICAS_OK) << e;
  struct Count {
    std::atomic<int> rob{0};
    std::atomic<uint64_t> last_tick{0};
    std::atomic<int> tick_gaps{0};
  } cnt;
  ASSERT_EQ(modicas_drm_start(
                rec.m, 1, 0,
                [](void *u, const modicas_tel *tl) {
                  auto *c = static_cast<Count *>(u);
                  if (tl->loop != 0) return;
                  int n = 0;
                  const double *tick = modicas_tel_get(tl, "tick", &n);
                  uint64_t k = static_cast<uint64_t>(tick[0]);
                  if (c->rob > 0 && k != c->last_tick + 1) c->tick_gaps++;
                  c->last_tick = k;
                  c->rob++;
                },
                &cnt, e, sizeof e),
            MODICAS_OK)
      << e;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  modicas_drm_stop(rec.m);
  modicas_drm_stats st;
  modicas_drm_get_stats(rec.m, 0, &st);
  // 1.5 s at 1 kHz (paced), less the time the reader took to match.
  EXPECT_GT(cnt.rob.load(), 1000);
  EXPECT_EQ(cnt.tick_gaps.load(), 0);
  EXPECT_EQ(st.lost, 0u);
  EXPECT_EQ(st.source_dropped, 0u);
  modicas_tel latest;
  ASSERT_EQ(modicas_drm_latest(live.m, 0, &latest), 1);
  int n = 0;
  const double *q = modicas_tel_get(&latest, "q", &n);
  ASSERT_EQ(n, 6);
  EXPECT_NEAR(q[2], 90 * M_PI / 180, 1e-9);  // the ideal arm's start pose
  EXPECT_EQ(modicas_tel_get(&latest, "state", &n)[0], SYS_CONFIG);
}

// --clock realtime: the cycle in its own thread, the CPM and the DTM in the
// executive's (comm) thread, a host and a recorder over DDS. A procedure
// with the simulated hand (SET_HAND, taken by the cycle) and a PTP with
// wait; the telemetry of every cycle reaches the recorder. Under `make
// tsan` this is the check that the comm side and the cycle share nothing
// but their queues and the snapshot.
TEST(DdsInproc, ARealtimeTargetTakesAProcedureWhileItsCycleRuns) {
  Target t(67, 0.5, CLOCK_MODE_REALTIME, 250);
  Host h(67, 51), rec(67, 52, 0);
  ASSERT_EQ(h.rc, MODICAS_OK) << h.err;
  ASSERT_EQ(rec.rc, MODICAS_OK) << rec.err;
  struct Count {
    std::atomic<int> rob{0};
    std::atomic<uint64_t> last_tick{0};
    std::atomic<int> tick_gaps{0};
  } cnt;
  char e[256];
  ASSERT_EQ(modicas_drm_start(
                rec.m, 1, 0,
                [](void *u, const modicas_tel *tl) {
                  auto *c = static_cast<Count *>(u);
                  if (tl->loop != 0) return;
                  int n = 0;
                  uint64_t k = static_cast<uint64_t>(modicas_tel_get(tl, "tick", &n)[0]);
                  if (c->rob > 0 && k != c->last_tick + 1) c->tick_gaps++;
                  c->last_tick = k;
                  c->rob++;
                },
                &cnt, e, sizeof e),
            MODICAS_OK)
      << e;
  ASSERT_EQ(h.send("INIT"), MODICAS_OK) << h.last_err;
  ASSERT_EQ(h.send("START"), MODICAS_OK) << h.last_err;
  std::vector<double> all{1, 1, 1, 1, 1, 1};
  ASSERT_EQ(h.send("UNLOCK", {nv("release", all)}), MODICAS_OK) << h.last_err;
  EXPECT_EQ(h.send("SET_HAND", {nv("mode", {1}), nv("f", {0, 0, -7}), nv("m", {0, 0, 0}), nv("switches", {1})}),
            MODICAS_OK)
      << h.last_err;
  std::vector<double> q{0.1, 0.5, 1.3, 0, 0.9, 0.1};
  modicas_result r;
  ASSERT_EQ(h.send("PTP_Q", {nv("q", q)}, MODICAS_WAIT, &r, 60), MODICAS_OK) << h.last_err;
  EXPECT_EQ(r.task.kind, ACK_TSK_DONE);
  ASSERT_EQ(h.send("GET_JOINTS", {}, 0, &r), MODICAS_OK);
  int n = 0;
  const double *got = modicas_reply_get(&r, "q", &n);
  ASSERT_EQ(n, 6);
  for (int i = 0; i < 6; i++) EXPECT_NEAR(got[i], q[static_cast<size_t>(i)], 2e-3);
  EXPECT_EQ(h.send("SET_HAND", {nv("mode", {0}), nv("f", {0, 0, 0}), nv("m", {0, 0, 0}), nv("switches", {0})}),
            MODICAS_OK)
      << h.last_err;
  ASSERT_EQ(h.send("EXIT"), MODICAS_OK) << h.last_err;
  for (int i = 0; i < 500 && !t.done; i++) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(t.done);
  EXPECT_EQ(t.rc, 0) << "EXIT without a fault";
  modicas_drm_stop(rec.m);
  EXPECT_GT(cnt.rob.load(), 50);
  EXPECT_EQ(cnt.tick_gaps.load(), 0);
}

}  // namespace
