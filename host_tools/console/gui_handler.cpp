// gui_handler.cpp - see gui_handler.hpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include "console.hpp"

using nlohmann::json;

static const double kDeg = M_PI / 180.0;

namespace {
struct bitname {
  uint32_t bit;
  const char *name;
  const char *text;
};
const bitname kFaults[] = {
#define MODICAS_FAULT_BIT(name, bit, text) {1u << (bit), #name, text},
#include "telemetry_bits.def"
};
const bitname kSafety[] = {
#define MODICAS_SAFETY_BIT(name, bit, text) {1u << (bit), #name, text},
#include "telemetry_bits.def"
};

template <size_t N>
json texts_of(const bitname (&t)[N])
{
  json o = json::object();
  for (const auto &b : t) o[b.name] = b.text;
  return o;
}

template <size_t N>
json names_of(uint32_t v, const bitname (&t)[N])
{
  json a = json::array();
  for (const auto &b : t)
    if (v & b.bit) a.push_back(b.name);
  return a;
}

const double *field(const modicas_tel &t, const char *name, int want)
{
  int n = 0;
  const double *v = modicas_tel_get(&t, name, &n);
  return (v && n >= want) ? v : nullptr;
}

// R = Rz(yaw) Ry(pitch) Rx(roll) from the quaternion w x y z [rad].
void quat_rpy(const double *q, double *rpy)
{
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double r11 = 1 - 2 * (y * y + z * z), r21 = 2 * (x * y + w * z), r31 = 2 * (x * z - w * y);
  double r32 = 2 * (y * z + w * x), r33 = 1 - 2 * (x * x + y * y);
  rpy[0] = atan2(r32, r33);
  rpy[1] = -asin(fmax(-1.0, fmin(1.0, r31)));
  rpy[2] = atan2(r21, r11);
}

json arr(const double *v, int n, double scale)
{
  json a = json::array();
  for (int i = 0; i < n; i++) a.push_back(v ? v[i] * scale : 0.0);
  return a;
}

// The widgets and the command kind each sends (Fig. 4.6 decides by state).
struct widget {
  const char *name;
  int kind;
  bool motion;
};
const widget kWidgets[] = {
    {"init", PROTO_CMD_INIT, false},   {"start", PROTO_CMD_START, false}, {"stop", PROTO_CMD_STOP, false},
    {"unlock", PROTO_CMD_UNLOCK, false}, {"reset", PROTO_CMD_RESET, false}, {"abort", PROTO_CMD_ABORT, false},
    {"exit", PROTO_CMD_EXIT, false},   {"get", PROTO_CMD_GET, false},     {"set", PROTO_CMD_SET, false},
    {"ptp", PROTO_CMD_PTP, true},      {"lin", PROTO_CMD_LIN, true},      {"cvel", PROTO_CMD_CVEL, true},
    {"jvel", PROTO_CMD_JVEL, true},    {"jog", PROTO_CMD_JVEL, true},     {"gvf", PROTO_CMD_GVF, true},
};

// firmware/core/command.c, cmd_allowed (the target's table; the host only
// mirrors it to disable widgets, the target checks every command itself).
bool allowed(int state, int k)
{
  switch (state) {
    case PROTO_STATE_CONFIG: return k == PROTO_CMD_INIT || k == PROTO_CMD_GET || k == PROTO_CMD_EXIT;
    case PROTO_STATE_WAIT:
      return k == PROTO_CMD_INIT || k == PROTO_CMD_SET || k == PROTO_CMD_RESET || k == PROTO_CMD_UNLOCK ||
             k == PROTO_CMD_START || k == PROTO_CMD_GET || k == PROTO_CMD_EXIT;
    case PROTO_STATE_RUNNING:
      return k == PROTO_CMD_ABORT || k == PROTO_CMD_CVEL || k == PROTO_CMD_EXIT || k == PROTO_CMD_GET ||
             k == PROTO_CMD_GVF || k == PROTO_CMD_JVEL || k == PROTO_CMD_LIN || k == PROTO_CMD_PTP ||
             k == PROTO_CMD_SET || k == PROTO_CMD_STOP || k == PROTO_CMD_TRK || k == PROTO_CMD_UNLOCK;
    default: return false;
  }
}
}  // namespace

uint32_t gh_holder(gui_handler *g)
{
  std::lock_guard<std::mutex> l(g->mu);
  return g->holder;
}

json gh_enabled(console *c, uint32_t client, bool authed, int state)
{
  bool holder = gh_holder(&c->gh) == client;
  bool blanked = exec_motion_blanked(c);
  json e = json::object();
  for (const auto &w : kWidgets) e[w.name] = holder && allowed(state, w.kind) && !(w.motion && blanked);
  e["take-control"] = authed && !holder;
  e["release-control"] = holder;
  e["grant-external"] = holder;
  return e;
}

static json holder_json(console *c)
{
  std::lock_guard<std::mutex> l(c->gh.mu);
  if (!c->gh.holder) return nullptr;
  return json{{"client", c->gh.holder}, {"host", c->gh.holder_host}};
}

void gh_broadcast_control(console *c)
{
  json h = holder_json(c);
  uint32_t hid = h.is_null() ? 0 : h["client"].get<uint32_t>();
  gui_for_each(c, [&](ws_client &w) {
    gui_write(w, json{{"type", "control"}, {"holder", h}, {"you", w.id == hid}}.dump());
  });
}

int gh_take_control(console *c, uint32_t client, std::string *why)
{
  bool authed = false;
  std::string host;
  gui_for_each(c, [&](ws_client &w) {
    if (w.id == client) {
      authed = w.authed;
      host = w.host;
    }
  });
  if (!authed) {
    *why = "read-only: this browser has no access token (open the URL with ?token=...)";
    return -1;
  }
  {
    std::lock_guard<std::mutex> l(c->gh.mu);
    if (c->gh.holder && c->gh.holder != client) {
      *why = "control is held by browser " + std::to_string(c->gh.holder) + " (" + c->gh.holder_host + ")";
      return -1;
    }
    c->gh.holder = client;
    c->gh.holder_host = host;
  }
  gh_broadcast_control(c);
  return 0;
}

void gh_release_control(console *c, uint32_t client)
{
  {
    std::lock_guard<std::mutex> l(c->gh.mu);
    if (c->gh.holder != client) return;
    c->gh.holder = 0;
    c->gh.holder_host.clear();
  }
  jog_release(c, client);
  gh_broadcast_control(c);
}

json gh_hello(console *c, const ws_client &w)
{
  const console_limits &L = c->limits;
  json cfg = {{"q_min_deg", std::vector<double>(L.q_min_deg, L.q_min_deg + 6)},
              {"q_max_deg", std::vector<double>(L.q_max_deg, L.q_max_deg + 6)},
              {"qd_max_degs", std::vector<double>(L.qd_max_degs, L.qd_max_degs + 6)},
              {"v_max_mms", L.v_max_mms},
              {"jog_degs", L.jog_degs},
              {"jog_mms", L.jog_mms},
              {"tel_hz", c->opt.tel_hz},
              {"target", c->dds.drm ? modicas_target_name(c->dds.drm) : ""},
              {"period_s", c->dds.drm ? modicas_target_period(c->dds.drm) : 0.0}};
  json mdl = json::array();
  if (c->dds.drm)
    for (int i = 0; i < modicas_mdl_count(c->dds.drm); i++) mdl.push_back(modicas_mdl_at(c->dds.drm, i)->tag);
  cfg["mdl"] = mdl;
  cfg["host_id"] = c->dds.cmd ? modicas_host_id(c->dds.cmd) : 0;
  cfg["identity"] = c->dds.cmd ? modicas_identity(c->dds.cmd) : "";
  cfg["fault_text"] = texts_of(kFaults);     // what each name in status.faults means
  cfg["safety_text"] = texts_of(kSafety);
  return json{{"type", "hello"}, {"client", w.id}, {"readonly", !w.authed}, {"config", cfg},
              {"panels", exec_panels(c)}};
}

static json status_json(console *c, const modicas_tel *rob, bool have)
{
  json s = {{"type", "status"}};
  double now = modicas_now();
  bool fresh = have && now - rob->host_time < 1.0;
  if (have) {
    const double *st = field(*rob, "state", 1), *sub = field(*rob, "substate", 1);
    const double *servo = field(*rob, "servo_on", 1), *br = field(*rob, "brakes_released", 1);
    const double *fa = field(*rob, "faults", 1), *sa = field(*rob, "safety", 1);
    s["state"] = st ? proto_state_name((int)*st) : "?";
    s["substate"] = sub ? proto_substate_name((int)*sub) : "?";
    s["servo_on"] = servo && *servo != 0;
    json b = json::array();
    uint32_t bits = br ? (uint32_t)*br : 0;
    for (int i = 0; i < 6; i++) b.push_back(((bits >> i) & 1u) == 0);   // true: the brake holds
    s["brakes"] = b;
    uint32_t f = fa ? (uint32_t)*fa : 0;
    s["faults"] = names_of(f, kFaults);
    s["safety"] = names_of(sa ? (uint32_t)*sa : 0, kSafety);
    s["lease_ok"] = fresh && !(f & ((1u << 8) | (1u << 10)));
    s["tick"] = rob->v.v[0];
  } else {
    s["state"] = "?";
    s["substate"] = "?";
    s["servo_on"] = false;
    s["brakes"] = json::array({true, true, true, true, true, true});
    s["faults"] = json::array();
    s["safety"] = json::array();
  }
  {
    std::lock_guard<std::mutex> l(c->gh.mu);
    s["rates"] = {{"TCL-ROB", c->gh.rate_rob}, {"HPL-FTS", c->gh.rate_fts}, {"cycle", c->gh.rate_cycle}};
    s["lateness_us"] = c->gh.lateness_us;
    s["late_max_us"] = c->gh.late_max_us;
  }
  s["link"] = {{"dds", fresh}, {"lease_ok", have && s.value("lease_ok", false)}};
  s.erase("lease_ok");
  s["holder"] = holder_json(c);
  s["external_granted"] = cev_external_granted(c) != 0;
  s["browsers"] = gui_count(c);
  return s;
}

static json tel_json(const modicas_tel &rob, const modicas_tel *fts, double speed)
{
  double rpy[3] = {0, 0, 0};
  const double *q4 = field(rob, "tcp_q", 4);
  if (q4) quat_rpy(q4, rpy);
  const double *t = field(rob, "t", 1), *tick = field(rob, "tick", 1);
  const double *e = field(rob, "vf_e_pos", 1), *er = field(rob, "vf_e_ori", 1);
  const double *sw = field(rob, "switches", 1), *gf = field(rob, "gvf_flags", 1);
  double w[6] = {0, 0, 0, 0, 0, 0};
  if (fts) {
    const double *f = field(*fts, "f", 3), *m = field(*fts, "m", 3);
    for (int i = 0; i < 3; i++) {
      if (f) w[i] = f[i];
      if (m) w[3 + i] = m[i];
    }
  }
  return json{{"type", "tel"},
              {"t", t ? *t : 0.0},
              {"tick", tick ? *tick : 0.0},
              {"rx", rob.host_time},
              {"q_deg", arr(field(rob, "q", 6), 6, 1 / kDeg)},
              {"qd_degs", arr(field(rob, "qd", 6), 6, 1 / kDeg)},
              {"tcp_mm", arr(field(rob, "tcp_p", 3), 3, 1000.0)},
              {"rpy_deg", arr(rpy, 3, 1 / kDeg)},
              {"tcp_speed_mms", speed},
              {"wrench", arr(w, 6, 1.0)},
              {"vf_e_mm", e ? *e * 1000.0 : 0.0},
              {"vf_e_deg", er ? *er / kDeg : 0.0},
              {"switches", sw ? (int)*sw : 0},
              {"gvf_flags", gf ? (uint32_t)*gf : 0u}};
}

static void handler_main(console *c)
{
  gui_handler *g = &c->gh;
  dds_client *d = &c->dds;
  double period = 1.0 / (c->opt.tel_hz > 0 ? c->opt.tel_hz : 50);
  double last_tel = 0, last_status = 0, last_rate = modicas_now(), last_timing = 0;
  uint64_t seen = 0, n0[2] = {d->count[0].load(), d->count[1].load()};
  double tick0 = -1, tick0_t = 0;
  uint32_t last_count = 0;
  double prev_p[3] = {0, 0, 0}, prev_t = -1, speed = 0;
  for (;;) {
    {
      // Asleep until the next frame is due (or the next status), then
      // awake for the first packet that comes after it: a few wake-ups per
      // frame, not one per target cycle, and the frame is fresh.
      double due = std::min(last_tel + period * 0.98, last_status + 0.1) - modicas_now() - 0.002;
      if (due > 0) std::this_thread::sleep_for(std::chrono::duration<double>(std::min(due, 0.1)));
      std::unique_lock<std::mutex> lk(d->tel_mu);
      d->tel_cv.wait_for(lk, std::chrono::milliseconds(20), [&] { return d->tel_gen != seen; });
      seen = d->tel_gen;
    }
    {
      std::lock_guard<std::mutex> l(g->mu);
      if (g->quit) return;
    }
    double now = modicas_now();
    modicas_tel rob, fts;
    bool have = dds_client_latest(d, 0, &rob) == 1;
    bool have_fts = dds_client_latest(d, 1, &fts) == 1;
    if (have && rob.count != last_count && now - last_tel >= period * 0.98) {
      last_count = rob.count;
      const double *p = field(rob, "tcp_p", 3), *t = field(rob, "t", 1);
      if (p && t) {
        if (prev_t >= 0 && *t > prev_t) {
          double dx = p[0] - prev_p[0], dy = p[1] - prev_p[1], dz = p[2] - prev_p[2];
          speed = sqrt(dx * dx + dy * dy + dz * dz) / (*t - prev_t) * 1000.0;
        }
        if (prev_t < 0 || *t != prev_t) {
          memcpy(prev_p, p, sizeof prev_p);
          prev_t = *t;
        }
      }
      if (now - rob.host_time < 1.0) {
        gui_broadcast(c, tel_json(rob, have_fts ? &fts : nullptr, speed).dump());
        std::lock_guard<std::mutex> l(g->mu);
        g->tel_sent++;
      }
      last_tel = now;
    }
    if (now - last_rate >= 1.0) {
      uint64_t n1[2] = {d->count[0].load(), d->count[1].load()};
      std::lock_guard<std::mutex> l(g->mu);
      g->rate_rob = (n1[0] - n0[0]) / (now - last_rate);
      g->rate_fts = (n1[1] - n0[1]) / (now - last_rate);
      if (have) {
        double tk = rob.v.v[0];
        if (tick0 >= 0 && rob.host_time > tick0_t) g->rate_cycle = (tk - tick0) / (rob.host_time - tick0_t);
        tick0 = tk;
        tick0_t = rob.host_time;
      }
      n0[0] = n1[0];
      n0[1] = n1[1];
      last_rate = now;
    }
    if (now - last_timing >= 1.0 && have) {
      last_timing = now;
      modicas_result res;
      char err[256];
      if (dds_client_send_line(d, "GET timing", 1.0, &res, err, sizeof err) == MODICAS_OK) {
        int n = 0;
        const double *ll = modicas_reply_get(&res, "late_last", &n);
        const double *lm = modicas_reply_get(&res, "late_max", &n);
        std::lock_guard<std::mutex> l(g->mu);
        if (ll) g->lateness_us = *ll * 1e6;
        if (lm) g->late_max_us = *lm * 1e6;
      }
    }
    if (now - last_status >= 0.1) {
      last_status = now;
      const double *st = have ? field(rob, "state", 1) : nullptr;
      int state = (st && now - rob.host_time < 1.0) ? (int)*st : -1;
      std::string status = status_json(c, &rob, have).dump();
      // the enables first (they read control and the exec slots' locks),
      // then the writes under the clients' lock
      std::vector<std::pair<uint32_t, bool>> ids;
      gui_for_each(c, [&](ws_client &w) {
        if (w.ready) ids.emplace_back(w.id, w.authed);
      });
      std::map<uint32_t, std::string> gui;
      for (auto &p : ids)
        gui[p.first] = json{{"type", "gui"}, {"enabled", gh_enabled(c, p.first, p.second, state)},
                            {"blanked", exec_motion_blanked(c) ? json::array({"motion"}) : json::array()}}
                           .dump();
      gui_for_each(c, [&](ws_client &w) {
        if (!w.ready) return;
        gui_write(w, status);
        auto it = gui.find(w.id);
        if (it != gui.end() && it->second != w.last_gui) {
          gui_write(w, it->second);
          w.last_gui = it->second;
        }
      });
    }
  }
}

int gui_handler_start(console *c)
{
  c->gh.quit = false;
  c->gh.th = std::thread(handler_main, c);
  return 0;
}

void gui_handler_stop(console *c)
{
  {
    std::lock_guard<std::mutex> l(c->gh.mu);
    c->gh.quit = true;
  }
  if (c->gh.th.joinable()) c->gh.th.join();
}
