// target_config.cpp - see target_config.hpp.
#include "target_config.hpp"

#include <ini.h>

#include <cerrno>
#include <cstddef>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

const double kDeg = M_PI / 180.0;
// The PA10-6C's joint ranges, data sheet (hal.h HAL_PA10_RANGE_DEG).
const double kRangeDeg[6] = {177.0, 91.0, 137.0, 255.0, 165.0, 255.0};

// Exactly n finite numbers separated by runs of blanks, tabs or commas
// (numlist.h's syntax). 0 or -1.
int numbers(const char *text, int n, double *out) {
  const char *p = text;
  while (*p == ' ' || *p == '\t') p++;
  for (int i = 0; i < n; i++) {
    char *end;
    errno = 0;
    double v = std::strtod(p, &end);
    if (end == p || errno == ERANGE || !std::isfinite(v)) return -1;
    out[i] = v;
    p = end;
    if (i + 1 < n && !(*p == ' ' || *p == '\t' || *p == ',')) return -1;
    while (*p == ' ' || *p == '\t' || *p == ',') p++;
  }
  return *p == '\0' ? 0 : -1;
}

struct Key {
  const char *section, *name;
  int count;
  double scale, lo, hi;   // the file's value range (before scaling)
  size_t offset;          // into TargetConfig, in doubles
};

#define AT(member, k) (offsetof(TargetConfig, member) / sizeof(double) + (k))
const Key kKeys[] = {
    {"limits", "q_min_deg", 6, kDeg, -360, 360, AT(q_min, 0)},
    {"limits", "q_max_deg", 6, kDeg, -360, 360, AT(q_max, 0)},
    {"limits", "joint_margin_deg", 1, kDeg, 0, 30, AT(joint_margin, 0)},
    {"tool", "tcp_mm", 3, 1e-3, -1000, 1000, AT(tcp, 0)},
    {"tool", "tcp_rpy_deg", 3, kDeg, -360, 360, AT(tcp, 3)},
    {"fts", "sensor_mm", 3, 1e-3, -1000, 1000, AT(fts_sensor, 0)},
    {"fts", "sensor_rpy_deg", 3, kDeg, -360, 360, AT(fts_sensor, 3)},
};

struct Ctx {
  TargetConfig *c;
  std::string msg;
};

int on_key(void *user, const char *section, const char *name, const char *value) {
  Ctx *x = static_cast<Ctx *>(user);
  for (const Key &k : kKeys) {
    if (std::strcmp(section, k.section) != 0 || std::strcmp(name, k.name) != 0) continue;
    double v[6];
    if (numbers(value, k.count, v) != 0) {
      x->msg = std::string("[") + k.section + "] " + k.name + ": expected " + std::to_string(k.count) +
               " number" + (k.count > 1 ? "s" : "");
      return 0;
    }
    double *dst = reinterpret_cast<double *>(x->c) + k.offset;
    for (int i = 0; i < k.count; i++) {
      if (!(v[i] >= k.lo && v[i] <= k.hi)) {
        x->msg = std::string("[") + k.section + "] " + k.name + ": a value outside its range";
        return 0;
      }
      dst[i] = v[i] * k.scale;
    }
  }
  return 1;  // other keys are the target's
}

}  // namespace

void target_config_defaults(TargetConfig *c) {
  std::memset(c, 0, sizeof *c);
  for (int i = 0; i < 6; i++) {
    c->q_max[i] = kRangeDeg[i] * kDeg;
    c->q_min[i] = -kRangeDeg[i] * kDeg;
  }
  c->joint_margin = 2.0 * kDeg;
  c->tcp[2] = 0.10;
  c->fts_sensor[2] = 0.03;
}

int target_config_load(const std::string &path, TargetConfig *c, std::string *err) {
  target_config_defaults(c);
  Ctx x{c, ""};
  int rc = ini_parse(path.c_str(), on_key, &x);
  if (rc < 0) {
    *err = path + ": cannot open";
    return -1;
  }
  if (rc > 0) {
    *err = path + ":" + std::to_string(rc) + ": " + (x.msg.empty() ? "syntax error" : x.msg);
    return -1;
  }
  for (int i = 0; i < 6; i++)
    if (!(c->q_min[i] < c->q_max[i])) {
      *err = path + ": [limits] joint " + std::to_string(i + 1) + ": q_min_deg must be below q_max_deg";
      return -1;
    }
  return 0;
}
