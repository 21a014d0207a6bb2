// event_consumer.hpp - the event consumer's life cycle (its interface to the
// producers is console_event.h). One consumer thread takes requests in order:
// it checks who may command (a browser: it holds control; the planning
// software: external control granted), parses the line (proto_text_command),
// sends immediate commands on the DDS client's `cmd` participant and replies
// DONE/FAILED; a request with wait goes to one of DDS_TASK_CLIENTS waiter
// threads (its own participant) that send it with MODICAS_WAIT and reply
// ACCEPTED (the target took it) then DONE or FAILED when TSK-DONE comes.
// libmodicas reports CMD-DONE and TSK-DONE of a waited command together when
// the call returns, so ACCEPTED comes just before the final reply; progress
// meanwhile is in the telemetry (substate).
//
// Every request gets exactly one final reply (DONE, FAILED or ERROR).
#pragma once

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "console_event.h"
#include "dds_client.hpp"

#define CEV_QUEUE_MAX 64

struct cev_item {
  cev_request rq;
  cev_reply_fn fn;
  void *ctx;
};

struct cev_worker {
  std::thread th;
  bool busy = false;
  bool has = false;
  cev_item item;
  std::condition_variable cv;
};

struct event_consumer {
  std::thread th;
  std::mutex mu;
  std::condition_variable cv;
  std::deque<cev_item> q;
  bool quit = false;
  cev_worker workers[DDS_TASK_CLIENTS];
  uint64_t n_done = 0, n_failed = 0, n_error = 0;
};

struct console;
int event_consumer_start(console *c);
void event_consumer_stop(console *c);
