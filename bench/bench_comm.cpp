// bench_comm.cpp - the command interface over Cyclone DDS, measured
// (issue 4, section 5; not a test). Writes JSON (build/bench/comm.json):
//
//   commands    command -> CMD-DONE round trip through libmodicas and
//               modicasd (--clock realtime, --hal ideal, 1 kHz): JVEL with
//               a 48-byte payload in RUNNING, N commands after a warm-up,
//               sent at random phases to the cycle (a pause of 0..1 period
//               before each, as a host's commands come);
//   commands_back_to_back  the same, each sent right after the previous
//               CMD-DONE, i.e. just after a cycle: the worst phase;
//   ping_pong   in the same run and on the same loopback configuration, a
//               bare Cyclone ping-pong between this process and a second
//               one (this binary with --pong), same sample types, QoS and
//               packet sizes (the command packet out, the CMD-DONE back);
//   ratio_p50, target   p50 commands / p50 ping-pong, and the issue's
//               target: p50 at most 1.5 x the ping-pong plus one period;
//   telemetry   TCL-ROB telemetry at 1 kHz for S seconds: packets the DTM
//               sent (its per-loop count), received and lost (gaps in the
//               count) by a reliable recorder, a best-effort reader with a
//               history, and a live viewer (best-effort keep-last 1).
//   security    with --pki DIR (make pki; docs/security.md), side by side,
//               the same workload in three fresh runs: "off" (no security),
//               "on" (target and host with
//               --security: Command/Ack encrypted, Telemetry signed) and
//               "on_telemetry_encrypted" (governance_tel_encrypt): each the
//               random-phase command round trip (p50/p99), S seconds of
//               1 kHz telemetry to a reliable recorder and a best-effort
//               reader, the target's CPU time over the run; the bare
//               ping-pong again with both ends authenticated (on the
//               protocol's topics, so Command/Ack protection); and the
//               overheads of "on" against "off".
//
// Usage: bench_comm --modicasd PATH --out FILE [--commands N] [--telemetry-s S]
//                   [--domain D] [--pki DIR]
#include <dds/dds.h>
#include <dds/version.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "dds_security.h"
#include "comm/cpm_wire.h"
#include "libmodicas.h"
#include "modicas_dds.h"
}

#include "loopback_uri.h"

namespace {

struct Stats {
  double p50 = 0, p99 = 0, max = 0, mean = 0;
  size_t n = 0;
};

Stats stats_of(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto pct = [&](double p) {
    size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k > 0 ? k - 1 : 0)];
  };
  s.p50 = pct(0.50);
  s.p99 = pct(0.99);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

std::string json_stats(const Stats &s) {
  char b[256];
  std::snprintf(b, sizeof b, "{\"n\": %zu, \"p50_us\": %.1f, \"p99_us\": %.1f, \"max_us\": %.1f, \"mean_us\": %.1f}",
                s.n, s.p50 * 1e6, s.p99 * 1e6, s.max * 1e6, s.mean * 1e6);
  return b;
}

// The protocol's Command / Ack QoS (firmware/comm/comm_dds.c), for the bare pair.
dds_qos_t *reliable_qos(int depth) {
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

volatile sig_atomic_t g_stop = 0;
void on_term(int) { g_stop = 1; }

// A participant, with DDS Security if sec names a keystore; with it the pair
// uses the protocol's topic names (the permissions grant only those).
dds_entity_t bench_participant(unsigned domain, const std::string &sec, const char **ping_name,
                               const char **pong_name) {
  *ping_name = sec.empty() ? "bench/Ping" : "modicas/Command";
  *pong_name = sec.empty() ? "bench/Pong" : "modicas/Ack";
  dds_qos_t *q = nullptr;
  char err[512];
  if (!sec.empty()) {
    q = dds_create_qos();
    if (dds_security_qos(q, sec.c_str(), nullptr, err, sizeof err) != 0) {
      std::fprintf(stderr, "bench_comm: %s\n", err);
      dds_delete_qos(q);
      return -1;
    }
  }
  dds_entity_t p = dds_create_participant(domain, q, nullptr);
  if (q) dds_delete_qos(q);
  return p;
}

int pong_main(unsigned domain, size_t reply_len, const std::string &sec) {
  signal(SIGTERM, on_term);
  const char *n_ping, *n_pong;
  dds_entity_t p = bench_participant(domain, sec, &n_ping, &n_pong);
  if (p < 0) return 1;
  dds_entity_t tp = dds_create_topic(p, &modicas_dds_Command_desc, n_ping, nullptr, nullptr);
  dds_entity_t tq = dds_create_topic(p, &modicas_dds_Ack_desc, n_pong, nullptr, nullptr);
  dds_qos_t *q = reliable_qos(64);
  dds_entity_t r = dds_create_reader(p, tp, q, nullptr);
  dds_entity_t w = dds_create_writer(p, tq, q, nullptr);
  dds_delete_qos(q);
  dds_entity_t ws = dds_create_waitset(p);
  dds_entity_t rc = dds_create_readcondition(r, DDS_ANY_STATE);
  dds_waitset_attach(ws, rc, 0);
  std::vector<uint8_t> reply(reply_len, 0);
  while (!g_stop) {
    dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(200));
    void *s[8] = {nullptr};
    dds_sample_info_t info[8];
    int n = dds_take(r, s, info, 8, 8);
    for (int i = 0; i < n; i++) {
      if (!info[i].valid_data) continue;
      const auto *c = static_cast<const modicas_dds_Command *>(s[i]);
      modicas_dds_Ack a{};
      a.client = c->client;
      a.host = c->host;
      a.seq = c->seq;
      a.packet._buffer = reply.data();
      a.packet._length = a.packet._maximum = static_cast<uint32_t>(reply.size());
      dds_write(w, &a);
    }
    if (n > 0) dds_return_loan(r, s, n);
  }
  dds_delete(p);
  return 0;
}

bool ping(unsigned domain, const std::vector<uint8_t> &pkt, int n, std::vector<double> &rtt,
          const std::string &sec = "") {
  const char *n_ping, *n_pong;
  dds_entity_t p = bench_participant(domain, sec, &n_ping, &n_pong);
  if (p < 0) return false;
  dds_entity_t tp = dds_create_topic(p, &modicas_dds_Command_desc, n_ping, nullptr, nullptr);
  dds_entity_t tq = dds_create_topic(p, &modicas_dds_Ack_desc, n_pong, nullptr, nullptr);
  dds_qos_t *q = reliable_qos(64);
  dds_entity_t w = dds_create_writer(p, tp, q, nullptr);
  dds_entity_t r = dds_create_reader(p, tq, q, nullptr);
  dds_delete_qos(q);
  dds_entity_t ws = dds_create_waitset(p);
  dds_entity_t rc = dds_create_readcondition(r, DDS_ANY_STATE);
  dds_waitset_attach(ws, rc, 0);
  for (int i = 0; i < 5000; i++) {  // both directions matched
    dds_publication_matched_status_t pm;
    dds_subscription_matched_status_t sm;
    dds_get_publication_matched_status(w, &pm);
    dds_get_subscription_matched_status(r, &sm);
    if (pm.current_count && sm.current_count) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  bool ok = true;
  const int warm = 200;
  for (int i = 0; i < n + warm && ok; i++) {
    modicas_dds_Command c{};
    c.client = 1;
    c.host = 1;
    c.seq = static_cast<uint32_t>(i + 1);
    c.packet._buffer = const_cast<uint8_t *>(pkt.data());
    c.packet._length = c.packet._maximum = static_cast<uint32_t>(pkt.size());
    double t0 = modicas_now();
    dds_write(w, &c);
    bool got = false;
    while (!got) {
      if (dds_waitset_wait(ws, nullptr, 0, DDS_SECS(2)) <= 0) {
        ok = false;
        break;
      }
      void *s[8] = {nullptr};
      dds_sample_info_t info[8];
      int k = dds_take(r, s, info, 8, 8);
      for (int j = 0; j < k; j++)
        if (info[j].valid_data && static_cast<const modicas_dds_Ack *>(s[j])->seq == c.seq) got = true;
      if (k > 0) dds_return_loan(r, s, k);
    }
    if (got && i >= warm) rtt.push_back(modicas_now() - t0);
  }
  dds_delete(p);
  return ok;
}

// One run of modicasd (--clock realtime, --hal ideal), with DDS Security if
// the keystores sec_target and sec_host are given (make pki): random-phase JVEL
// round trips, then telemetry for tel_s seconds to a reliable recorder and
// a best-effort reader with a history.
struct Variant {
  bool ok = false;
  Stats cmd, ping_pong;
  double tel_s = 0, rate_hz = 0, target_cpu_s = 0;
  unsigned long long sent[2] = {0, 0}, recv[2] = {0, 0}, lost[2] = {0, 0};
};

Variant run_variant(const std::string &modicasd, unsigned domain, const std::string &sec_target,
                    const std::string &sec_host, int ncmd, double tel_s) {
  Variant v;
  pid_t target = fork();
  if (target == 0) {
    std::string d = std::to_string(domain);
    if (sec_target.empty())
      execl(modicasd.c_str(), modicasd.c_str(), "--hal", "ideal", "--clock", "realtime", "--domain", d.c_str(),
            "--host-lease", "2", static_cast<char *>(nullptr));
    else
      execl(modicasd.c_str(), modicasd.c_str(), "--hal", "ideal", "--clock", "realtime", "--domain", d.c_str(),
            "--host-lease", "2", "--security", sec_target.c_str(), static_cast<char *>(nullptr));
    _exit(127);
  }
  modicas_options o;
  modicas_options_default(&o);
  o.domain = domain;
  o.connect_timeout_s = 20;
  o.security = sec_host.empty() ? nullptr : sec_host.c_str();
  modicas_client *m = nullptr, *rc[2] = {nullptr, nullptr};
  char err[512];
  modicas_result res;
  std::vector<double> release(6, 1.0), zero(6, 0.0), rtt;
  proto_named rel{"release", release.data(), 6, nullptr}, qd{"qd", zero.data(), 6, nullptr};
  double period = 1e-3;
  bool ok = modicas_open(&o, &m, err, sizeof err) == MODICAS_OK;
  if (ok) period = modicas_target_period(m);
  ok = ok && !modicas_send_named(m, "INIT", nullptr, 0, 0, 5, &res, err, sizeof err) &&
       !modicas_send_named(m, "START", nullptr, 0, 0, 5, &res, err, sizeof err) &&
       !modicas_send_named(m, "UNLOCK", &rel, 1, 0, 5, &res, err, sizeof err);
  for (int i = 0; ok && i < ncmd + 50; i++) {
    double t_end = modicas_now() + period * (rand() / (RAND_MAX + 1.0));
    while (modicas_now() < t_end) {
    }
    ok = modicas_send_named(m, "JVEL", &qd, 1, 0, 5, &res, err, sizeof err) == MODICAS_OK;
    if (ok && i >= 50) rtt.push_back(res.rtt_s);
  }
  modicas_options ot = o;
  ot.commands = 0;
  const int rel_k[2] = {1, 0}, depth_k[2] = {0, 1000};
  for (int k = 0; ok && k < 2; k++)
    ok = modicas_open(&ot, &rc[k], err, sizeof err) == MODICAS_OK &&
         modicas_drm_start(rc[k], rel_k[k], depth_k[k], nullptr, nullptr, err, sizeof err) == MODICAS_OK;
  modicas_tel tl;
  for (int i = 0; ok && i < 5000; i++) {
    if (modicas_drm_latest(rc[0], 0, &tl) && modicas_drm_latest(rc[1], 0, &tl)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (ok) {
    modicas_drm_stats s0[2], s1[2];
    for (int k = 0; k < 2; k++) modicas_drm_get_stats(rc[k], 0, &s0[k]);
    const double w0 = modicas_now();
    std::this_thread::sleep_for(std::chrono::duration<double>(tel_s));
    for (int k = 0; k < 2; k++) modicas_drm_get_stats(rc[k], 0, &s1[k]);
    v.tel_s = modicas_now() - w0;
    for (int k = 0; k < 2; k++) {
      v.sent[k] = s1[k].last_count - s0[k].last_count;
      v.recv[k] = s1[k].received - s0[k].received;
      v.lost[k] = s1[k].lost - s0[k].lost;
    }
    v.rate_hz = static_cast<double>(v.sent[0]) / v.tel_s;
  } else {
    std::fprintf(stderr, "bench_comm: security variant: %s\n", err);
  }
  for (auto *c : rc) modicas_close(c);
  if (m) modicas_send_named(m, "EXIT", nullptr, 0, 0, 5, &res, err, sizeof err);
  modicas_close(m);
  int st = 0;
  struct rusage ru {};
  for (int i = 0; i < 300 && wait4(target, &st, WNOHANG, &ru) == 0; i++)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (kill(target, 0) == 0) {
    kill(target, SIGKILL);
    wait4(target, &st, 0, &ru);
  }
  v.target_cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                   1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  v.cmd = stats_of(rtt);
  v.ok = ok;
  return v;
}

std::string json_variant(const Variant &v) {
  char b[768];
  std::snprintf(b, sizeof b,
                "{\"commands\": %s, \"ping_pong\": %s, \"telemetry\": {\"duration_s\": %.3f, \"rate_hz\": %.1f, "
                "\"reliable\": {\"sent\": %llu, \"received\": %llu, \"lost\": %llu}, "
                "\"best_effort\": {\"sent\": %llu, \"received\": %llu, \"lost\": %llu}}, "
                "\"target_cpu_s\": %.2f}",
                json_stats(v.cmd).c_str(), json_stats(v.ping_pong).c_str(), v.tel_s, v.rate_hz, v.sent[0], v.recv[0], v.lost[0], v.sent[1],
                v.recv[1], v.lost[1], v.target_cpu_s);
  return b;
}

}  // namespace

int main(int argc, char **argv) {
  std::string modicasd, out, pki;
  int ncmd = 5000;
  double tel_s = 60;
  unsigned domain = 90;
  for (int i = 1; i < argc; i++) {
    std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--modicasd") {
      modicasd = next();
    } else if (a == "--out") {
      out = next();
    } else if (a == "--commands") {
      ncmd = std::atoi(next().c_str());
    } else if (a == "--telemetry-s") {
      tel_s = std::atof(next().c_str());
    } else if (a == "--domain") {
      domain = static_cast<unsigned>(std::atoi(next().c_str()));
    } else if (a == "--pki") {
      pki = next();
    } else if (a == "--pong") {
      setenv("CYCLONEDDS_URI", MODICAS_LOOPBACK_URI, 1);
      unsigned d = static_cast<unsigned>(std::atoi(next().c_str()));
      size_t len = static_cast<size_t>(std::atoi(next().c_str()));
      std::string sec = i + 1 < argc ? argv[++i] : "";
      return pong_main(d, len, sec);
    } else {
      std::fprintf(stderr, "usage: bench_comm --modicasd PATH --out FILE [--commands N] [--telemetry-s S] "
                           "[--domain D] [--pki DIR]\n");
      return 2;
    }
  }
  if (modicasd.empty() || out.empty() || ncmd < 1 || tel_s < 0) {
    std::fprintf(stderr, "bench_comm: --modicasd and --out are required\n");
    return 2;
  }
  setenv("CYCLONEDDS_URI", MODICAS_LOOPBACK_URI, 1);

  // The packets: JVEL (zeros) out, its CMD-DONE back.
  command jv{};
  jv.kind = CMD_JVEL;
  std::vector<uint8_t> cmd_pkt(PROTO_PACKET_MAX);
  cmd_pkt.resize(static_cast<size_t>(cpm_encode_command(&jv, cmd_pkt.data(), cmd_pkt.size())));
  ack done{};
  done.kind = ACK_CMD_DONE;
  done.cmd = CMD_JVEL;
  std::vector<uint8_t> ack_pkt(PROTO_PACKET_MAX);
  ack_pkt.resize(static_cast<size_t>(cpm_encode_ack(&done, ack_pkt.data(), ack_pkt.size())));

  // ---- the target and the bare partner ------------------------------------------------
  pid_t target = fork();
  if (target == 0) {
    std::string d = std::to_string(domain);
    execl(modicasd.c_str(), modicasd.c_str(), "--hal", "ideal", "--clock", "realtime", "--domain", d.c_str(),
          "--host-lease", "2", static_cast<char *>(nullptr));
    _exit(127);
  }
  pid_t pong = fork();
  if (pong == 0) {
    std::string d = std::to_string(domain + 1), len = std::to_string(ack_pkt.size());
    execl("/proc/self/exe", argv[0], "--pong", d.c_str(), len.c_str(), static_cast<char *>(nullptr));
    _exit(127);
  }
  auto finish = [&](int code) {
    int st;
    kill(pong, SIGTERM);
    waitpid(pong, &st, 0);
    for (int i = 0; i < 300 && waitpid(target, &st, WNOHANG) == 0; i++)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    kill(target, SIGKILL);
    waitpid(target, &st, 0);
    return code;
  };

  modicas_options o;
  modicas_options_default(&o);
  o.domain = domain;
  o.host_id = 1;
  o.connect_timeout_s = 10;
  modicas_client *m = nullptr;
  char err[512];
  if (modicas_open(&o, &m, err, sizeof err) != MODICAS_OK) {
    std::fprintf(stderr, "bench_comm: %s\n", err);
    modicas_close(m);
    return finish(1);
  }
  const double period = modicas_target_period(m);
  modicas_result res;
  std::vector<double> release(6, 1.0), zero(6, 0.0);
  proto_named rel{"release", release.data(), 6, nullptr}, qd{"qd", zero.data(), 6, nullptr};
  if (modicas_send_named(m, "INIT", nullptr, 0, 0, 5, &res, err, sizeof err) ||
      modicas_send_named(m, "START", nullptr, 0, 0, 5, &res, err, sizeof err) ||
      modicas_send_named(m, "UNLOCK", &rel, 1, 0, 5, &res, err, sizeof err)) {
    std::fprintf(stderr, "bench_comm: %s\n", err);
    modicas_close(m);
    return finish(1);
  }

  // ---- command -> CMD-DONE, then the bare ping-pong, in the same run ------------------
  std::printf("bench_comm: 2 x %d JVEL commands through modicasd (--clock realtime)...\n", ncmd);
  std::fflush(stdout);
  std::vector<double> rtt_cmd, rtt_b2b;
  srand(12345);
  for (int pass = 0; pass < 2; pass++) {
    std::vector<double> &v = pass == 0 ? rtt_cmd : rtt_b2b;
    for (int i = 0; i < ncmd + 50; i++) {
      if (pass == 0) {
        double t_end = modicas_now() + period * (rand() / (RAND_MAX + 1.0));
        while (modicas_now() < t_end) {
        }
      }
      if (modicas_send_named(m, "JVEL", &qd, 1, 0, 5, &res, err, sizeof err) != MODICAS_OK) {
        std::fprintf(stderr, "bench_comm: command %d: %s\n", i, err);
        modicas_close(m);
        return finish(1);
      }
      if (i >= 50) v.push_back(res.rtt_s);
    }
  }
  std::printf("bench_comm: %d bare Cyclone ping-pongs (%zu bytes out, %zu back)...\n", ncmd, cmd_pkt.size(),
              ack_pkt.size());
  std::fflush(stdout);
  std::vector<double> rtt_pp;
  if (!ping(domain + 1, cmd_pkt, ncmd, rtt_pp)) {
    std::fprintf(stderr, "bench_comm: the ping-pong partner did not answer\n");
    modicas_close(m);
    return finish(1);
  }
  const Stats sc = stats_of(rtt_cmd), sb = stats_of(rtt_b2b), sp = stats_of(rtt_pp);
  const double bound = 1.5 * sp.p50 + period;

  // ---- telemetry at 1 kHz -----------------------------------------------------------------
  std::printf("bench_comm: telemetry for %.0f s...\n", tel_s);
  std::fflush(stdout);
  modicas_options ot = o;
  ot.commands = 0;
  // A reliable recorder, a best-effort reader with a history (what the
  // network loses), a live viewer (best-effort keep-last 1, as `modicas
  // monitor`: a sample replaced before it was read is the viewer's choice,
  // not a loss of the network).
  const char *names[3] = {"reliable", "best_effort", "live_keep_last_1"};
  const int rel_k[3] = {1, 0, 0}, depth_k[3] = {0, 1000, 1};
  modicas_client *rc[3] = {nullptr, nullptr, nullptr};
  for (int k = 0; k < 3; k++) {
    if (modicas_open(&ot, &rc[k], err, sizeof err) != MODICAS_OK ||
        modicas_drm_start(rc[k], rel_k[k], depth_k[k], nullptr, nullptr, err, sizeof err) != MODICAS_OK) {
      std::fprintf(stderr, "bench_comm: %s\n", err);
      for (auto *c : rc) modicas_close(c);
      modicas_close(m);
      return finish(1);
    }
  }
  modicas_tel tl;
  for (int i = 0; i < 5000; i++) {
    bool all = true;
    for (auto *c : rc) all = all && modicas_drm_latest(c, 0, &tl);
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  modicas_drm_stats s0[3], s1[3];
  for (int k = 0; k < 3; k++) modicas_drm_get_stats(rc[k], 0, &s0[k]);
  const double w0 = modicas_now();
  std::this_thread::sleep_for(std::chrono::duration<double>(tel_s));
  for (int k = 0; k < 3; k++) modicas_drm_get_stats(rc[k], 0, &s1[k]);
  const double w1 = modicas_now();
  unsigned long long sent[3], recv[3], lost[3];
  for (int k = 0; k < 3; k++) {
    sent[k] = s1[k].last_count - s0[k].last_count;
    recv[k] = s1[k].received - s0[k].received;
    lost[k] = s1[k].lost - s0[k].lost;
  }
  const uint32_t dropped = s1[0].source_dropped - s0[0].source_dropped;
  for (auto *c : rc) {
    modicas_drm_stop(c);
    modicas_close(c);
  }
  modicas_send_named(m, "EXIT", nullptr, 0, 0, 5, &res, err, sizeof err);
  modicas_close(m);
  finish(0);

  Variant voff, von, venc;
  if (!pki.empty()) {
    std::printf("bench_comm: without DDS Security, the same workload: %d commands, telemetry %.0f s...\n", ncmd,
                tel_s);
    std::fflush(stdout);
    voff = run_variant(modicasd, domain + 5, "", "", ncmd, tel_s);
    std::printf("bench_comm: with DDS Security (%s): %d commands, telemetry %.0f s...\n", pki.c_str(), ncmd, tel_s);
    std::fflush(stdout);
    von = run_variant(modicasd, domain + 2, pki + "/target", pki + "/operator", ncmd, tel_s);
    std::printf("bench_comm: with DDS Security, telemetry encrypted too: %d commands, telemetry %.0f s...\n", ncmd,
                tel_s);
    std::fflush(stdout);
    venc = run_variant(modicasd, domain + 3, pki + "/bench_tel_encrypt/target", pki + "/bench_tel_encrypt/operator",
                       ncmd, tel_s);
    // The bare pair again, both authenticated (the target's and the
    // operator's keystores, on the protocol's topics): the cost of the
    // crypto itself, without the cycle's phase.
    std::printf("bench_comm: %d bare ping-pongs with DDS Security...\n", ncmd);
    std::fflush(stdout);
    pid_t spong = fork();
    if (spong == 0) {
      std::string d = std::to_string(domain + 4), len = std::to_string(ack_pkt.size()), k = pki + "/target";
      execl("/proc/self/exe", argv[0], "--pong", d.c_str(), len.c_str(), k.c_str(), static_cast<char *>(nullptr));
      _exit(127);
    }
    std::vector<double> rtt_spp;
    bool pok = ping(domain + 4, cmd_pkt, ncmd, rtt_spp, pki + "/operator");
    int st;
    kill(spong, SIGTERM);
    waitpid(spong, &st, 0);
    von.ping_pong = stats_of(rtt_spp);
    venc.ping_pong = von.ping_pong;  // Command and Ack are protected alike in both governances
    voff.ping_pong = sp;
    if (!voff.ok || !von.ok || !venc.ok || !pok) {
      std::fprintf(stderr, "bench_comm: a security variant failed\n");
      return 1;
    }
  }

  FILE *f = std::fopen(out.c_str(), "w");
  if (!f) {
    std::perror(out.c_str());
    return 1;
  }
  std::fprintf(f,
               "{\n  \"setup\": {\"target\": \"modicasd --hal ideal --clock realtime (1 kHz)\", "
               "\"dds\": \"Cyclone DDS %s, loopback only (tests/dds/loopback_uri.h)\", \"command\": \"JVEL\", "
               "\"command_packet_bytes\": %zu, \"ack_packet_bytes\": %zu, \"period_s\": %.6f},\n",
               DDS_VERSION, cmd_pkt.size(), ack_pkt.size(), period);
  std::fprintf(f, "  \"commands\": %s,\n", json_stats(sc).c_str());
  std::fprintf(f, "  \"commands_back_to_back\": %s,\n", json_stats(sb).c_str());
  std::fprintf(f, "  \"ping_pong\": %s,\n", json_stats(sp).c_str());
  std::fprintf(f,
               "  \"ratio_p50\": %.3f,\n  \"target\": {\"rule\": \"commands p50 <= 1.5 x ping_pong p50 + one "
               "period\", \"bound_us\": %.1f, \"met\": %s, \"met_back_to_back\": %s},\n",
               sp.p50 > 0 ? sc.p50 / sp.p50 : 0.0, bound * 1e6, sc.p50 <= bound ? "true" : "false",
               sb.p50 <= bound ? "true" : "false");
  std::fprintf(f, "  \"telemetry\": {\"duration_s\": %.3f, \"rate_hz\": %.1f, \"source_dropped\": %u,\n", w1 - w0,
               static_cast<double>(sent[0]) / (w1 - w0), dropped);
  for (int k = 0; k < 3; k++)
    std::fprintf(f, "    \"%s\": {\"sent\": %llu, \"received\": %llu, \"lost\": %llu}%s\n", names[k], sent[k], recv[k],
                 lost[k], k < 2 ? "," : "");
  if (pki.empty()) {
    std::fprintf(f, "  }\n}\n");
  } else {
    std::fprintf(f, "  },\n  \"security\": {\n    \"pki\": \"%s\",\n", pki.c_str());
    std::fprintf(f, "    \"off\": %s,\n", json_variant(voff).c_str());
    std::fprintf(f, "    \"on\": %s,\n", json_variant(von).c_str());
    std::fprintf(f, "    \"on_telemetry_encrypted\": %s,\n", json_variant(venc).c_str());
    std::fprintf(f,
                 "    \"overhead_on_vs_off\": {\"commands_p50_us\": %.1f, \"commands_p99_us\": %.1f, "
                 "\"ping_pong_p50_us\": %.1f, \"ping_pong_p99_us\": %.1f},\n"
                 "    \"overhead_tel_encrypted_vs_off\": {\"commands_p50_us\": %.1f, \"commands_p99_us\": %.1f}\n"
                 "  }\n}\n",
                 (von.cmd.p50 - voff.cmd.p50) * 1e6, (von.cmd.p99 - voff.cmd.p99) * 1e6,
                 (von.ping_pong.p50 - sp.p50) * 1e6, (von.ping_pong.p99 - sp.p99) * 1e6,
                 (venc.cmd.p50 - voff.cmd.p50) * 1e6, (venc.cmd.p99 - voff.cmd.p99) * 1e6);
    std::printf("bench_comm: security off/on/on+telemetry encrypted: command p50 %.0f/%.0f/%.0f us, p99 "
                "%.0f/%.0f/%.0f us; bare ping-pong off/on p50 %.0f/%.0f us, p99 %.0f/%.0f us; telemetry reliable "
                "lost %llu/%llu/%llu\n",
                voff.cmd.p50 * 1e6, von.cmd.p50 * 1e6, venc.cmd.p50 * 1e6, voff.cmd.p99 * 1e6, von.cmd.p99 * 1e6,
                venc.cmd.p99 * 1e6, sp.p50 * 1e6, von.ping_pong.p50 * 1e6, sp.p99 * 1e6, von.ping_pong.p99 * 1e6,
                voff.lost[0], von.lost[0], venc.lost[0]);
  }
  std::fclose(f);
  std::printf("bench_comm: command p50 %.0f us (back to back %.0f us; ping-pong %.0f us; ratio %.2f; bound %.0f us: "
              "%s); telemetry reliable %llu/%llu, best effort %llu/%llu, live %llu/%llu -> %s\n",
              sc.p50 * 1e6, sb.p50 * 1e6, sp.p50 * 1e6, sp.p50 > 0 ? sc.p50 / sp.p50 : 0.0, bound * 1e6,
              sc.p50 <= bound ? "met" : "NOT met", recv[0], sent[0], recv[1], sent[1], recv[2], sent[2], out.c_str());
  return 0;
}
