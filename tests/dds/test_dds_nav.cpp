// test_dds_nav.cpp - TEL_NAV (proto/commands.def, loop 2) and SET_PATIENT /
// SET_POINTER over DDS in one process on loopback: the runtime on the
// `mujoco` plant, the sim-clock executive paced to real time, a host with
// libmodicas. Oracle: an independent MuJoCo instance of the model file, the
// marker sites' poses through the camera frame at the joint angles the
// host received in TEL_ROB.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "comm/comm_dds.h"
#include "comm/cpm.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
#include "hal.h"
#include "libmodicas.h"
}

#include "dds_env.hpp"

namespace {

const int kEnv = (dds_test::loopback_env(), 0);
constexpr unsigned kDomain = 121;  // none of the other DDS tests' domains
using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

struct Target {
  std::unique_ptr<modicas_runtime> rt{new modicas_runtime};
  std::unique_ptr<comm_dds> comm{new comm_dds};
  std::unique_ptr<scenario> sc{new scenario};
  std::unique_ptr<exec_stats> st{new exec_stats};
  cpm parser;
  exec_options eo{};
  std::thread th;
  std::atomic<int> stop{0};
  int rc = -99;

  Target(unsigned domain, const char *hal) {
    modicas_config cfg;
    config_defaults(&cfg);
    std::snprintf(cfg.hal, sizeof cfg.hal, "%s", hal);
    cfg.clock = CLOCK_MODE_SIM;
    cfg.pace = 1.0;
    cfg.nav_noise_sigma = 0.0;  // the oracle compares exact poses
    char err[512];
    EXPECT_EQ(runtime_open(rt.get(), &cfg, err, sizeof err), 0) << err;
    cpm_init(&parser, rt.get());
    comm_dds_options o;
    comm_dds_options_default(&o);
    o.domain = domain;
    std::snprintf(o.partition, sizeof o.partition, "%s", dds_test::partition().c_str());
    o.host_lease = 2.0;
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
    th = std::thread([this] { rc = executive_run(rt.get(), &parser, sc.get(), &eo, st.get()); });
  }
  ~Target() {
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
  Host(unsigned domain, uint32_t host_id) {
    modicas_options o;
    modicas_options_default(&o);
    o.domain = domain;
    o.partition = dds_test::partition().c_str();
    o.host_id = host_id;
    o.commands = 1;
    o.connect_timeout_s = 5.0;
    char e[512] = "";
    rc = modicas_open(&o, &m, e, sizeof e);
    err = e;
  }
  ~Host() { modicas_close(m); }
  int send(const char *tag, std::vector<proto_named> v = {}, modicas_result *res = nullptr) {
    modicas_result r;
    char e[512] = "";
    int x = modicas_send_named(m, tag, v.data(), static_cast<int>(v.size()), 0, 5.0, res ? res : &r, e, sizeof e);
    last_err = e;
    return x;
  }
  std::string last_err;
};

proto_named nv(const char *name, const std::vector<double> &v) {
  return proto_named{name, v.data(), static_cast<int>(v.size()), nullptr};
}

struct Oracle {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  Oracle() {
    char err[512] = "";
    m = mj_loadXML(MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml", nullptr, err, sizeof err);
    if (m) d = mj_makeData(m);
  }
  ~Oracle() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  void at(const double *q) {
    for (int i = 0; i < 6; i++) d->qpos[i] = q[i];
    mj_kinematics(m, d);
  }
  Eigen::Vector3d inCamera(const char *site) const {
    const int c = mj_name2id(m, mjOBJ_SITE, "nav_camera"), s = mj_name2id(m, mjOBJ_SITE, site);
    return Mat3(d->site_xmat + 9 * c).transpose() *
           (Eigen::Vector3d(d->site_xpos + 3 * s) - Eigen::Vector3d(d->site_xpos + 3 * c));
  }
};

struct NavLog {
  std::mutex mu;
  std::vector<modicas_tel> nav;
};

}  // namespace

TEST(DdsNav, TelNavArrivesPerFrameWithThePlantsPosesAndFollowsSetPatient) {
  Target t(kDomain, "mujoco");
  Host h(kDomain, 7);
  ASSERT_EQ(h.rc, MODICAS_OK) << h.err;
  NavLog log;
  char e[256];
  ASSERT_EQ(modicas_drm_start(
                h.m, 1, 0,
                [](void *u, const modicas_tel *tl) {
                  if (tl->loop != 2) return;
                  auto *l = static_cast<NavLog *>(u);
                  std::lock_guard<std::mutex> g(l->mu);
                  l->nav.push_back(*tl);
                },
                &log, e, sizeof e),
            MODICAS_OK)
      << e;
  ASSERT_EQ(h.send("INIT"), MODICAS_OK) << h.last_err;
  ASSERT_EQ(h.send("START"), MODICAS_OK) << h.last_err;
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  // A sudden 10 mm shift of the patient, up (base z).
  ASSERT_EQ(h.send("SET_PATIENT", {nv("op", {3}), nv("v", {0, 0, 0.010, 0, 0, 0})}), MODICAS_OK) << h.last_err;
  // The pointer's tip 0.3 m above the patient box's centre.
  ASSERT_EQ(h.send("SET_POINTER", {nv("p", {0.65, 0.0, 0.6}), nv("rpy", {0, 0, 0})}), MODICAS_OK) << h.last_err;
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  modicas_tel rob;
  ASSERT_EQ(modicas_drm_latest(h.m, 0, &rob), 1);
  modicas_drm_stop(h.m);
  (void)h.send("STOP");

  std::vector<modicas_tel> nav;
  {
    std::lock_guard<std::mutex> g(log.mu);
    nav = log.nav;
  }
  ASSERT_GT(nav.size(), 60u) << "60 Hz for about 1.6 s";
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  int n = 0;
  o.at(modicas_tel_get(&rob, "q", &n));
  ASSERT_EQ(n, 6);
  const Eigen::Vector3d patient0 = o.inCamera("patient_marker");
  const Eigen::Vector3d robot = o.inCamera("tool_marker");
  // Every frame once: seq up by one, stamps 1/60 s apart, frame numbers = seq.
  double shift_seen = 0;
  for (size_t i = 0; i < nav.size(); i++) {
    const modicas_tel &f = nav[i];
    const double seq = modicas_tel_get(&f, "seq", &n)[0];
    if (i > 0) {
      EXPECT_EQ(seq, modicas_tel_get(&nav[i - 1], "seq", &n)[0] + 1);
      EXPECT_NEAR(modicas_tel_get(&f, "stamp", &n)[0] - modicas_tel_get(&nav[i - 1], "stamp", &n)[0], 1.0 / 60,
                  0.7e-3);
    }
    EXPECT_EQ(modicas_tel_get(&f, "frame_number", &n)[0], seq);
    const double *st = modicas_tel_get(&f, "status", &n);
    ASSERT_EQ(n, 3);
    for (int b = 0; b < 3; b++) EXPECT_EQ(st[b], (double)HAL_NAV_B_VALID) << "body " << b;
    const double *rp = modicas_tel_get(&f, "robot_p", &n);
    ASSERT_EQ(n, 3);
    for (int k = 0; k < 3; k++) EXPECT_NEAR(rp[k], robot(k), 1e-4) << "the held arm";
    const double *pp = modicas_tel_get(&f, "patient_p", &n);
    const Eigen::Vector3d d = Eigen::Vector3d(pp) - patient0;
    if (d.norm() < 1e-9) continue;
    // shifted: by 10 mm in the camera frame too
    EXPECT_NEAR(d.norm(), 0.010, 1e-9);
    shift_seen = d.norm();
  }
  EXPECT_NEAR(shift_seen, 0.010, 1e-9) << "the shift reached the camera";
  // The pointer's marker where the oracle puts it (0.17 m above the tip).
  const double tip[3] = {0.65, 0.0, 0.6}, qid[4] = {1, 0, 0, 0};
  const int pb = o.m->body_mocapid[mj_name2id(o.m, mjOBJ_BODY, "pointer")];
  for (int k = 0; k < 3; k++) o.d->mocap_pos[3 * pb + k] = tip[k];
  for (int k = 0; k < 4; k++) o.d->mocap_quat[4 * pb + k] = qid[k];
  o.at(modicas_tel_get(&rob, "q", &n));
  const Eigen::Vector3d ptr = o.inCamera("pointer_marker");
  const double *pq = modicas_tel_get(&nav.back(), "pointer_p", &n);
  for (int k = 0; k < 3; k++) EXPECT_NEAR(pq[k], ptr(k), 1e-9);
}

TEST(DdsNav, SetPatientAndPointerAreRefusedWithoutASimulatedPatient) {
  // pa10_can (real hardware) and ideal (no patient) have no slot for them;
  // the CPM refuses with NOT_AVAILABLE on the ideal target (pa10_can needs a
  // CAN bus: its descriptor is checked).
  hal_instance *can = hal_find("pa10_can");
  ASSERT_NE(can, nullptr);
  EXPECT_EQ(can->api->sim_patient, nullptr);
  EXPECT_EQ(can->api->sim_set_pointer, nullptr);
  Target t(kDomain + 1, "ideal");
  Host h(kDomain + 1, 8);
  ASSERT_EQ(h.rc, MODICAS_OK) << h.err;
  ASSERT_EQ(h.send("INIT"), MODICAS_OK) << h.last_err;
  modicas_result r;
  EXPECT_NE(h.send("SET_PATIENT", {nv("op", {1}), nv("v", {0.005, 0.2, 0, 0, 0, 0})}, &r), MODICAS_OK);
  EXPECT_EQ(r.done.code, (uint32_t)PROTO_ERR_NOT_AVAILABLE) << r.done.reason;
  EXPECT_NE(h.send("SET_POINTER", {nv("p", {0.6, 0, 0.5}), nv("rpy", {0, 0, 0})}, &r), MODICAS_OK);
  EXPECT_EQ(r.done.code, (uint32_t)PROTO_ERR_NOT_AVAILABLE) << r.done.reason;
}
