// can_fake_bus.hpp - the whole CAN path without CAN: a can_sys table (see
// hal/can_io.h) whose socket is an in-process bus between the `pa10_can`
// master and the virtual nodes of pa10-sim (sim_hal/pa10-sim/bus_sim.h,
// backed by the `ideal` plant). Time is virtual: it advances by one control
// period with every SYNC the master sends and by the timeout of every poll
// that finds nothing to read, and the nodes' wall-clock timers (heartbeats,
// bus-off) run on it. Every frame is recorded with its time and direction,
// like a candump capture.
#pragma once

#include <linux/can.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

extern "C" {
#include "can_io.h"
#include "can_profile.h"
#include "pa10-sim/bus_sim.h"
#include "pa10_can.h"
}

namespace can_test {

struct Captured {
  uint64_t t_ns;
  bool from_master;
  can_msg m;
};

struct FakeBus {
  std::unique_ptr<bus_sim> sim{new bus_sim};
  bool sim_open = false;
  uint64_t now_ns = 1000000000ull;  // virtual CLOCK_MONOTONIC
  uint64_t period_ns = 4000000ull;  // advanced per SYNC from the master
  int mtu = CANFD_MTU;
  int fail_socket = 0;              // socket() fails
  int fail_sends = 0;               // the next N send() calls fail with ENOBUFS
  int fail_sends_after_syncs = -1;  // ... once this many SYNCs were sent
  uint64_t syncs_sent = 0;
  std::vector<Captured> log;

  int logged = 0;  // frames in the nodes' queue already in the log

  // What the nodes queued goes into the log when they queue it (bus order).
  void logQueued() {
    for (int i = logged; i < sim->out_n; i++)
      log.push_back({now_ns, false, sim->out[(sim->out_head + i) % BUS_SIM_OUT_MAX]});
    logged = sim->out_n;
  }
  void tick() {
    bus_sim_tick(sim.get(), now_ns);
    logQueued();
  }
  void advance(uint64_t ns) {
    // in steps of at most 1 ms so that timers fire in order
    while (ns > 0) {
      uint64_t s = ns > 1000000ull ? 1000000ull : ns;
      now_ns += s;
      ns -= s;
      tick();
    }
  }
};

inline FakeBus *&bus() {
  static FakeBus *b = nullptr;
  return b;
}

inline void toMsg(const void *buf, size_t len, can_msg *m) {
  std::memset(m, 0, sizeof(*m));
  const canfd_frame *f = static_cast<const canfd_frame *>(buf);
  if (len == CANFD_MTU) m->flags = CAN_MSG_FD | ((f->flags & CANFD_BRS) ? CAN_MSG_BRS : 0);
  if (f->can_id & CAN_ERR_FLAG) {
    m->flags |= CAN_MSG_ERR;
    m->id = f->can_id & CAN_ERR_MASK;
  } else {
    m->id = f->can_id & CAN_SFF_MASK;
  }
  m->len = f->len;
  std::memcpy(m->data, f->data, f->len);
}

inline size_t fromMsg(const can_msg &m, void *buf) {
  canfd_frame f;
  std::memset(&f, 0, sizeof(f));
  f.can_id = (m.flags & CAN_MSG_ERR) ? (CAN_ERR_FLAG | m.id) : m.id;
  if (!(m.flags & CAN_MSG_ERR) && (m.flags & CAN_MSG_RTR)) f.can_id |= CAN_RTR_FLAG;
  if (!(m.flags & CAN_MSG_ERR) && m.id > CAN_SFF_MASK) f.can_id |= CAN_EFF_FLAG;
  f.len = m.len;
  std::memcpy(f.data, m.data, m.len);
  if (m.flags & CAN_MSG_FD) {
    f.flags = (m.flags & CAN_MSG_BRS) ? CANFD_BRS : 0;
    std::memcpy(buf, &f, CANFD_MTU);
    return CANFD_MTU;
  }
  std::memcpy(buf, &f, CAN_MTU);
  return CAN_MTU;
}

inline int fake_socket(int, int, int) {
  if (bus()->fail_socket) {
    errno = EACCES;
    return -1;
  }
  return 42;
}
inline int fake_bind(int, const struct sockaddr *, socklen_t) { return 0; }
inline int fake_setsockopt(int, int, int, const void *, socklen_t) { return 0; }
inline int fake_ioctl(int, unsigned long req, void *arg) {
  ifreq *r = static_cast<ifreq *>(arg);
  if (req == SIOCGIFINDEX) r->ifr_ifindex = 7;
  if (req == SIOCGIFMTU) r->ifr_mtu = bus()->mtu;
  return 0;
}
inline ssize_t fake_send(int, const void *buf, size_t len, int) {
  FakeBus *b = bus();
  if (b->fail_sends_after_syncs >= 0 && b->syncs_sent >= (uint64_t)b->fail_sends_after_syncs) {
    b->fail_sends_after_syncs = -1;
  } else if (b->fail_sends_after_syncs < 0 && b->fail_sends > 0) {
    b->fail_sends--;
    errno = ENOBUFS;
    return -1;
  }
  can_msg m;
  toMsg(buf, len, &m);
  b->log.push_back({b->now_ns, true, m});
  bus_sim_rx(b->sim.get(), &m, b->now_ns);
  b->logQueued();
  if (m.id == CANP_COB_SYNC && !(m.flags & CAN_MSG_ERR)) {
    b->syncs_sent++;
    b->advance(b->period_ns);
  }
  return (ssize_t)len;
}
inline ssize_t fake_recv(int, void *buf, size_t, int) {
  FakeBus *b = bus();
  can_msg m;
  if (!bus_sim_pop(b->sim.get(), &m)) {
    errno = EAGAIN;
    return -1;
  }
  b->logged--;
  return (ssize_t)fromMsg(m, buf);
}
inline int fake_poll(struct pollfd *p, nfds_t, int timeout_ms) {
  FakeBus *b = bus();
  b->tick();
  for (int k = 0; b->sim->out_n == 0 && k < timeout_ms; k++) b->advance(1000000ull);
  p->revents = b->sim->out_n ? POLLIN : 0;
  return b->sim->out_n ? 1 : 0;
}
inline int fake_close(int) { return 0; }
inline int fake_clock(clockid_t, struct timespec *ts) {
  uint64_t t = bus()->now_ns;
  ts->tv_sec = (time_t)(t / 1000000000ull);
  ts->tv_nsec = (long)(t % 1000000000ull);
  return 0;
}

inline const can_sys *fakeSys() {
  static const can_sys s = {fake_socket, fake_bind, fake_setsockopt, fake_ioctl, fake_send,
                            fake_recv,   fake_poll, fake_close,      fake_clock};
  return &s;
}

// Sets up a fresh bus with the given faults (pa10-sim syntax, one per line)
// and makes pa10_can use it for the next hal_open(). Returns "" or an error.
// multi_axis: the multi-axis profile (needs fd_frames).
inline std::string install(FakeBus &b, const std::vector<std::string> &faults, bool fd_frames,
                           double period_s, bool multi_axis = false) {
  bus() = &b;
  b.period_ns = (uint64_t)(period_s * 1e9 + 0.5);
  static fi_event ev[FI_MAX];
  int n = 0;
  for (const auto &line : faults) {
    char err[200];
    int got = 0;
    if (fi_parse_line(line.c_str(), &ev[n], &got, err, sizeof err) != 0) return err;
    n += got;
  }
  bus_sim_options o{};
  o.backend = "ideal";
  const double q0_deg[6] = {0, 30, 90, 0, 60, 0};
  for (int i = 0; i < 6; i++) o.q0[i] = q0_deg[i] * M_PI / 180.0;
  o.seed = 1;
  o.fd_frames = fd_frames;
  o.multi_axis = multi_axis;
  o.lockstep = 0;
  o.sync_timeout = 0;
  char err[200];
  b.sim->log = nullptr;
  if (bus_sim_open(b.sim.get(), &o, ev, n, err, sizeof err) != 0) return err;
  b.sim_open = true;
  pa10_can_set_sys(fakeSys());
  return "";
}

inline void uninstall(FakeBus &b) {
  pa10_can_set_sys(nullptr);
  if (b.sim_open) bus_sim_close(b.sim.get());
  b.sim_open = false;
  bus() = nullptr;
}

}  // namespace can_test
