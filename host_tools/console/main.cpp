// main.cpp - modicas-console: the operator console in the browser (thesis
// 4.6-4.8; docs/console.md). One process: the DDS client, the event
// consumer, the GUI producer (HTTP + WebSocket), the GUI handler, the
// execution modules, the jog module and (its hook below) the external
// producer for the planning software.
//
// Exit codes: 0 stopped by SIGINT/SIGTERM; 1 internal error; 2 usage;
// 3 no target (no MDL on the domain/partition within --connect-timeout);
// 4 the HTTP server could not start (address taken, no page); 5 the
// external producer could not start.
#include <CLI/CLI.hpp>
#include <ini.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>
#include <unistd.h>
#include <sys/random.h>

#include "console.hpp"
#include "ext_producer.h"
#include "target_config.hpp"

void console_selftest_register(console *c);

static std::atomic<int> g_stop{0};   // the signal handler's flag (async-signal-safe store)
static void on_signal(int) { g_stop.store(1); }

static int ini_limits(void *user, const char *sec, const char *key, const char *val)
{
  console_limits *L = static_cast<console_limits *>(user);
  if (strcmp(sec, "limits") != 0) return 1;
  double v[6];
  int n = 0;
  char buf[256];
  snprintf(buf, sizeof buf, "%s", val);
  for (char *t = strtok(buf, " \t,"); t && n < 6; t = strtok(nullptr, " \t,")) v[n++] = strtod(t, nullptr);
  if (strcmp(key, "qd_max_deg_s") == 0 && n == 6) memcpy(L->qd_max_degs, v, sizeof v);
  if (strcmp(key, "tcp_v_max_mm_s") == 0 && n >= 1) L->v_max_mms = v[0];
  return 1;
}

static int load_limits(const std::string &path, console_limits *L, std::string *err)
{
  TargetConfig tc;
  target_config_defaults(&tc);
  // modicasd's defaults (config/modicasd.ini, [limits])
  const double qd[6] = {30, 30, 30, 60, 60, 60};
  memcpy(L->qd_max_degs, qd, sizeof qd);
  L->v_max_mms = 250;
  if (!path.empty()) {
    if (target_config_load(path, &tc, err) != 0) return -1;
    if (ini_parse(path.c_str(), ini_limits, L) != 0) {
      *err = path + ": cannot be read";
      return -1;
    }
  }
  for (int i = 0; i < 6; i++) {
    L->q_min_deg[i] = tc.q_min[i] * 180.0 / M_PI;
    L->q_max_deg[i] = tc.q_max[i] * 180.0 / M_PI;
  }
  L->jog_degs = 5;
  L->jog_mms = 20;
  return 0;
}

static std::string exe_dir()
{
  char buf[4096];
  ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  std::string s(buf);
  return s.substr(0, s.rfind('/'));
}

static bool is_loopback(const std::string &addr)
{
  std::string host = addr.substr(0, addr.rfind(':'));
  return host == "127.0.0.1" || host == "localhost" || host == "[::1]" ||
         addr.find(':') == std::string::npos;   // "8080" alone: civetweb binds all: not loopback
}

int main(int argc, char **argv)
{
  console c;
  console_options &o = c.opt;
  CLI::App app{"modicas-console: the operator console in the browser (docs/console.md)"};
  app.footer(
      "Exit codes: 0 stopped (SIGINT/SIGTERM), 1 internal error, 2 usage, 3 no target, 4 the HTTP server "
      "could not start, 5 the external producer could not start.");
  app.add_option("--domain", o.domain, "DDS domain of the target");
  app.add_option("--partition", o.partition, "DDS partition (default: libmodicas' \"modicas\")");
  app.add_option("--http", o.http, "HTTP/WebSocket address ADDR:PORT (default 127.0.0.1:8080; port 0: any)");
  app.add_option("--xml", o.xml, "the planning software's XML/TCP address (default 127.0.0.1:5601)");
  app.add_flag("--allow-external", o.allow_external, "grant the planning software control from the start");
  app.add_option("--security", o.security, "DDS Security keystore directory (docs/security.md)");
  app.add_option("--www", o.www, "the page's directory (default <exe>/../share/modicas/console)");
  app.add_option("--config", o.config, "modicasd.ini whose [limits] the page shows (default: modicasd's defaults)");
  app.add_option("--connect-timeout", o.connect_timeout_s, "wait this long for the target [s] (default 30)");
  app.add_option("--tel-hz", o.tel_hz, "telemetry to browsers [Hz], 30..60 (default 50)")->check(CLI::Range(1.0, 60.0));
  app.add_flag("--selftest", o.selftest, "add the execution-module test panels `selftest`, `selftest2`");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError &e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (o.www.empty()) {
    const char *env = getenv("MODICAS_CONSOLE_DIR");
    o.www = env && *env ? env : exe_dir() + "/../share/modicas/console";
  }
  c.gui.www = o.www;
  std::string err;
  if (load_limits(o.config, &c.limits, &err) != 0) {
    fprintf(stderr, "modicas-console: %s\n", err.c_str());
    return 2;
  }
  c.loopback = is_loopback(o.http);
  if (!c.loopback) {
    unsigned char r[16];
    if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r) {
      perror("modicas-console: getrandom");
      return 1;
    }
    char hex[33];
    for (int i = 0; i < 16; i++) snprintf(hex + 2 * i, 3, "%02x", r[i]);
    c.token = hex;
  }
  c.stop = &g_stop;
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  dds_client_options dopt = {o.domain, o.partition.empty() ? nullptr : o.partition.c_str(),
                             o.security.empty() ? nullptr : o.security.c_str(), o.connect_timeout_s};
  fprintf(stderr, "modicas-console: waiting for the target (domain %u)...\n", o.domain);
  if (dds_client_open(&c.dds, &dopt, &err) != 0) {
    fprintf(stderr, "modicas-console: %s\n", err.c_str());
    return 3;
  }
  console_apps_register(&c);
  if (o.selftest) console_selftest_register(&c);
  event_consumer_start(&c);
  jog_start(&c);

  // ---- the external producer (XML over TCP for the planning software; owner:
  // `xml`, docs/external-interface.md). It starts here on o.xml, hands every
  // request to cev_submit(&c, ...) with CEV_SRC_EXTERNAL and asks
  // cev_external_granted(&c) (--allow-external, or the page's switch:
  // `grant_external`). A start failure: exit 5 after the cleanup below.
  int rc = 0;
  ext_producer *xp = nullptr;
  {
    ext_options xo{};
    xo.listen = o.xml.c_str();
    xo.log = stderr;
    char xerr[256] = "";
    if (ext_producer_start(&c, &xo, &xp, xerr, sizeof xerr) != 0) {
      fprintf(stderr, "modicas-console: %s\n", xerr);
      rc = 5;
    } else {
      fprintf(stderr, "modicas-console: planning software (XML over TCP) on %s port %u, external control %s\n",
              o.xml.c_str(), (unsigned)ext_producer_port(xp), cev_external_granted(&c) ? "granted" : "not granted");
    }
  }

  if (rc != 0) {
  } else if (gui_producer_start(&c, &err) != 0) {
    fprintf(stderr, "modicas-console: %s\n", err.c_str());
    rc = 4;
  } else {
    gui_handler_start(&c);
    std::string host = o.http.substr(0, o.http.rfind(':'));
    if (o.http.find(':') == std::string::npos) host = "127.0.0.1";
    std::string url = "http://" + host + ":" + std::to_string(c.gui.port) + "/";
    if (!c.token.empty()) url += "?token=" + c.token;
    c.gui.url = url;
    printf("%s\n", url.c_str());
    fflush(stdout);
    fprintf(stderr, "modicas-console: target %s, page at %s%s\n", modicas_target_name(c.dds.drm), url.c_str(),
            c.token.empty() ? "" : " (the token is needed to take control)");
    while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // orderly end: the jog stops the arm first, then tasks end, then servers
  ext_producer_stop(xp);   // no new requests from the planning software
  jog_stop_module(&c);
  exec_shutdown(&c);
  gui_producer_stop(&c);
  gui_handler_stop(&c);
  event_consumer_stop(&c);
  ext_producer_free(xp);   // after the consumer: no callback can come any more
  bool abandoned = false;
  for (bool a : c.dds.task_abandoned) abandoned |= a;
  dds_client_close(&c.dds);
  if (abandoned) _exit(rc);   // a waiter still inside libmodicas: no static teardown
  return rc;
}
