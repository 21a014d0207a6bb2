// app_teach.cpp - the teach panel's module (apps_modules.hpp, teach.h).
//
// Browser -> server, `task` {panel: "teach", action, ...}:
//   list                          -> `teach` to this browser
//   store {name}                  the current pose (the latest TCL-ROB packet)
//   move {from, to} | delete {index} | rename {index, name}
//   save {file} | load {file}     teach files in the module's directory
//   play {mode: "ptp"|"lin", from?, to?}  a task: one move after another;
//                                 after each, `teach_reached` {index, name, q_deg}
//   stop                          (the framework's) ends the play
// Server -> every browser after each change: `teach` {poses: [{name, q_deg,
// tcp_mm, rpy_deg}], files: [...], file, dir}; while playing, `task`
// {panel: "teach", progress, text: "pose 2/3 b"} and a final state.
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

#include "apps_modules.hpp"
#include "console.hpp"

extern "C" {
#include "teach.h"
}

using nlohmann::json;

namespace {

constexpr double kRad2Deg = 180.0 / 3.14159265358979323846;

int mkdir_p(const std::string &dir)
{
  std::string p;
  for (size_t i = 0; i <= dir.size(); i++) {
    if (i == dir.size() || (dir[i] == '/' && i > 0)) {
      p = dir.substr(0, i);
      if (mkdir(p.c_str(), 0755) != 0 && errno != EEXIST) return -1;
    }
  }
  return 0;
}

struct teach_state {
  std::mutex mu;
  teach_list list;
  std::string dir;
  std::string file;   // last saved or loaded
};

json list_json(teach_state *s)
{
  json poses = json::array();
  for (int i = 0; i < s->list.n; i++) {
    const teach_pose &p = s->list.pose[i];
    json q = json::array(), t = json::array(), r = json::array();
    for (int j = 0; j < 6; j++) q.push_back(p.q[j] * kRad2Deg);
    for (int j = 0; j < 3; j++) t.push_back(p.p[j] * 1e3);
    for (int j = 0; j < 3; j++) r.push_back(p.rpy[j] * kRad2Deg);
    poses.push_back({{"name", p.name}, {"q_deg", q}, {"tcp_mm", t}, {"rpy_deg", r}});
  }
  char names[64][TEACH_FILE_MAX + 6];
  int n = teach_list_files(s->dir.c_str(), names, 64);
  json files = json::array();
  for (int i = 0; i < n; i++) files.push_back(names[i]);
  return {{"type", "teach"}, {"poses", poses}, {"files", files}, {"file", s->file}, {"dir", s->dir}};
}

class play_task : public exec_task {
 public:
  play_task(const teach_list &l, teach_mode mode, int first, int last) : list_(l)
  {
    if (teach_play_begin(&p_, &list_, mode, first, last) != TEACH_OK)
      throw std::runtime_error(l.n == 0 ? "the list is empty" : "no such poses to play");
  }
  exec_result run(const exec_context &ctx, std::string *text) override
  {
    char line[256];
    while (teach_play_line(&p_, &list_, line, sizeof line) == TEACH_OK) {
      const int total = p_.last - p_.first + 1;
      ctx.progress(teach_play_progress(&p_), "pose " + std::to_string(p_.reached + 1) + "/" +
                                                 std::to_string(total) + " " + list_.pose[p_.next].name);
      cev_reply r;
      cev_status st = ctx.command(line, true, &r);
      if (ctx.stopping()) {
        teach_play_stop(&p_);
        break;
      }
      const int index = p_.next;
      teach_play_result(&p_, st == CEV_DONE, r.reason);
      if (st == CEV_DONE) reached(ctx, index);
    }
    if (p_.state == TEACH_PLAY_STOPPED || ctx.stopping()) {
      *text = "stopped after " + std::to_string(p_.reached) + " poses";
      // the move under way ends too: the arm holds where it is
      char err[256];
      dds_client_send_line(&ctx.con()->dds, "STOP", 5.0, nullptr, err, sizeof err);
      return EXEC_STOPPED;
    }
    if (p_.state == TEACH_PLAY_FAILED) {
      *text = std::string("pose ") + list_.pose[p_.next].name + ": " + p_.reason;
      return EXEC_FAILED;
    }
    *text = std::to_string(p_.reached) + " poses reached";
    return EXEC_DONE;
  }

 private:
  // `teach_reached` {index, name, q_deg}: the joints the target measured when
  // the move's TSK-DONE came (the latest TCL-ROB packet), for the page and
  // the tests.
  void reached(const exec_context &ctx, int index) const
  {
    modicas_tel t;
    int n = 0;
    const double *q = ctx.latest(0, &t) ? modicas_tel_get(&t, "q", &n) : nullptr;
    json qd = json::array();
    for (int j = 0; q && j < n; j++) qd.push_back(q[j] * kRad2Deg);
    ctx.broadcast({{"type", "teach_reached"}, {"index", index}, {"name", list_.pose[index].name}, {"q_deg", qd}});
  }
  teach_list list_;
  teach_player p_{};
};

class teach_module : public exec_module {
 public:
  explicit teach_module(const std::string &dir) : s_(std::make_shared<teach_state>())
  {
    teach_init(&s_->list);
    s_->dir = dir;
    mkdir_p(dir);
  }
  const char *panel() const override { return "teach"; }

  std::unique_ptr<exec_task> on_message(const exec_context &ctx, const json &m) override
  {
    const std::string a = m.value("action", "");
    if (a == "list") {
      std::lock_guard<std::mutex> g(s_->mu);
      ctx.send(list_json(s_.get()));
      return nullptr;
    }
    if (!ctx.holds_control()) throw std::runtime_error("this browser does not hold control (take control first)");
    char err[512] = "";
    if (a == "play") {
      std::string mode = m.value("mode", "ptp");
      if (mode != "ptp" && mode != "lin") throw std::runtime_error("mode: ptp or lin");
      std::lock_guard<std::mutex> g(s_->mu);
      return std::make_unique<play_task>(s_->list, mode == "lin" ? TEACH_LIN : TEACH_PTP, m.value("from", 0),
                                         m.value("to", -1));
    }
    std::lock_guard<std::mutex> g(s_->mu);
    int rc = TEACH_OK;
    if (a == "store") {
      modicas_tel t;
      if (!ctx.latest(0, &t)) throw std::runtime_error("no telemetry from the target yet");
      int nq = 0, np = 0, nr = 0;
      const double *q = modicas_tel_get(&t, "q", &nq), *p = modicas_tel_get(&t, "tcp_p", &np),
                   *r = modicas_tel_get(&t, "tcp_q", &nr);
      if (!q || !p || !r || nq != 6 || np != 3 || nr != 4) throw std::runtime_error("telemetry without q, tcp_p, tcp_q");
      double rpy[3];
      teach_quat_to_rpy(r, rpy);
      std::string name = m.value("name", "");
      if (name.empty()) name = "P" + std::to_string(s_->list.n + 1);
      rc = teach_store(&s_->list, name.c_str(), q, p, rpy);
    } else if (a == "move") {
      rc = teach_move(&s_->list, m.value("from", -1), m.value("to", -1));
    } else if (a == "delete") {
      rc = teach_delete(&s_->list, m.value("index", -1));
    } else if (a == "rename") {
      rc = teach_rename(&s_->list, m.value("index", -1), m.value("name", "").c_str());
    } else if (a == "clear") {
      teach_init(&s_->list);
    } else if (a == "save" || a == "load") {
      std::string f = m.value("file", "");
      rc = a == "save" ? teach_save(&s_->list, s_->dir.c_str(), f.c_str(), err, sizeof err)
                       : teach_load(&s_->list, s_->dir.c_str(), f.c_str(), err, sizeof err);
      if (rc == TEACH_OK) s_->file = f;
    } else {
      throw std::runtime_error("teach: unknown action '" + a + "'");
    }
    if (rc != TEACH_OK) {
      static const char *const why[] = {"", "the list is full", "a bad name (1..31 printable characters, no blank)",
                                        "no such pose", "file error", "not a teach file", "a number not finite",
                                        "the list is empty"};
      std::string w = err[0] ? err : (-rc < 8 ? why[-rc] : "error");
      throw std::runtime_error("teach " + a + ": " + w);
    }
    ctx.broadcast(list_json(s_.get()));
    return nullptr;
  }

 private:
  std::shared_ptr<teach_state> s_;
};

}  // namespace

std::string teach_default_dir(const std::string &dir)
{
  if (!dir.empty()) return dir;
  const char *env = getenv("MODICAS_TEACH_DIR");
  if (env && *env) return env;
  char exe[PATH_MAX];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) return "build/console/teach";
  exe[n] = '\0';
  std::string d(exe);
  d = d.substr(0, d.rfind('/'));   // .../bin
  if (d.compare(0, 5, "/usr/") != 0 && d.compare(0, 5, "/opt/") != 0) return d + "/../console/teach";
  // installed: the user's data directory (XDG), not beside the program
  const char *xdg = getenv("XDG_DATA_HOME"), *home = getenv("HOME");
  if (xdg && *xdg) return std::string(xdg) + "/modicas/teach";
  return std::string(home && *home ? home : "/tmp") + "/.local/share/modicas/teach";
}

std::unique_ptr<exec_module> make_teach_module(const std::string &dir)
{
  return std::make_unique<teach_module>(teach_default_dir(dir));
}
