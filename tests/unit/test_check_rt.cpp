// test_check_rt.cpp - the readiness report (firmware/core/check_rt.h).
// The kernel's files come from a made-up tree (a directory standing for "/"):
// a PC set up as docs/check-rt.md says passes every system check, and each
// change a real PC can have (no PREEMPT_RT, the control CPU not isolated, an
// SMT sibling at work, RT throttling, limits) fails exactly its check. The CAN
// query and the wake-up measurement run on this machine.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <unistd.h>

extern "C" {
#include "can_link.h"
#include "core/check_rt.h"
}

namespace fs = std::filesystem;

namespace {

struct FakeRoot {
  fs::path dir;
  FakeRoot() {
    dir = fs::temp_directory_path() / ("modicas-checkrt-" + std::to_string(getpid()) + "-" +
                                       std::to_string(counter()++));
    fs::remove_all(dir);
    // An RT-ready PC: 4 CPUs, CPU 2 isolated and tickless, its SMT sibling 3 isolated too.
    put("/sys/kernel/realtime", "1\n");
    put("/proc/sys/kernel/osrelease", "6.1.0-28-rt-amd64\n");
    put("/proc/sys/kernel/version", "#1 SMP PREEMPT_RT Debian 6.1.119-1 (2024-11-22)\n");
    put("/sys/devices/system/clocksource/clocksource0/current_clocksource", "tsc\n");
    put("/proc/sys/kernel/sched_rt_runtime_us", "-1\n");
    put("/dev/cpu_dma_latency", "");
    put("/sys/devices/system/cpu/online", "0-3\n");
    put("/sys/devices/system/cpu/cpu2/cpufreq/scaling_governor", "performance\n");
    put("/sys/devices/system/cpu/isolated", "2-3\n");
    put("/sys/devices/system/cpu/nohz_full", "2-3\n");
    put("/proc/cmdline", "BOOT_IMAGE=/vmlinuz root=/dev/sda2 isolcpus=2,3 nohz_full=2-3 rcu_nocbs=2-3 quiet\n");
    put("/sys/devices/system/cpu/cpu2/topology/thread_siblings_list", "2-3\n");
    put("/proc/self/limits",
        "Limit                     Soft Limit           Hard Limit           Units     \n"
        "Max locked memory         unlimited            unlimited            bytes     \n"
        "Max realtime priority     95                   95                             \n");
    put("/proc/self/status", "Name:\tmodicasd\nCapEff:\t0000000000000000\n");
  }
  ~FakeRoot() { fs::remove_all(dir); }
  static int &counter() {
    static int n = 0;
    return n;
  }
  void put(const std::string &path, const std::string &text) {
    fs::path p = dir / path.substr(1);
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  void rm(const std::string &path) { fs::remove(dir / path.substr(1)); }
  std::string root() const { return dir.string(); }
};

check_rt_expect expect_for(const std::string &root) {
  check_rt_expect e;
  check_rt_expect_default(&e);
  e.root = root.c_str();
  e.cpu = 2;
  e.priority = 80;
  e.measure_s = 0;
  return e;
}

std::map<std::string, check_verdict> verdicts(const check_rt_report &r) {
  std::map<std::string, check_verdict> m;
  for (int i = 0; i < r.n; i++) m[r.item[i].name] = r.item[i].verdict;
  return m;
}

// Runs the system checks; returns the names that failed.
std::map<std::string, check_verdict> run_system(const FakeRoot &fr, int cpu = 2) {
  std::string root = fr.root();
  check_rt_expect e = expect_for(root);
  e.cpu = cpu;
  static check_rt_report r;
  r.n = 0;
  r.failed = 0;
  char err[256];
  EXPECT_EQ(check_rt_system(&e, &r, err, sizeof err), 0) << err;
  return verdicts(r);
}

std::string failed_names(const std::map<std::string, check_verdict> &m) {
  std::string s;
  for (auto &kv : m)
    if (kv.second == CHECK_FAIL) s += (s.empty() ? "" : " ") + kv.first;
  return s;
}

}  // namespace

TEST(CheckRt, CpuListSyntax) {
  EXPECT_TRUE(check_rt_cpulist_has("0-3,8,10-11", 0));
  EXPECT_TRUE(check_rt_cpulist_has("0-3,8,10-11", 3));
  EXPECT_FALSE(check_rt_cpulist_has("0-3,8,10-11", 4));
  EXPECT_TRUE(check_rt_cpulist_has("0-3,8,10-11", 8));
  EXPECT_FALSE(check_rt_cpulist_has("0-3,8,10-11", 9));
  EXPECT_TRUE(check_rt_cpulist_has("0-3,8,10-11", 11));
  EXPECT_FALSE(check_rt_cpulist_has("0-3,8,10-11", 12));
  EXPECT_FALSE(check_rt_cpulist_has("", 0));
  EXPECT_FALSE(check_rt_cpulist_has("(null)", 0));
  EXPECT_TRUE(check_rt_cpulist_has("5", 5));
}

TEST(CheckRt, AReadyPcPassesEverySystemCheck) {
  FakeRoot fr;
  auto v = run_system(fr);
  EXPECT_EQ(failed_names(v), "");
  for (const char *name : {"preempt_rt", "clocksource", "sched_rt_runtime_us", "cpu_dma_latency",
                           "control_cpu", "cpu_governor", "isolcpus", "nohz_full", "rcu_nocbs",
                           "smt_sibling", "memlock", "rtprio"}) {
    ASSERT_TRUE(v.count(name)) << name;
    EXPECT_EQ(v[name], CHECK_PASS) << name;
  }
}

TEST(CheckRt, EachMisconfigurationFailsItsOwnCheck) {
  struct Case {
    const char *what, *path, *text, *fails;
  } cases[] = {
      {"a PREEMPT_DYNAMIC kernel", "/sys/kernel/realtime", nullptr, nullptr},  // see below
      {"hpet", "/sys/devices/system/clocksource/clocksource0/current_clocksource", "hpet\n",
       "clocksource"},
      {"RT throttling", "/proc/sys/kernel/sched_rt_runtime_us", "950000\n", "sched_rt_runtime_us"},
      {"powersave", "/sys/devices/system/cpu/cpu2/cpufreq/scaling_governor", "powersave\n",
       "cpu_governor"},
      {"CPU 2 not isolated", "/sys/devices/system/cpu/isolated", "3\n", "isolcpus"},
      {"sibling not isolated", "/sys/devices/system/cpu/isolated", "2\n", "smt_sibling"},
      {"memlock 8 MiB, no CAP_IPC_LOCK", "/proc/self/limits",
       "Max locked memory         8388608              8388608              bytes\n"
       "Max realtime priority     95                   95\n",
       "memlock"},
      {"rtprio 0, no CAP_SYS_NICE", "/proc/self/limits",
       "Max locked memory         unlimited            unlimited            bytes\n"
       "Max realtime priority     0                    0\n",
       "rtprio"},
      {"CPU 2 offline", "/sys/devices/system/cpu/online", "0-1,3\n", "control_cpu"},
  };
  for (const Case &c : cases) {
    if (!c.fails) continue;
    FakeRoot fr;
    fr.put(c.path, c.text);
    EXPECT_EQ(failed_names(run_system(fr)), c.fails) << c.what;
  }
  {  // not PREEMPT_RT: both the realtime flag and the version string say so
    FakeRoot fr;
    fr.rm("/sys/kernel/realtime");
    fr.put("/proc/sys/kernel/version", "#1 SMP PREEMPT_DYNAMIC Debian 6.1.119-1\n");
    EXPECT_EQ(failed_names(run_system(fr)), "preempt_rt");
  }
  {  // an older RT kernel without /sys/kernel/realtime: the version string counts
    FakeRoot fr;
    fr.rm("/sys/kernel/realtime");
    EXPECT_EQ(failed_names(run_system(fr)), "");
  }
  {  // no nohz_full: nohz_full fails; rcu_nocbs still passes from the command line
    FakeRoot fr;
    fr.put("/sys/devices/system/cpu/nohz_full", "(null)\n");
    EXPECT_EQ(failed_names(run_system(fr)), "nohz_full");
    fr.put("/proc/cmdline", "root=/dev/sda2 isolcpus=2,3\n");
    EXPECT_EQ(failed_names(run_system(fr)), "nohz_full rcu_nocbs");
  }
  {  // rcu_nocbs implied by nohz_full
    FakeRoot fr;
    fr.put("/proc/cmdline", "root=/dev/sda2 isolcpus=2,3 nohz_full=2-3\n");
    EXPECT_EQ(failed_names(run_system(fr)), "");
  }
  {  // the limits are passed by capabilities too (root without LimitMEMLOCK)
    FakeRoot fr;
    fr.put("/proc/self/limits",
           "Max locked memory         65536                65536                bytes\n"
           "Max realtime priority     0                    0\n");
    fr.put("/proc/self/status", "CapEff:\t0000000000804000\n");  // CAP_IPC_LOCK | CAP_SYS_NICE
    EXPECT_EQ(failed_names(run_system(fr)), "");
  }
  {  // no cpu_dma_latency device
    FakeRoot fr;
    fr.rm("/dev/cpu_dma_latency");
    EXPECT_EQ(failed_names(run_system(fr)), "cpu_dma_latency");
  }
  {  // no cpufreq driver at all: the firmware sets the frequency, not a failure
    FakeRoot fr;
    fr.rm("/sys/devices/system/cpu/cpu2/cpufreq/scaling_governor");
    EXPECT_EQ(failed_names(run_system(fr)), "");
  }
}

TEST(CheckRt, NoControlCpuFailsAndSkipsTheCpuChecks) {
  FakeRoot fr;
  auto v = run_system(fr, -1);
  EXPECT_EQ(failed_names(v), "control_cpu");
  for (const char *name : {"cpu_governor", "isolcpus", "nohz_full", "rcu_nocbs", "smt_sibling"})
    EXPECT_EQ(v[name], CHECK_SKIP) << name;
}

TEST(CheckRt, CanChecksSkipWithoutCanAndFailOnAnInterfaceThatIsNoController) {
  check_rt_expect e = expect_for("");
  static check_rt_report r;
  char err[256];
  r.n = r.failed = 0;
  e.can_iface = nullptr;
  ASSERT_EQ(check_rt_can(&e, &r, err, sizeof err), 0);
  auto v = verdicts(r);
  EXPECT_EQ(v.size(), 5u);
  for (auto &kv : v) EXPECT_EQ(kv.second, CHECK_SKIP) << kv.first;

  // The loopback interface exists everywhere and is no CAN controller.
  r.n = r.failed = 0;
  e.can_iface = "lo";
  ASSERT_EQ(check_rt_can(&e, &r, err, sizeof err), 0);
  v = verdicts(r);
  EXPECT_EQ(v["can_link"], CHECK_FAIL);
  EXPECT_EQ(v["can_bitrate"], CHECK_FAIL);
  EXPECT_EQ(v["can_errors"], CHECK_FAIL);

  can_link_info li;
  ASSERT_EQ(can_link_query("lo", &li, err, sizeof err), 0) << err;
  EXPECT_TRUE(li.up);
  EXPECT_EQ(li.has_timing, 0);
  EXPECT_GT(li.mtu, 0);
  // Cross-check the netlink answer against sysfs.
  std::ifstream q("/sys/class/net/lo/tx_queue_len");
  unsigned sys_qlen = 0;
  ASSERT_TRUE(q >> sys_qlen);
  EXPECT_EQ(li.txqueuelen, sys_qlen);
  std::ifstream m("/sys/class/net/lo/mtu");
  int sys_mtu = 0;
  ASSERT_TRUE(m >> sys_mtu);
  EXPECT_EQ(li.mtu, sys_mtu);

  EXPECT_EQ(can_link_query("nosuchcan7", &li, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("no such network interface"), std::string::npos) << err;
  r.n = r.failed = 0;
  e.can_iface = "nosuchcan7";
  ASSERT_EQ(check_rt_can(&e, &r, err, sizeof err), 0);
  EXPECT_EQ(verdicts(r)["can_link"], CHECK_FAIL);
}

TEST(CheckRt, TheMeasurementCountsEveryWakeUpAndOrdersItsPercentiles) {
  check_rt_expect e = expect_for("");
  e.cpu = 0;
  e.period_s = 1e-3;
  e.measure_s = 0.2;
  static check_rt_report r;
  r.n = r.failed = 0;
  char err[256];
  ASSERT_EQ(check_rt_latency(&e, &r, err, sizeof err), 0) << err;
  ASSERT_EQ(r.measured, 1);
  EXPECT_EQ(r.samples, 200u);
  uint64_t total = 0;
  for (uint64_t h : r.hist) total += h;
  EXPECT_EQ(total, r.samples);
  EXPECT_GE(r.late_p50_s, 0.0);
  EXPECT_LE(r.late_p50_s, r.late_p99_s);
  EXPECT_LE(r.late_p99_s, r.late_max_s + 1e-6);  // percentiles are 1 us bin centres
  ASSERT_EQ(r.n, 1);
  EXPECT_STREQ(r.item[0].name, "wakeup_latency");
  // The verdict follows the numbers (whatever this shared machine gives).
  bool within = r.fifo && r.pinned && r.late_p99_s <= e.late_p99_max_s &&
                r.late_max_s <= e.late_max_max_s;
  EXPECT_EQ(r.item[0].verdict, within ? CHECK_PASS : CHECK_FAIL);

  r.n = r.failed = 0;
  e.measure_s = 0;
  ASSERT_EQ(check_rt_latency(&e, &r, err, sizeof err), 0);
  EXPECT_EQ(r.item[0].verdict, CHECK_SKIP);
  e.measure_s = 1;
  e.period_s = 1e-7;
  EXPECT_EQ(check_rt_latency(&e, &r, err, sizeof err), -1);
}

TEST(CheckRt, JsonNamesEveryCheckAndTheVerdict) {
  FakeRoot fr;
  std::string root = fr.root();
  check_rt_expect e = expect_for(root);
  fr.put("/sys/devices/system/cpu/isolated", "3\n");
  static check_rt_report r;
  char err[256];
  ASSERT_EQ(check_rt_run(&e, &r, err, sizeof err), 0) << err;
  char *buf = nullptr;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  check_rt_write_json(f, &r);
  fclose(f);
  std::string js(buf, len);
  free(buf);
  EXPECT_NE(js.find("\"ready\": false"), std::string::npos) << js;
  EXPECT_NE(js.find("\"failed\": [\"isolcpus\"]"), std::string::npos) << js;
  EXPECT_NE(js.find("\"wakeup_latency\": {\"verdict\": \"skip\""), std::string::npos) << js;
  for (int i = 0; i < r.n; i++)
    EXPECT_NE(js.find(std::string("\"") + r.item[i].name + "\": {\"verdict\""), std::string::npos)
        << r.item[i].name;
}
