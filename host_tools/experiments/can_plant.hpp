// can_plant.hpp - the plant of `make experiments` on the CAN path
// (issue 13 section 1, docs/experiments.md "On the CAN path"): pa10-sim
// with its MuJoCo backend in lockstep on a CAN interface (vcan0 in the VM),
// started for one run, and the simulated hand's wrench and switches sent to
// it every control cycle over its --control socket (an AF_UNIX datagram
// socket; the lines of pa10-sim's --inject syntax without 'at').
//
// Determinism: the hand's line of cycle k is sent from the executive's poll
// hook, before cycle k writes its set points and SYNC; pa10-sim applies
// every waiting control line before it handles a SYNC, so the hand acts in
// the same plant step as with the plant in process (hal_sim_set_hand before
// the cycle). Doubles go as %.17g: exact.
//
// Contract: CanPlant::start() spawns pa10-sim and waits (at most timeout_s
// of wall-clock time) for its --ready file; "" or what failed. send_hand()
// returns false if the datagram could not be sent. stop() (and the
// destructor) ends the pa10-sim it started (SIGTERM, then waits for it) and
// removes its files. Not for the real-time cycle: the experiments run the
// cycle in simulated time.
#pragma once

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

namespace modicas_exp {

struct CanPlantSetup {
  std::string spec;        // modicasd's --can: IFACE,fd,multi_axis,lockstep
  std::string pa10_sim;    // the pa10-sim program
  std::string dir;         // where its control socket, ready file and log go
  double q0[6];            // [rad]
  unsigned long long seed; // the plant's noise seed
  double fts_noise;        // [N] 1 sigma
  double timeout_s = 60;   // for its ready file (a TCG VM is slow)
};

class CanPlant {
 public:
  CanPlant() = default;
  CanPlant(const CanPlant &) = delete;
  CanPlant &operator=(const CanPlant &) = delete;
  ~CanPlant() { stop(); }

  std::string start(const CanPlantSetup &s) {
    std::string iface = s.spec.substr(0, s.spec.find(','));
    bool fd = s.spec.find(",fd") != std::string::npos;
    bool maxis = s.spec.find("multi_axis") != std::string::npos;
    if (s.spec.find("lockstep") == std::string::npos) return "--can needs ,lockstep (the plant runs in simulated time)";
    ctl_path_ = s.dir + "/pa10-sim.ctl";
    ready_ = s.dir + "/pa10-sim.ready";
    log_ = s.dir + "/pa10-sim.log";
    unlink(ready_.c_str());
    char q0[256];
    std::snprintf(q0, sizeof q0, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", s.q0[0] * 180 / M_PI, s.q0[1] * 180 / M_PI,
                  s.q0[2] * 180 / M_PI, s.q0[3] * 180 / M_PI, s.q0[4] * 180 / M_PI, s.q0[5] * 180 / M_PI);
    char seed[32], noise[64];
    std::snprintf(seed, sizeof seed, "%llu", s.seed);
    std::snprintf(noise, sizeof noise, "%.17g", s.fts_noise);
    std::vector<std::string> a = {s.pa10_sim, "--can", iface, "--backend", "mujoco", "--lockstep", "--q0", q0,
                                  "--seed", seed, "--fts-noise", noise, "--control", ctl_path_, "--ready", ready_};
    if (fd) a.push_back("--fd");
    if (maxis) a.push_back("--multi-axis");
    std::vector<char *> argv;
    for (auto &x : a) argv.push_back(&x[0]);
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    int rc = posix_spawn(&pid_, s.pa10_sim.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      pid_ = -1;
      return s.pa10_sim + ": " + std::strerror(rc);
    }
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
      struct stat st;
      if (stat(ready_.c_str(), &st) == 0) break;
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return "pa10-sim exited before it was ready (see " + log_ + ")";
      }
      clock_gettime(CLOCK_MONOTONIC, &t);
      if ((t.tv_sec - t0.tv_sec) + 1e-9 * (t.tv_nsec - t0.tv_nsec) > s.timeout_s) {
        stop();
        return "pa10-sim not ready in time (see " + log_ + ")";
      }
      usleep(10000);
    }
    sock_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (sock_ < 0) {
      stop();
      return std::string("socket: ") + std::strerror(errno);
    }
    std::memset(&addr_, 0, sizeof addr_);
    addr_.sun_family = AF_UNIX;
    if (ctl_path_.size() >= sizeof addr_.sun_path) {
      stop();
      return "control socket path too long: " + ctl_path_;
    }
    std::strcpy(addr_.sun_path, ctl_path_.c_str());
    return "";
  }

  // The hand's wrench at the TCP (base frame) [N, N m] and the switches (0..3).
  bool send_hand(const double w[6], int switches) {
    char b[512];
    int n = std::snprintf(b, sizeof b, "hand %.17g %.17g %.17g %.17g %.17g %.17g\nswitch %d\n", w[0], w[1], w[2],
                          w[3], w[4], w[5], switches);
    return sock_ >= 0 && sendto(sock_, b, (size_t)n, 0, (const struct sockaddr *)&addr_, sizeof addr_) == n;
  }

  void stop() {
    if (sock_ >= 0) close(sock_);
    sock_ = -1;
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status;
      waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    if (!ready_.empty()) unlink(ready_.c_str());
  }

  const std::string &log_path() const { return log_; }

 private:
  pid_t pid_ = -1;
  int sock_ = -1;
  struct sockaddr_un addr_ {};
  std::string ctl_path_, ready_, log_;
};

}  // namespace modicas_exp
