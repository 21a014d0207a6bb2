// app_gvf.cpp - the GVF planning panel's module (apps_modules.hpp,
// gvf_preview.h): a fixture spec in the scenario syntax (mm, deg) is parsed
// on the server with proto_text into the geometry the 3D view draws before
// anything moves; then started and watched.
//
// Browser -> server, `task` {panel: "gvf", action, spec}:
//   preview {spec}   -> `fixture` {state: "preview", geometry} to every browser
//                       (at=tcp: at the TCP of the latest TCL-ROB packet); a
//                       spec that does not parse is an error reply with the
//                       parser's words. Anyone may preview; nothing moves.
//   start {spec}     a task: GVF through the event consumer; `fixture`
//                       {state: "active", geometry}; the task runs while the
//                       target's sub-state is GVF, reporting the deviation
//                       (`task` text "e 0.42 mm 0.1 deg, switches 1").
//   clear            -> `fixture` {state: "none"} (the view drops the drawing)
//   stop             (the framework's) ends the task and sends STOP: the
//                       arm holds (the fixture ends).
// When the task ends (another command took the arm, STOP, a fault) every
// browser gets `fixture` {state: "ended", geometry}.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "apps_modules.hpp"
#include "console.hpp"

extern "C" {
#include "gvf_preview.h"
#include "proto_wire.h"
}

using nlohmann::json;

namespace {

constexpr int kSubstateGvf = 7;  // TCL-ROB sub-state GVF (docs/protocol.md)

// The TCP pose of the latest TCL-ROB packet: p [m], R row-major.
bool tcp_now(const exec_context &ctx, double p[3], double R[9])
{
  modicas_tel t;
  if (!ctx.latest(0, &t)) return false;
  int np = 0, nq = 0;
  const double *tp = modicas_tel_get(&t, "tcp_p", &np), *q = modicas_tel_get(&t, "tcp_q", &nq);
  if (!tp || !q || np != 3 || nq != 4) return false;
  for (int i = 0; i < 3; i++) p[i] = tp[i];
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                       2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  for (int i = 0; i < 9; i++) R[i] = M[i];
  return true;
}

json geometry(const exec_context &ctx, const std::string &spec, std::string *line)
{
  double p[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  bool have_tcp = tcp_now(ctx, p, R);
  gvf_preview g;
  char err[256] = "";
  if (gvf_preview_parse(spec.c_str(), p, R, &g, err, sizeof err) != 0) throw std::runtime_error(std::string("GVF: ") + err);
  if (g.at_tcp && !have_tcp) throw std::runtime_error("GVF: at=tcp needs the TCP pose: no telemetry yet");
  std::string s = spec;
  size_t b = s.find_first_not_of(" \t");
  s = b == std::string::npos ? "" : s.substr(b);
  *line = (s.compare(0, 4, "GVF ") == 0 || s.compare(0, 4, "gvf ") == 0) ? s : "GVF " + s;
  char *js = gvf_preview_json(&g, line->c_str());
  if (!js) throw std::runtime_error("GVF: out of memory");
  json j = json::parse(js);
  std::free(js);
  return j;
}

class gvf_task : public exec_task {
 public:
  gvf_task(const std::string &line, const json &geom) : line_(line), geom_(geom) {}
  exec_result run(const exec_context &ctx, std::string *text) override
  {
    cev_reply r;
    cev_status st = ctx.command(line_, false, &r);
    if (st != CEV_DONE) {
      *text = std::string("GVF refused: ") + r.reason;
      ctx.broadcast({{"type", "fixture"}, {"state", "ended"}, {"geometry", geom_}});
      return ctx.stopping() ? EXEC_STOPPED : EXEC_FAILED;
    }
    ctx.broadcast({{"type", "fixture"}, {"state", "active"}, {"geometry", geom_}});
    exec_result res = EXEC_DONE;
    int not_gvf = 0;
    std::string why = "the fixture ended";
    for (;;) {
      if (!ctx.sleep(0.1)) {
        char err[128];
        dds_client_send_line(&ctx.con()->dds, "STOP", 5.0, nullptr, err, sizeof err);
        res = EXEC_STOPPED;
        why = "stopped";
        break;
      }
      modicas_tel t;
      if (!ctx.latest(0, &t)) continue;
      int n = 0;
      const double *sub = modicas_tel_get(&t, "substate", &n), *e = modicas_tel_get(&t, "vf_e_pos", &n),
                   *eo = modicas_tel_get(&t, "vf_e_ori", &n), *sw = modicas_tel_get(&t, "switches", &n),
                   *fl = modicas_tel_get(&t, "faults", &n);
      if (fl && *fl != 0) {
        res = EXEC_FAILED;
        why = "a fault was latched";
        break;
      }
      // the sub-state follows the command a few cycles later: end only
      // after it has been something else for 5 reports (0.5 s)
      if (sub && static_cast<int>(*sub) != kSubstateGvf) {
        if (++not_gvf >= 5) break;
        continue;
      }
      not_gvf = 0;
      char buf[128];
      std::snprintf(buf, sizeof buf, "e %.2f mm %.2f deg, switches %d", e ? *e * 1e3 : 0.0,
                    eo ? *eo * 180.0 / M_PI : 0.0, sw ? static_cast<int>(*sw) : 0);
      ctx.progress(0.0, buf);
    }
    ctx.broadcast({{"type", "fixture"}, {"state", "ended"}, {"geometry", geom_}});
    *text = why;
    return res;
  }

 private:
  std::string line_;
  json geom_;
};

class gvf_module : public exec_module {
 public:
  const char *panel() const override { return "gvf"; }
  std::unique_ptr<exec_task> on_message(const exec_context &ctx, const json &m) override
  {
    const std::string a = m.value("action", "");
    if (a == "clear") {
      ctx.broadcast({{"type", "fixture"}, {"state", "none"}});
      return nullptr;
    }
    if (a != "preview" && a != "start") throw std::runtime_error("gvf: unknown action '" + a + "' (preview, start, clear, stop)");
    std::string line;
    json g = geometry(ctx, m.value("spec", ""), &line);
    if (a == "preview") {
      ctx.broadcast({{"type", "fixture"}, {"state", "preview"}, {"geometry", g}});
      return nullptr;
    }
    return std::make_unique<gvf_task>(line, g);
  }
};

}  // namespace

std::unique_ptr<exec_module> make_gvf_module() { return std::make_unique<gvf_module>(); }
