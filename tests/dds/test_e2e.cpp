// test_e2e.cpp - end to end over DDS loopback with the real programs:
// `modicasd --hal mujoco --clock sim --pace 1` and the `modicas` CLI
// (issue 4, section 4): init, start, unlock, ptp --wait, lin --wait, get of
// the joint vector, stop, exit; a second host refused; the host killed
// during a JVEL: the arm stops within the lease plus one cycle.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "core/runtime.h"
#include "fts/fts_tool.h"
#include "libmodicas.h"
}

#include "dds_env.hpp"

using json = nlohmann::json;
using dds_test::bin;
using dds_test::cli;
using dds_test::run;

namespace {

const int kEnv = (dds_test::loopback_env(), 0);

// modicasd in the background on its own domain.
struct Daemon {
  dds_test::Proc p;
  unsigned domain;
  Daemon(unsigned d, const std::vector<std::string> &extra = {}) : domain(d) {
    std::vector<std::string> argv = {bin("modicasd"), "--hal", "mujoco", "--clock", "sim", "--pace", "1",
                                     "--domain", std::to_string(d), "--partition", dds_test::partition(), "-v"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    EXPECT_TRUE(p.start(argv, "modicasd_" + std::to_string(d)));
  }
  ~Daemon() {
    if (p.running()) {
      p.signal(SIGTERM);
      p.wait(10);
    }
  }
};

// INIT, START, UNLOCK from the CLI; a failure names the step and shows
// what the CLI and modicasd said.
void bring_up(unsigned domain, Daemon &d) {
  for (const char *step : {"init", "start", "unlock"}) {
    auto r = run(cli(domain, {step}), 60);
    ASSERT_EQ(r.code, 0) << step << ": " << r.out << r.err << d.p.err();
  }
}

json parse(const std::string &s) {
  try {
    return json::parse(s);
  } catch (...) {
    return json();
  }
}

// The telemetry CSV's column list (proto/telemetry_columns.def): the host's
// extras, the target's columns (name, and whether the field is TEL_ROB's).
std::vector<std::pair<std::string, bool>> tel_columns(bool host_extras) {
  std::vector<std::pair<std::string, bool>> c;
  if (host_extras) {
#define MODICAS_TEL_HOST_COLUMN(name, field, index, loop, fmt, doc) c.push_back({#name, loop == 0});
#include "telemetry_columns.def"
  } else {
#define MODICAS_TEL_COLUMN(name, field, index, loop, fmt, doc) c.push_back({#name, loop == 0});
#include "telemetry_columns.def"
  }
  return c;
}

std::vector<std::string> split_csv(const std::string &line) {
  std::vector<std::string> v;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) v.push_back(cell);
  if (!line.empty() && line.back() == ',') v.push_back("");
  return v;
}


TEST(E2E, TheCliDrivesModicasdThroughAProcedure) {
  const unsigned D = 71;
  const std::string target_csv = dds_test::tmpdir() + "/e2e_target.csv";
  Daemon d(D, {"--telemetry-out", target_csv});
  auto m = [&](std::vector<std::string> a, double timeout = 60) { return run(cli(D, a), timeout); };

  auto r = m({"init", "--json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err << d.p.err();
  EXPECT_EQ(parse(r.out)["result"], "done");
  r = m({"get", "state", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(parse(r.out)["state"], "WAIT");
  {
    auto rr = m({"start"});
    ASSERT_EQ(rr.code, 0) << "start: " << rr.out << rr.err << d.p.err();
  }
  {
    auto rr = m({"unlock"});
    ASSERT_EQ(rr.code, 0) << "unlock: " << rr.out << rr.err << d.p.err();
  }

  // PTP and wait: TSK-DONE; the joint vector is the target.
  r = m({"ptp", "0", "20", "80", "0", "60", "0", "--wait", "--json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  json j = parse(r.out);
  EXPECT_EQ(j["result"], "done");
  EXPECT_EQ(j["task"], "TSK-DONE");
  r = m({"get", "joints", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = parse(r.out);
  ASSERT_TRUE(j.is_object()) << r.out;
  ASSERT_EQ(j.size(), 1u) << "exactly {\"q_deg\":[6 numbers]}: " << r.out;
  ASSERT_TRUE(j["q_deg"].is_array());
  ASSERT_EQ(j["q_deg"].size(), 6u);
  const double want[6] = {0, 20, 80, 0, 60, 0};
  for (int i = 0; i < 6; i++) EXPECT_NEAR(j["q_deg"][i].get<double>(), want[i], 0.1) << r.out;

  // The TCP, then LIN 30 mm back and 20 mm up with the same orientation.
  r = m({"get", "tcp", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = parse(r.out);
  ASSERT_EQ(j.size(), 2u) << "exactly {\"p_mm\":[x,y,z],\"rpy_deg\":[r,p,y]}: " << r.out;
  ASSERT_EQ(j["p_mm"].size(), 3u);
  ASSERT_EQ(j["rpy_deg"].size(), 3u);
  std::vector<double> p = j["p_mm"], rpy = j["rpy_deg"];
  std::vector<double> goal = {p[0], p[1] - 30, p[2] + 20};
  auto num = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4f", x);
    return std::string(b);
  };
  r = m({"lin", num(goal[0]), num(goal[1]), num(goal[2]), num(rpy[0]), num(rpy[1]), num(rpy[2]), "--wait", "--json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(parse(r.out)["task"], "TSK-DONE");
  r = m({"get", "tcp", "--json"});
  j = parse(r.out);
  for (int i = 0; i < 3; i++) EXPECT_NEAR(j["p_mm"][i].get<double>(), goal[static_cast<size_t>(i)], 0.5) << r.out;

  // A second host: refused, nothing changes; it may read.
  r = m({"--host-id", "2", "ptp", "0", "0", "90", "0", "0", "0", "--json"});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  j = parse(r.out);
  EXPECT_EQ(j["result"], "refused");
  EXPECT_EQ(j["code"], "NOT_OWNER");
  r = m({"--host-id", "2", "stop"});
  EXPECT_EQ(r.code, 1);
  r = m({"--host-id", "2", "get", "state", "--json"});
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(parse(r.out)["state"], "RUNNING");
  r = m({"get", "joints", "--json"});
  j = parse(r.out);
  EXPECT_NEAR(j["q_deg"][2].get<double>(), 80, 5) << "the second host's PTP did not run: " << r.out;

  // Refusals and usage: exit codes 1 and 2.
  r = m({"ptp", "200", "0", "90", "0", "0", "0", "--json"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(parse(r.out)["code"], "JOINT_LIMIT") << r.out;
  EXPECT_EQ(m({"ptp", "1", "2", "3"}).code, 2);
  EXPECT_EQ(m({"get", "nothing"}).code, 2);
  EXPECT_EQ(m({"frobnicate"}).code, 2);
  r = m({"gvf", "--json"});  // an all-zero fixture: refused either way
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  r = m({"trk", "--json"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(parse(r.out)["code"], "NOT_AVAILABLE") << r.out;
  EXPECT_EQ(m({"ptp", "--help"}).code, 0);

  // A script: scenario syntax without WHEN.
  std::string script = dds_test::tmpdir() + "/e2e.run";
  {
    std::ofstream f(script);
    f << "# the same procedure as lines\nGET joints\nPTP 0 25 85 0 60 0 wait\nsleep 0.05\nGET state\n";
  }
  r = m({"run", script, "--json"});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PTP_Q"), std::string::npos) << r.out;
  {
    std::ofstream f(script);
    f << "GET joints\nWIGGLE 3\n";
  }
  r = m({"run", script});
  EXPECT_EQ(r.code, 2) << "a script with an error runs nothing";
  EXPECT_NE(r.err.find(":2:"), std::string::npos) << r.err;

  // monitor and record
  r = m({"monitor", "--count", "3", "--rate", "20", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  {
    std::istringstream ss(r.out);
    std::string line;
    int lines = 0;
    while (std::getline(ss, line)) {
      json l = parse(line);
      EXPECT_EQ(l["state"], "RUNNING") << line;
      EXPECT_EQ(l["q_deg"].size(), 6u);
      EXPECT_TRUE(l.contains("f_n") && l.contains("faults") && l.contains("p_mm") && l.contains("substate"));
      lines++;
    }
    EXPECT_EQ(lines, 3);
  }
  std::string csv = dds_test::tmpdir() + "/e2e.csv";
  r = m({"record", "--out", csv, "--count", "200"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> host_rows;
  const auto extras = tel_columns(true), columns = tel_columns(false);
  const size_t first = 3 + extras.size();  // host_time_s, count, dropped, the extras
  size_t tick_col = 0;
  {
    std::ifstream f(csv);
    std::string header, row;
    std::getline(f, header);
    // one schema: the host's reception columns and extras at the front,
    // then the target's columns with the target's names, in its order
    std::vector<std::string> h = split_csv(header);
    ASSERT_EQ(h.size(), first + columns.size()) << header;
    EXPECT_EQ(h[0], "host_time_s");
    EXPECT_EQ(h[1], "count");
    EXPECT_EQ(h[2], "dropped");
    for (size_t i = 0; i < extras.size(); i++) EXPECT_EQ(h[3 + i], extras[i].first);
    for (size_t i = 0; i < columns.size(); i++) EXPECT_EQ(h[first + i], columns[i].first);
    EXPECT_NE(header.find(",q1_rad,"), std::string::npos) << header;
    EXPECT_NE(header.find(",tcp_x_m,"), std::string::npos) << header;
    EXPECT_NE(header.find(",fx_n,"), std::string::npos) << header;
    tick_col = first;  // the target's first column
    ASSERT_EQ(h[tick_col], "tick");
    int rows = 0;
    long prev = -1, gaps = 0;
    while (std::getline(f, row)) {
      std::vector<std::string> v = split_csv(row);
      ASSERT_EQ(v.size(), h.size()) << row;
      long t = std::stol(v[tick_col]);
      if (prev >= 0 && t != prev + 1) gaps++;
      prev = t;
      rows++;
      host_rows.push_back(row);
    }
    EXPECT_EQ(rows, 200);
    EXPECT_EQ(gaps, 0) << "a reliable recording has every cycle";
  }

  {
    auto rr = m({"stop"});
    ASSERT_EQ(rr.code, 0) << "stop: " << rr.out << rr.err << d.p.err();
  }
  r = m({"get", "state", "--json"});
  EXPECT_EQ(parse(r.out)["state"], "WAIT") << r.out;
  {
    auto rr = m({"exit"});
    ASSERT_EQ(rr.code, 0) << "exit: " << rr.out << rr.err << d.p.err();
  }
  EXPECT_EQ(d.p.wait(10), 0) << d.p.err();
  // Nobody there any more: exit code 3.
  r = m({"--connect-timeout", "0.3", "get", "joints"});
  EXPECT_EQ(r.code, 3);

  // The host's rows are the target's: every TEL_ROB column of a recorded
  // tick has the very text of the target's --telemetry-out row of that tick
  // (same names, same formats; the HPL-FTS columns are the latest FTS sample
  // the host had, so they may lag and are not compared).
  std::ifstream tf(target_csv);
  std::string theader, trow;
  std::getline(tf, theader);
  std::string want_header;
  for (const auto &c : columns) want_header += (want_header.empty() ? "" : ",") + c.first;
  EXPECT_EQ(theader, want_header) << "the target's header is the column list";
  std::map<long, std::vector<std::string>> target_by_tick;
  while (std::getline(tf, trow)) {
    std::vector<std::string> v = split_csv(trow);
    ASSERT_EQ(v.size(), columns.size()) << trow;
    target_by_tick[std::stol(v[0])] = v;
  }
  int compared = 0;
  for (const std::string &row : host_rows) {
    std::vector<std::string> v = split_csv(row);
    auto it = target_by_tick.find(std::stol(v[tick_col]));
    ASSERT_NE(it, target_by_tick.end()) << "tick " << v[tick_col] << " not in the target's file";
    for (size_t i = 0; i < columns.size(); i++) {
      if (columns[i].second) {
        EXPECT_EQ(v[first + i], it->second[i]) << columns[i].first << " at tick " << v[tick_col];
      }
    }
    compared++;
  }
  EXPECT_EQ(compared, 200);
}

// The host killed while it streams JVEL: its Command writer's liveliness
// lease expires, the target latches FAULT_HOST_LOST and the arm ramps to
// zero. The set-point timeout is made long (3 s), so that only the lease
// can explain a stop within lease + one cycle.
TEST(E2E, AHostKilledDuringJvelStopsTheArmWithinTheLease) {
  const unsigned D = 72;
  const double lease = 0.3, dt = 0.001;
  std::string ini = dds_test::tmpdir() + "/e2e_lease.ini";
  {
    std::ofstream f(ini);
    f << "[control]\ncmd_timeout_s = 3.0\n";
  }
  Daemon d(D, {"--config", ini, "--host-lease", "0.3"});
  auto m = [&](std::vector<std::string> a) { return run(cli(D, a), 30); };
  ASSERT_NO_FATAL_FAILURE(bring_up(D, d));

  // Watch the telemetry from here (reliable: every cycle).
  modicas_options o;
  modicas_options_default(&o);
  o.domain = D;
  o.partition = dds_test::partition().c_str();
  o.commands = 0;
  modicas_client *watch = nullptr;
  char e[512];
  ASSERT_EQ(modicas_open(&o, &watch, e, sizeof e), MODICAS_OK) << e;
  struct Sample {
    double t_host, qd0, qd_cmd0;
    uint32_t faults;
    int state;
  };
  struct Log {
    std::mutex mu;
    std::vector<Sample> s;
  } log;
  ASSERT_EQ(modicas_drm_start(
                watch, 1, 0,
                [](void *u, const modicas_tel *t) {
                  if (t->loop != 0) return;
                  int n;
                  auto *lg = static_cast<Log *>(u);
                  Sample s{t->host_time, modicas_tel_get(t, "qd", &n)[0], modicas_tel_get(t, "qd_cmd", &n)[0],
                           static_cast<uint32_t>(modicas_tel_get(t, "faults", &n)[0]),
                           static_cast<int>(modicas_tel_get(t, "state", &n)[0])};
                  std::lock_guard<std::mutex> g(lg->mu);
                  lg->s.push_back(s);
                },
                &log, e, sizeof e),
            MODICAS_OK)
      << e;

  dds_test::Proc host;
  ASSERT_TRUE(host.start(cli(D, {"jvel", "5", "0", "0", "0", "0", "0", "--for", "60"}), "jvel_host"));
  // Until the arm moves at 5 deg/s, then a while longer.
  const double v = 5 * M_PI / 180;
  double t_moving = 0;
  for (int i = 0; i < 500 && t_moving == 0; i++) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::lock_guard<std::mutex> g(log.mu);
    if (!log.s.empty() && std::fabs(log.s.back().qd0 - v) < 1e-3) t_moving = log.s.back().t_host;
  }
  ASSERT_GT(t_moving, 0) << "the arm never reached the JVEL set point: " << host.err() << d.p.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double t_kill = modicas_now();
  host.signal(SIGKILL);
  EXPECT_EQ(host.wait(5), 128 + SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  modicas_drm_stop(watch);
  modicas_close(watch);

  double t_fault = 0, t_ramp = 0, t_still = 0;
  int state_after = -1;
  {
    std::lock_guard<std::mutex> g(log.mu);
    for (const auto &s : log.s) {
      if (s.t_host < t_kill) {
        EXPECT_EQ(s.faults & FAULT_HOST_LOST, 0u);
        continue;
      }
      if (!t_fault && (s.faults & FAULT_HOST_LOST)) t_fault = s.t_host;
      if (!t_ramp && s.qd_cmd0 < v - 1e-6) t_ramp = s.t_host;
      if (!t_still && t_ramp && std::fabs(s.qd0) < 1e-3) t_still = s.t_host;
      state_after = s.state;
    }
  }
  ASSERT_GT(t_fault, 0) << "no FAULT_HOST_LOST after the kill: " << d.p.err();
  ASSERT_GT(t_ramp, 0);
  ASSERT_GT(t_still, 0) << "the arm did not stop";
  std::printf("[ lease %.3f s ] host lost seen %.1f ms after the kill, ramp from %.1f ms, stands at %.1f ms\n",
              lease, (t_fault - t_kill) * 1e3, (t_ramp - t_kill) * 1e3, (t_still - t_kill) * 1e3);
  // Cyclone declares the writer lost at most `lease` after its last
  // liveliness assertion (before the kill); the CPM hands that to the cycle
  // that follows. 10 ms of allowance for scheduling on a loaded machine and
  // the telemetry's way back to this process.
  EXPECT_LE(t_fault - t_kill, lease + dt + 0.010);
  EXPECT_LE(t_ramp - t_kill, lease + dt + 0.010) << "the ramp starts with the fault";
  // The ramp: 5 deg/s at 100 deg/s^2 takes 50 ms.
  EXPECT_LE(t_still - t_kill, lease + dt + 0.010 + 0.060);
  EXPECT_EQ(state_after, SYS_WAIT) << "a fault leaves RUNNING with the brakes on";
  // The fault is latched and told: START refused until RESET.
  auto r = m({"start", "--json"});
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(parse(r.out)["code"], "FAULT_ACTIVE") << r.out;
  EXPECT_EQ(m({"reset"}).code, 0);
  EXPECT_EQ(m({"start"}).code, 0);
  EXPECT_EQ(m({"exit"}).code, 0);
  EXPECT_EQ(d.p.wait(10), 0) << d.p.err();
}

// modicas calibrate-tool against a plant that carries another tool than the
// controller believes ([sim] tool_mass_kg / tool_com_mm, sensor noise
// 0.05 N): the estimate must be the plant's true tool, the file must load,
// and after --apply the compensated wrench at rest must be ~0 at a pose
// where the wrong tool left a clear error.
TEST(E2E, CalibrateToolFindsThePlantsTrueTool) {
  const unsigned D = 73;
  const double m_true = 0.8, com_true[3] = {12, -8, 75};  // kg, mm (flange frame)
  std::string cfg = dds_test::tmpdir() + "/calib.ini", out = dds_test::tmpdir() + "/probe_tool.ini";
  {
    std::ofstream f(cfg);
    f << "[sim]\ntool_mass_kg = 0.8\ntool_com_mm = 12 -8 75\nfts_noise_n = 0.05\n";
  }
  std::remove(out.c_str());
  Daemon d(D, {"--config", cfg, "--pace", "8"});
  auto m = [&](std::vector<std::string> a, double timeout = 120) { return run(cli(D, a), timeout); };
  auto wrench_norm = [&] {
    auto r = m({"get", "wrench", "--json"});
    json j = parse(r.out);
    if (!j.contains("f_n")) return -1.0;
    double n = 0;
    for (int i = 0; i < 3; i++) n += std::pow(j["f_n"][i].get<double>(), 2);
    return std::sqrt(n);
  };
  const std::vector<std::string> other_pose = {"ptp", "0", "30", "90", "40", "30", "-60", "--wait"};

  // The controller's tool (0.15 kg) is wrong: at another orientation than
  // the start tare's the hand wrench shows it.
  ASSERT_NO_FATAL_FAILURE(bring_up(D, d));
  ASSERT_EQ(m(other_pose).code, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double before = wrench_norm();
  EXPECT_GT(before, 1.0) << "the wrong tool should show at this pose";

  // Usage errors: nothing moves.
  EXPECT_EQ(m({"calibrate-tool", "--name", "a b"}).code, 2);
  EXPECT_EQ(m({"calibrate-tool", "--home", "1", "2"}).code, 2);

  auto r = m({"calibrate-tool", "--config", cfg, "--out", out, "--name", "probe", "--apply", "--home", "0", "30",
              "90", "0", "60", "0", "--json"},
             300);
  ASSERT_EQ(r.code, 0) << r.out << r.err << d.p.err();
  json j = parse(r.out);
  ASSERT_EQ(j["result"], "done") << r.out;
  EXPECT_NEAR(j["mass_kg"].get<double>(), m_true, 0.01 * m_true) << r.out;
  for (int i = 0; i < 3; i++) EXPECT_NEAR(j["com_mm"][i].get<double>(), com_true[i], 1.0) << r.out;
  EXPECT_GT(j["samples"].get<int>(), 5000) << r.out;
  EXPECT_EQ(j["poses"].get<int>(), 12);
  EXPECT_LT(j["rms_force_n"].get<double>(), 0.1) << "the residual is the sensor noise (0.05 N)";

  // The per-tool file loads as HPL-FTS would load it.
  fts_tool t;
  char err[256] = "";
  ASSERT_EQ(fts_tool_load_file(out.c_str(), &t, err, sizeof err), FTS_TOOL_OK) << err;
  EXPECT_STREQ(t.name, "probe");
  EXPECT_NEAR(t.mass, j["mass_kg"].get<double>(), 1e-6);
  EXPECT_NEAR(t.com[2] * 1e3, j["com_mm"][2].get<double>(), 1e-4);

  // Applied: at the same other pose the compensated wrench is ~0 now.
  ASSERT_EQ(m(other_pose).code, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double after = wrench_norm();
  std::printf("[ calib    ] |F| at rest, other pose: %.3f N with the wrong tool, %.4f N after calibrate-tool "
              "--apply; mass %.5f kg, com %.3f %.3f %.3f mm, %d samples\n",
              before, after, j["mass_kg"].get<double>(), j["com_mm"][0].get<double>(), j["com_mm"][1].get<double>(),
              j["com_mm"][2].get<double>(), j["samples"].get<int>());
  EXPECT_GE(after, 0.0);
  EXPECT_LT(after, 0.1);

  // The simulated surgeon from the host: a 5 N push shows as 5 N (the arm
  // is in PTP, which holds its target against the push), then let go.
  EXPECT_EQ(m({"set", "hand", "push", "1"}).code, 2);
  EXPECT_EQ(m({"set", "hand", "wrench", "1", "2"}).code, 2);
  r = m({"set", "hand", "wrench", "0", "0", "-5", "0", "0", "0", "--json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_NEAR(wrench_norm(), 5.0, 0.1);
  ASSERT_EQ(m({"set", "hand", "off"}).code, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_LT(wrench_norm(), 0.1);

  EXPECT_EQ(m({"exit"}).code, 0);
  EXPECT_EQ(d.p.wait(10), 0) << d.p.err();
}

}  // namespace
