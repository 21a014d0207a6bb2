// app_calib.cpp - the tool calibration panel's module (apps_modules.hpp):
// `modicas calibrate-tool` (host_tools/modicas/calibrate_tool.hpp, thesis
// 5.1) as a console task, with progress, and the GUI handler's example of
// thesis 4.6: while it runs the motion widgets of every browser are blanked
// (blanks_motion()).
//
// Browser -> server, `task` {panel: "calib", action: "start", settle_s?,
// collect_s?, vmax_degs?, amax_degs2?, name?, apply?}; "stop" ends it after
// the move under way (the arm then holds: STOP).
// Server -> every browser: `task` {panel: "calib", progress, text: "pose
// 3/12"}; at the end `calib` {result: {mass_kg, com_mm, sd_mass_kg,
// sd_com_mm, bias_f_n, bias_m_nm, rms_force_n, rms_torque_nm, samples, poses,
// target_time_s, record, applied}} and the final `task` state.
//
// The procedure drives the target through its own libmodicas client (the
// console's DDS options; calibrate_tool() subscribes to both telemetry
// loops and waits on its moves, which the event consumer's shared clients
// must not do); the console's control check was made when the task started.
#include <cstdio>
#include <stdexcept>

#include "apps_modules.hpp"
#include "calibrate_tool.hpp"
#include "console.hpp"

using nlohmann::json;

namespace {

class calib_task : public exec_task {
 public:
  calib_task(const CalibrateToolOptions &o, bool apply) : o_(o), apply_(apply) {}

  exec_result run(const exec_context &ctx, std::string *text) override
  {
    console *c = ctx.con();
    modicas_options mo;
    modicas_options_default(&mo);
    mo.domain = c->opt.domain;
    mo.partition = c->opt.partition.empty() ? nullptr : c->opt.partition.c_str();
    mo.security = c->opt.security.empty() ? nullptr : c->opt.security.c_str();
    mo.connect_timeout_s = c->opt.connect_timeout_s;
    mo.commands = 1;
    modicas_client *m = nullptr;
    char e[256] = "";
    ctx.progress(0.0, "connecting");
    if (modicas_open(&mo, &m, e, sizeof e) != MODICAS_OK) {
      *text = std::string("calibration: ") + e;
      return EXEC_FAILED;
    }
    CalibrateToolOptions o = o_;
    o.config = c->opt.config;
    o.progress = [&ctx](int pose, int n) {
      ctx.progress(n > 0 ? static_cast<double>(pose) / n : 0.0,
                   pose < n ? "pose " + std::to_string(pose + 1) + "/" + std::to_string(n) : "solved");
    };
    o.cancelled = [&ctx] { return ctx.stopping(); };
    CalibrateToolResult r;
    std::string err;
    int rc = calibrate_tool(m, o, &r, &err);
    if (rc != MODICAS_OK) {
      if (ctx.stopping()) {
        char se[128];
        dds_client_send_line(&c->dds, "STOP", 5.0, nullptr, se, sizeof se);
      }
      modicas_close(m);
      *text = "calibration: " + err;
      return ctx.stopping() ? EXEC_STOPPED : EXEC_FAILED;
    }
    modicas_close(m);
    bool applied = false;
    std::string apply_err;
    if (apply_) {
      char line[160];
      std::snprintf(line, sizeof line, "SET tool %.17g %.17g %.17g %.17g", r.mass, r.com[0] * 1e3, r.com[1] * 1e3,
                    r.com[2] * 1e3);
      cev_reply rep;
      applied = ctx.command(line, false, &rep) == CEV_DONE;
      if (!applied) apply_err = rep.reason;
    }
    json res{{"mass_kg", r.mass},
             {"com_mm", {r.com[0] * 1e3, r.com[1] * 1e3, r.com[2] * 1e3}},
             {"sd_mass_kg", r.sd_mass},
             {"sd_com_mm", {r.sd_com[0] * 1e3, r.sd_com[1] * 1e3, r.sd_com[2] * 1e3}},
             {"bias_f_n", {r.bias[0], r.bias[1], r.bias[2]}},
             {"bias_m_nm", {r.bias[3], r.bias[4], r.bias[5]}},
             {"rms_force_n", r.rms_force},
             {"rms_torque_nm", r.rms_torque},
             {"samples", r.samples},
             {"poses", r.poses},
             {"target_time_s", r.target_time_s},
             {"record", r.record},
             {"applied", applied}};
    ctx.broadcast({{"type", "calib"}, {"result", res}});
    char buf[200];
    std::snprintf(buf, sizeof buf, "mass %.3f kg, com %.1f %.1f %.1f mm (%d poses)%s", r.mass, r.com[0] * 1e3,
                  r.com[1] * 1e3, r.com[2] * 1e3, r.poses, applied ? ", applied" : "");
    *text = buf;
    if (apply_ && !applied) {
      *text += "; SET tool failed: " + apply_err;
      return EXEC_FAILED;
    }
    return EXEC_DONE;
  }

 private:
  CalibrateToolOptions o_;
  bool apply_;
};

class calib_module : public exec_module {
 public:
  const char *panel() const override { return "calib"; }
  bool blanks_motion() const override { return true; }
  std::unique_ptr<exec_task> on_message(const exec_context &ctx, const json &m) override
  {
    (void)ctx;
    const std::string a = m.value("action", "");
    if (a != "start") throw std::runtime_error("calib: unknown action '" + a + "' (start, stop)");
    CalibrateToolOptions o;
    o.settle_s = m.value("settle_s", o.settle_s);
    o.collect_s = m.value("collect_s", o.collect_s);
    o.vmax_deg_s = m.value("vmax_degs", o.vmax_deg_s);
    o.amax_deg_s2 = m.value("amax_degs2", o.amax_deg_s2);
    o.name = m.value("name", o.name);
    if (!(o.settle_s >= 0 && o.settle_s <= 60) || !(o.collect_s >= 0.01 && o.collect_s <= 600) ||
        !(o.vmax_deg_s >= 0.1 && o.vmax_deg_s <= 90) || !(o.amax_deg_s2 >= 0.1 && o.amax_deg_s2 <= 360))
      throw std::runtime_error("calib: settle 0..60 s, collect 0.01..600 s, vmax 0.1..90 deg/s, amax 0.1..360 deg/s^2");
    if (o.name.empty() || o.name.size() > kToolNameMax || o.name.find_first_of(" \t=;#") != std::string::npos)
      throw std::runtime_error("calib: the tool's name is 1..31 characters without blanks, '=', ';' or '#'");
    return std::make_unique<calib_task>(o, m.value("apply", false));
  }
};

}  // namespace

std::unique_ptr<exec_module> make_calib_module() { return std::make_unique<calib_module>(); }
