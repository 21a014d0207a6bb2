// dds_client.hpp - the console's end of the command interface (thesis
// 4.2.2-4.2.6): libmodicas participants on the target's domain/partition.
//   drm     the data receiver (best effort, keep-last 1: a slow console never
//           slows the target; docs/protocol.md) with a callback that counts
//           packets per loop and wakes the GUI handler;
//   cmd     the command sender for immediate commands (not waited), shared by
//           the event consumer and the jog module under cmd_lock;
//   task[]  one client per waited task in flight (libmodicas blocks a client
//           until TSK-DONE), so that STOP and a jog never wait behind a PTP.
// All share one host id (the console is one host): INIT from any of them
// makes the console the target's owner.
//
// Contract: dds_client_open returns 0, or -1 with a reason in *err (no
// target within the timeout, DDS failure). Thread-safe: latest() and the
// counters from any thread; cmd only under cmd_lock; task[i] by one thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "libmodicas.h"

#define DDS_TASK_CLIENTS 3

struct dds_client {
  modicas_client *drm = nullptr;
  modicas_client *cmd = nullptr;
  std::mutex cmd_lock;
  modicas_client *task[DDS_TASK_CLIENTS] = {};
  bool task_abandoned[DDS_TASK_CLIENTS] = {};   // still in use by a detached waiter

  // new telemetry: generation counter and its condition (GUI handler waits)
  std::mutex tel_mu;
  std::condition_variable tel_cv;
  uint64_t tel_gen = 0;
  std::atomic<uint64_t> count[2] = {};      // packets received per loop (TEL_ROB, TEL_FTS)
  std::atomic<double> last_rx{0};           // CLOCK_MONOTONIC of the last packet [s]
};

struct dds_client_options {
  uint32_t domain;
  const char *partition;   // NULL: default
  const char *security;    // NULL: none
  double connect_timeout_s;
};

int dds_client_open(dds_client *d, const dds_client_options *o, std::string *err);
void dds_client_close(dds_client *d);
// The latest packet of a loop (0 TCL-ROB, 1 HPL-FTS): 1 if there is one.
int dds_client_latest(dds_client *d, uint16_t loop, modicas_tel *out);
// An immediate command from a text line (scenario syntax, no wait): 0 or a
// MODICAS_E_* with err filled; res may be NULL. Takes cmd_lock.
int dds_client_send_line(dds_client *d, const char *line, double timeout_s, modicas_result *res,
                         char *err, size_t errlen);
