// console.hpp - modicas-console's shared state (thesis 4.6, Fig. 4.19): one
// struct that holds the host skeleton's modules, passed explicitly to each of
// them (no globals). The modules, one file each:
//   dds_client.cpp      the command interface (libmodicas: CSM and DRM)
//   event_consumer.cpp  console_event.h: requests from any producer -> commands
//   gui_producer.cpp    browsers over HTTP + WebSocket (civetweb) -> events
//   gui_handler.cpp     per browser: what it may show and use; status, tel, gui
//   exec.cpp            exec.h: execution modules (one task per panel)
//   jog.cpp             jog: JVEL/CVEL set points only while a button is held
// docs/console.md is the contract of the WebSocket protocol.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "console_event.h"
#include "dds_client.hpp"
#include "event_consumer.hpp"
#include "exec.h"
#include "gui_handler.hpp"
#include "gui_producer.hpp"
#include "jog.hpp"

// The limits the page shows (from modicasd's ini, --config; else its defaults).
struct console_limits {
  double q_min_deg[6], q_max_deg[6];
  double qd_max_degs[6];
  double v_max_mms;
  double jog_degs;   // jog speed of a joint [deg/s]
  double jog_mms;    // jog speed along an axis [mm/s] (CVEL), deg/s about one
};

struct console_options {
  uint32_t domain = 0;
  std::string partition;            // "" = libmodicas' default
  std::string http = "127.0.0.1:8080";
  std::string xml = "127.0.0.1:5601";
  bool allow_external = false;
  std::string security;             // keystore directory, "" none
  std::string www;                  // page assets, "" = <exe>/../share/modicas/console
  std::string config;               // modicasd.ini for the limits, "" defaults
  double connect_timeout_s = 30;
  double tel_hz = 50;               // telemetry to browsers (30..60)
  bool selftest = false;            // the `selftest` panel (tests of exec.h)
};

struct console {
  console_options opt;
  console_limits limits{};
  std::string token;                // access token; "" on a loopback address
  bool loopback = true;
  std::atomic<int> external_granted{0};
  std::atomic<int> *stop = nullptr;

  dds_client dds;
  event_consumer ev;
  gui_producer gui;
  gui_handler gh;
  exec_framework exec;
  jog_module jog;
};
