// The systemd notification side of modicasd (firmware/comm/svc_notify.h) and
// the service's configuration keys ([can], [executive] service_cpus).
// Oracle: a datagram socket bound by the test reads what was sent, byte for
// byte; the watchdog gate is driven with hand-made tick/beat sequences.
#include <gtest/gtest.h>

#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

extern "C" {
#include "comm/svc_notify.h"
#include "core/config.h"
}

namespace {

struct Listener {
  int fd = -1;
  std::string path;
  explicit Listener(bool abstract) {
    fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::string name = "modicas-svc-test-" + std::to_string(getpid());
    socklen_t len;
    if (abstract) {
      path = "@" + name;
      memcpy(a.sun_path + 1, name.data(), name.size());
      len = offsetof(sockaddr_un, sun_path) + 1 + name.size();
    } else {
      path = "/tmp/" + name + ".sock";
      unlink(path.c_str());
      memcpy(a.sun_path, path.data(), path.size());
      len = offsetof(sockaddr_un, sun_path) + path.size() + 1;
    }
    EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr *>(&a), len), 0);
  }
  ~Listener() {
    close(fd);
    if (path[0] == '/') unlink(path.c_str());
  }
  // "" when nothing is waiting
  std::string take() {
    char buf[512];
    ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
  }
};

}  // namespace

TEST(SvcNotify, WithoutASocketEverythingIsANoOp) {
  svc_notify n;
  char err[128];
  ASSERT_EQ(svc_notify_open(&n, nullptr, "100000", nullptr, getpid(), err, sizeof err), 0);
  EXPECT_EQ(n.fd, -1);
  EXPECT_EQ(svc_notify_send(&n, "READY=1"), 0);
  EXPECT_FALSE(svc_watchdog_enabled(&n));
  EXPECT_EQ(svc_watchdog_poll(&n, 10.0, 5, 1, 1, 5), 0);
  ASSERT_EQ(svc_notify_open(&n, "", nullptr, nullptr, getpid(), err, sizeof err), 0);
  EXPECT_EQ(n.fd, -1);
  svc_notify_close(&n);
}

TEST(SvcNotify, SendsToAPathAndToAnAbstractName) {
  for (bool abstract : {false, true}) {
    Listener l(abstract);
    svc_notify n;
    char err[128];
    ASSERT_EQ(svc_notify_open(&n, l.path.c_str(), nullptr, nullptr, getpid(), err, sizeof err), 0) << err;
    EXPECT_EQ(svc_notify_send(&n, "READY=1\nSTATUS=x"), 0);
    EXPECT_EQ(l.take(), "READY=1\nSTATUS=x") << l.path;
    EXPECT_FALSE(svc_watchdog_enabled(&n));  // no WATCHDOG_USEC
    svc_notify_close(&n);
  }
}

TEST(SvcNotify, RefusesBadEnvironment) {
  svc_notify n;
  char err[128];
  EXPECT_EQ(svc_notify_open(&n, "relative/path", nullptr, nullptr, getpid(), err, sizeof err), -1);
  EXPECT_EQ(n.fd, -1);
  EXPECT_EQ(svc_notify_open(&n, "/tmp/x", "12abc", nullptr, getpid(), err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("WATCHDOG_USEC"), std::string::npos) << err;
  EXPECT_EQ(svc_notify_open(&n, "/tmp/x", "0", nullptr, getpid(), err, sizeof err), -1);
  std::string longname = "/" + std::string(200, 'a');
  EXPECT_EQ(svc_notify_open(&n, longname.c_str(), nullptr, nullptr, getpid(), err, sizeof err), -1);
}

TEST(SvcNotify, WatchdogPidOfAnotherProcessTurnsTheWatchdogOff) {
  Listener l(false);
  svc_notify n;
  char err[128];
  std::string other = std::to_string(getpid() + 1), self = std::to_string(getpid());
  ASSERT_EQ(svc_notify_open(&n, l.path.c_str(), "200000", other.c_str(), getpid(), err, sizeof err), 0);
  EXPECT_FALSE(svc_watchdog_enabled(&n));
  svc_notify_close(&n);
  ASSERT_EQ(svc_notify_open(&n, l.path.c_str(), "200000", self.c_str(), getpid(), err, sizeof err), 0);
  EXPECT_TRUE(svc_watchdog_enabled(&n));
  EXPECT_DOUBLE_EQ(n.interval_s, 0.2);
  svc_notify_close(&n);
}

// WATCHDOG_USEC = 1 s: due every 0.5 s. Time advances by 0.1 s per poll.
TEST(SvcWatchdog, PingsAtHalfTheIntervalOnlyWithProgressOfBoth) {
  Listener l(false);
  svc_notify n;
  char err[128];
  ASSERT_EQ(svc_notify_open(&n, l.path.c_str(), "1000000", nullptr, getpid(), err, sizeof err), 0);
  double t = 0.0;
  uint64_t tick = 0, beat = 0;
  EXPECT_EQ(svc_watchdog_poll(&n, t, tick, 1, 1, beat), 0);  // first look
  // all well: a ping at t = 0.5, 1.0, 1.5
  int pings = 0;
  for (int i = 1; i <= 15; i++) {
    t = 0.1 * i;
    int r = svc_watchdog_poll(&n, t + 1e-9, ++tick, 1, 1, ++beat);
    if (r == 1) {
      pings++;
      EXPECT_EQ(l.take(), "WATCHDOG=1");
      EXPECT_EQ(i % 5, 0) << "ping at poll " << i;
    } else {
      EXPECT_EQ(r, 0) << i;
    }
  }
  EXPECT_EQ(pings, 3);
  // the comm beat stops (SIGSTOP): withheld from the next due time on
  for (int i = 16; i <= 30; i++) {
    int r = svc_watchdog_poll(&n, 0.1 * i + 1e-9, ++tick, 1, 1, beat);
    EXPECT_NE(r, 1) << i;
    if (i >= 20) {
      EXPECT_EQ(r, 2) << i;
    }
  }
  EXPECT_EQ(l.take(), "");
  // the supervisor replaced the child: its beat starts again from 0
  EXPECT_EQ(svc_watchdog_poll(&n, 3.1, ++tick, 1, 0, 0), 2);  // no child yet
  EXPECT_EQ(svc_watchdog_poll(&n, 3.2, ++tick, 1, 1, 1), 1);  // a beat of the new one
  EXPECT_EQ(l.take(), "WATCHDOG=1");
  // the cycle stops (tick unchanged) while comm goes on: withheld too
  beat = 1;
  for (int i = 33; i <= 45; i++) {
    int r = svc_watchdog_poll(&n, 0.1 * i + 1e-9, tick, 1, 1, ++beat);
    EXPECT_NE(r, 1) << i;
  }
  EXPECT_EQ(l.take(), "");
  EXPECT_GT(n.withheld, 0u);
  // the cycle moves again: both have moved since the last ping
  EXPECT_EQ(svc_watchdog_poll(&n, 5.0, ++tick, 1, 1, beat), 1);
  EXPECT_EQ(l.take(), "WATCHDOG=1");
  // a child that beats while not ready (not alive) does not count
  EXPECT_EQ(svc_watchdog_poll(&n, 5.6, ++tick, 1, 0, ++beat), 2);
  EXPECT_EQ(svc_watchdog_poll(&n, 5.7, ++tick, 1, 0, ++beat), 2);
  // without a comm process (DDS off) the cycle alone decides
  EXPECT_EQ(svc_watchdog_poll(&n, 5.8, ++tick, 0, 0, beat), 1);
  EXPECT_EQ(l.take(), "WATCHDOG=1");
  EXPECT_EQ(n.pings, 6u);
  svc_notify_close(&n);
}

TEST(ServiceConfig, CanKeysAndServiceCpusAreReadAndChecked) {
  modicas_config c;
  config_defaults(&c);
  EXPECT_EQ(c.can_bitrate, 1000000);
  EXPECT_EQ(c.can_data_bitrate, 0);
  EXPECT_EQ(c.can_restart_ms, 100);
  EXPECT_EQ(c.can_txqueuelen, 1000);
  EXPECT_STREQ(c.service_cpus, "");
  char err[256];
  ASSERT_EQ(config_load_string(&c,
                               "[executive]\nservice_cpus = 0 2-3\n[can]\nbitrate = 500000\n"
                               "data_bitrate = 5000000\nrestart_ms = 50\ntxqueuelen = 128\n",
                               "t.ini", err, sizeof err),
            0)
      << err;
  EXPECT_EQ(c.can_bitrate, 500000);
  EXPECT_EQ(c.can_data_bitrate, 5000000);
  EXPECT_EQ(c.can_restart_ms, 50);
  EXPECT_EQ(c.can_txqueuelen, 128);
  EXPECT_STREQ(c.service_cpus, "0 2-3");
  EXPECT_EQ(config_load_string(&c, "[can]\nbitrate = 2000000\n", "t.ini", err, sizeof err), -1);
  EXPECT_EQ(config_load_string(&c, "[can]\nbitrate = 1000000\ndata_bitrate = 500000\n", "t.ini", err,
                               sizeof err),
            -1);
  EXPECT_NE(std::string(err).find("data_bitrate"), std::string::npos) << err;
  EXPECT_EQ(config_load_string(&c, "[executive]\nservice_cpus = all\n", "t.ini", err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("service_cpus"), std::string::npos) << err;
  EXPECT_EQ(config_load_string(&c, "[can]\ntxqueuelen = 0\n", "t.ini", err, sizeof err), -1);
  // the shipped file carries the defaults
  modicas_config f, d;
  config_defaults(&f);
  config_defaults(&d);
  ASSERT_EQ(config_load(&f, MODICAS_SOURCE_DIR "/config/modicasd.ini", err, sizeof err), 0) << err;
  EXPECT_EQ(f.can_bitrate, d.can_bitrate);
  EXPECT_EQ(f.can_data_bitrate, d.can_data_bitrate);
  EXPECT_EQ(f.can_restart_ms, d.can_restart_ms);
  EXPECT_EQ(f.can_txqueuelen, d.can_txqueuelen);
  EXPECT_STREQ(f.service_cpus, d.service_cpus);
}
