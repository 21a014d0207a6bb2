// reg_file.cpp - see reg_file.hpp.
#include "reg_file.hpp"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace navreg {

std::string format_pose12(const Pose &T) {
  std::string s;
  char b[40];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      std::snprintf(b, sizeof b, "%s%.10g", s.empty() ? "" : " ", T.R(i, j));
      s += b;
    }
    std::snprintf(b, sizeof b, " %.10g", T.t(i));
    s += b;
  }
  return s;
}

static std::string kv(const char *key, double v) {
  char b[80];
  std::snprintf(b, sizeof b, "%s = %.6g\n", key, v);
  return b;
}

std::string format_robot_section(const RobotRegistration &r) {
  std::string s = "[robot]\n";
  s += "; hand-eye calibration AX = XB, written by modicas calibrate-nav; docs/navigation.md\n";
  s += "T_base_cam = " + format_pose12(r.base_T_cam) + "\n";
  s += "T_flange_marker = " + format_pose12(r.flange_T_marker) + "\n";
  s += "method = " + r.method + "\n";
  s += "poses = " + std::to_string(r.poses) + "\n";
  s += kv("residual_mm", r.residual_mm) + kv("residual_deg", r.residual_deg);
  s += "check_poses = " + std::to_string(r.check_poses) + "\n";
  s += kv("check_mm", r.check_mm) + kv("check_deg", r.check_deg);
  s += kv("cross_check_mm", r.cross_check_mm) + kv("cross_check_deg", r.cross_check_deg);
  if (!r.date.empty()) s += "date = " + r.date + "\n";
  return s;
}

std::string format_patient_section(const PatientRegistration &r) {
  std::string s = "[patient]\n";
  s += "; paired-point registration, written by modicas register-patient; docs/navigation.md\n";
  s += "T_marker_image = " + format_pose12(r.marker_T_image) + "\n";
  s += "method = " + r.method + "\n";
  s += "fiducials = " + std::to_string(r.fiducials) + "\n";
  s += kv("fre_mm", r.fre_mm) + kv("max_mm", r.max_mm);
  if (!r.date.empty()) s += "date = " + r.date + "\n";
  return s;
}

// The section name of a line "[name]" (spaces allowed), or "" if it is none.
static std::string section_of(const std::string &line) {
  size_t a = line.find_first_not_of(" \t");
  if (a == std::string::npos || line[a] != '[') return "";
  size_t b = line.find(']', a);
  if (b == std::string::npos) return "";
  std::string n = line.substr(a + 1, b - a - 1);
  for (char &c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return n;
}

std::string replace_section(const std::string &text, const std::string &name, const std::string &section) {
  std::string want = name;
  for (char &c : want) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::istringstream in(text);
  std::string line, out;
  bool skipping = false, placed = false;
  while (std::getline(in, line)) {
    std::string sec = section_of(line);
    if (!sec.empty()) {
      skipping = sec == want;
      if (skipping && !placed) {
        out += section;
        placed = true;
      }
    }
    if (!skipping) out += line + "\n";
  }
  if (!placed) {
    if (!out.empty() && out.substr(out.size() >= 2 ? out.size() - 2 : 0) != "\n\n") out += "\n";
    out += section;
  } else if (!out.empty() && out.back() != '\n') {
    out += "\n";
  }
  return out;
}

std::string utc_now_iso8601() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

int read_text_file(const std::string &path, std::string *text, bool missing_ok, std::string *why) {
  std::ifstream f(path);
  if (!f) {
    if (missing_ok && errno == ENOENT) {
      text->clear();
      return 0;
    }
    *why = path + ": cannot open: " + std::strerror(errno);
    return -1;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  *text = ss.str();
  return 0;
}

int write_text_file(const std::string &path, const std::string &text, std::string *why) {
  const std::string tmp = path + ".tmp";
  FILE *f = std::fopen(tmp.c_str(), "w");
  if (!f) {
    *why = tmp + ": cannot create: " + std::strerror(errno);
    return -1;
  }
  bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  ok = (std::fclose(f) == 0) && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    *why = path + ": cannot write: " + std::strerror(errno);
    std::remove(tmp.c_str());
    return -1;
  }
  return 0;
}

}  // namespace navreg
