// The telemetry CSV's one schema (proto/telemetry_columns.def): the target's
// header is the published column list, each column carries the sample member
// its name says (checked against a table written out here, not generated),
// and docs/protocol.md lists every column in order.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include "core/telemetry.h"
}

namespace {

std::string header() {
  char *buf = nullptr;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  telemetry_csv_header(f);
  std::fclose(f);
  std::string s(buf, len);
  free(buf);
  return s;
}

std::string row(const telemetry_sample &t) {
  char *buf = nullptr;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  telemetry_csv_row(f, &t);
  std::fclose(f);
  std::string s(buf, len);
  free(buf);
  return s;
}

std::vector<std::string> split(std::string line) {
  if (!line.empty() && line.back() == '\n') line.pop_back();
  std::vector<std::string> v;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) v.push_back(cell);
  return v;
}

std::vector<std::string> def_columns() {
  std::vector<std::string> c;
#define MODICAS_TEL_COLUMN(name, field, index, loop, fmt, doc) c.push_back(#name);
#include "telemetry_columns.def"
  return c;
}

}  // namespace

TEST(TelemetryColumns, TheTargetHeaderIsThePublishedColumnList) {
  // The schema as published before the column list moved to proto/ (every
  // reader of the target's files depends on it): unchanged.
  const std::string published =
      "tick,time_s,state,substate,servo_on,brakes_released,"
      "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,"
      "qd1_rad_s,qd2_rad_s,qd3_rad_s,qd4_rad_s,qd5_rad_s,qd6_rad_s,"
      "qdcmd1_rad_s,qdcmd2_rad_s,qdcmd3_rad_s,qdcmd4_rad_s,qdcmd5_rad_s,qdcmd6_rad_s,"
      "qref1_rad,qref2_rad,qref3_rad,qref4_rad,qref5_rad,qref6_rad,"
      "tcpref_x_m,tcpref_y_m,tcpref_z_m,tcp_x_m,tcp_y_m,tcp_z_m,tcp_qw,tcp_qx,tcp_qy,tcp_qz,"
      "fx_n,fy_n,fz_n,tx_nm,ty_nm,tz_nm,faults,safety,drive_bits,last_seq,"
      "vf_e_pos_m,vf_e_ori_rad,gvf_flags,gvf_comp,switches\n";
  EXPECT_EQ(header(), published);
  EXPECT_EQ(split(header()), def_columns());
  EXPECT_EQ(telemetry_csv_columns(), (int)def_columns().size());
}

TEST(TelemetryColumns, EachColumnCarriesTheMemberItsNameSays) {
  telemetry_sample s;
  std::memset(&s, 0, sizeof s);
  s.tick = 123456789012ull;
  s.t = 0.125;
  s.state = 3;
  s.substate = 7;
  s.servo_on = 1;
  s.brakes_released = 0x2a;
  for (int i = 0; i < 6; i++) {
    s.q[i] = 1.0 + i;
    s.qd[i] = 10.0 + i;
    s.qd_cmd[i] = 20.0 + i;
    s.q_ref[i] = 30.0 + i;
    s.wrench[i] = 40.0 + i;
    s.wrench_sensor[i] = 99.0;  // not a column of the target's file
  }
  for (int i = 0; i < 3; i++) {
    s.tcp_ref[i] = 50.0 + i;
    s.tcp_p[i] = 60.0 + i;
  }
  for (int i = 0; i < 4; i++) s.tcp_q[i] = 70.0 + i;
  s.faults = 0x11;
  s.safety = 0x2200;
  s.drive_bits = 0x30000;
  s.last_seq = 4242;
  s.vf_e_pos = 1.0 / 3.0;
  s.vf_e_ori = 0.1;
  s.gvf_flags = 0x5;
  s.gvf_comp = 0x21;
  s.switches = 3;
  // written out by hand: column -> the text the member gives
  const std::map<std::string, std::string> want = {
      {"tick", "123456789012"}, {"time_s", "0.125"}, {"state", "3"}, {"substate", "7"},
      {"servo_on", "1"}, {"brakes_released", "42"},
      {"q1_rad", "1"}, {"q6_rad", "6"}, {"qd1_rad_s", "10"}, {"qd6_rad_s", "15"},
      {"qdcmd1_rad_s", "20"}, {"qdcmd4_rad_s", "23"}, {"qref2_rad", "31"}, {"qref6_rad", "35"},
      {"tcpref_x_m", "50"}, {"tcpref_z_m", "52"}, {"tcp_x_m", "60"}, {"tcp_y_m", "61"},
      {"tcp_z_m", "62"}, {"tcp_qw", "70"}, {"tcp_qz", "73"},
      {"fx_n", "40"}, {"fz_n", "42"}, {"tx_nm", "43"}, {"tz_nm", "45"},
      {"faults", "0x00000011"}, {"safety", "0x00002200"}, {"drive_bits", "0x00030000"},
      {"last_seq", "4242"}, {"vf_e_pos_m", "0.33333333333333331"}, {"vf_e_ori_rad", "0.10000000000000001"},
      {"gvf_flags", "0x00000005"}, {"gvf_comp", "33"}, {"switches", "3"},
  };
  const std::vector<std::string> h = split(header()), v = split(row(s));
  ASSERT_EQ(v.size(), h.size());
  std::map<std::string, std::string> got;
  for (size_t i = 0; i < h.size(); i++) got[h[i]] = v[i];
  for (const auto &kv : want) EXPECT_EQ(got[kv.first], kv.second) << kv.first;
  for (const auto &kv : got) EXPECT_NE(kv.second, "99") << kv.first << " carries wrench_sensor";
}

TEST(TelemetryColumns, DocsProtocolListsEveryColumnInOrder) {
  std::ifstream f(std::string(MODICAS_SOURCE_DIR) + "/docs/protocol.md");
  ASSERT_TRUE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string doc = ss.str();
  const size_t sec = doc.find("### Telemetry CSV files: one schema");
  ASSERT_NE(sec, std::string::npos);
  size_t at = doc.find("Both files", sec);
  ASSERT_NE(at, std::string::npos);
  for (const std::string &c : def_columns()) {
    size_t p = doc.find("| `" + c + "` |", at);
    ASSERT_NE(p, std::string::npos) << c << " missing (or out of order) in docs/protocol.md";
    at = p + 1;
  }
  std::vector<std::string> extras;
#define MODICAS_TEL_HOST_COLUMN(name, field, index, loop, fmt, doc) extras.push_back(#name);
#include "telemetry_columns.def"
  at = sec;
  for (const std::string &c : extras) {
    size_t p = doc.find("| `" + c + "` |", at);
    ASSERT_NE(p, std::string::npos) << c << " missing (or out of order) in docs/protocol.md";
    at = p + 1;
  }
}
