// test_apps.cpp - the console's execution modules' logic (host_tools/console/
// teach.c, gvf_preview.c): build/bin/consoleapps_tests (make consoleapps-test).
// Oracles: the project's own parser of the scenario syntax (proto_text) for
// the command lines teach makes, rotation matrices written out here from
// their definition for the fixture's frame, jansson for the JSON.
#include <gtest/gtest.h>
#include <jansson.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>

extern "C" {
#include "gvf_preview.h"
#include "proto_text.h"
#include "teach.h"
}

namespace {
void rpy_matrix(double r, double p, double y, double R[9]);
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct TmpDir {
  std::string path;
  TmpDir() {
    char t[] = "/tmp/consoleapps-XXXXXX";
    path = mkdtemp(t);
  }
  ~TmpDir() { std::system(("rm -rf '" + path + "'").c_str()); }
};

teach_list three_poses() {
  teach_list l;
  teach_init(&l);
  const double q1[6] = {0, 30 * kDeg, 90 * kDeg, 0, 60 * kDeg, 0};
  const double q2[6] = {10 * kDeg, 35 * kDeg, 80 * kDeg, 5 * kDeg, 60 * kDeg, -5 * kDeg};
  const double q3[6] = {-0.1234567890123, 0.5, 1.5, 0.01, 1.0, 0.3};
  const double p[3] = {0.62, 0.0, 0.33}, rpy[3] = {kPi, 0, -kPi / 2};
  EXPECT_EQ(teach_store(&l, "a", q1, p, rpy), TEACH_OK);
  EXPECT_EQ(teach_store(&l, "b", q2, p, rpy), TEACH_OK);
  EXPECT_EQ(teach_store(&l, "c", q3, p, rpy), TEACH_OK);
  return l;
}

}  // namespace

TEST(Teach, StoreReorderDeleteRename) {
  teach_list l = three_poses();
  ASSERT_EQ(l.n, 3);
  ASSERT_EQ(teach_move(&l, 0, 2), TEACH_OK);  // a b c -> b c a
  EXPECT_STREQ(l.pose[0].name, "b");
  EXPECT_STREQ(l.pose[1].name, "c");
  EXPECT_STREQ(l.pose[2].name, "a");
  EXPECT_DOUBLE_EQ(l.pose[2].q[1], 30 * kDeg);  // the pose moved with its name
  ASSERT_EQ(teach_move(&l, 2, 0), TEACH_OK);    // back: a b c
  EXPECT_STREQ(l.pose[0].name, "a");
  EXPECT_STREQ(l.pose[2].name, "c");
  EXPECT_EQ(teach_move(&l, 0, 3), TEACH_E_INDEX);
  EXPECT_EQ(teach_move(&l, -1, 0), TEACH_E_INDEX);
  ASSERT_EQ(teach_delete(&l, 1), TEACH_OK);
  ASSERT_EQ(l.n, 2);
  EXPECT_STREQ(l.pose[1].name, "c");
  EXPECT_EQ(teach_delete(&l, 2), TEACH_E_INDEX);
  EXPECT_EQ(teach_rename(&l, 1, "home"), TEACH_OK);
  EXPECT_STREQ(l.pose[1].name, "home");
  EXPECT_EQ(teach_rename(&l, 1, "two words"), TEACH_E_NAME);
}

TEST(Teach, RefusesBadNamesValuesAndAFullList) {
  teach_list l;
  teach_init(&l);
  const double q[6] = {0, 0, 0, 0, 0, 0}, p[3] = {0, 0, 1}, r[3] = {0, 0, 0};
  EXPECT_EQ(teach_store(&l, "", q, p, r), TEACH_E_NAME);
  EXPECT_EQ(teach_store(&l, "a b", q, p, r), TEACH_E_NAME);
  EXPECT_EQ(teach_store(&l, std::string(TEACH_NAME_MAX, 'x').c_str(), q, p, r), TEACH_E_NAME);
  EXPECT_EQ(teach_store(&l, std::string(TEACH_NAME_MAX - 1, 'x').c_str(), q, p, r), TEACH_OK);
  double qn[6] = {0, NAN, 0, 0, 0, 0};
  EXPECT_EQ(teach_store(&l, "n", qn, p, r), TEACH_E_VALUE);
  while (l.n < TEACH_MAX) ASSERT_EQ(teach_store(&l, "f", q, p, r), TEACH_OK);
  EXPECT_EQ(teach_store(&l, "f", q, p, r), TEACH_E_FULL);
}

// The lines parse, with the project's parser, back to the stored pose.
TEST(Teach, LinesParseBackToThePose) {
  teach_list l = three_poses();
  char line[256], err[256];
  for (int i = 0; i < l.n; i++) {
    ASSERT_EQ(teach_line(&l, i, TEACH_PTP, line, sizeof line), TEACH_OK);
    proto_command c;
    ASSERT_EQ(proto_text_command(line, &c, err, sizeof err), 0) << line << ": " << err;
    EXPECT_EQ(c.kind, PROTO_CMD_PTP);
    for (int j = 0; j < 6; j++) EXPECT_NEAR(c.u.ptp.q[j], l.pose[i].q[j], 1e-15) << line;
    ASSERT_EQ(teach_line(&l, i, TEACH_LIN, line, sizeof line), TEACH_OK);
    ASSERT_EQ(proto_text_command(line, &c, err, sizeof err), 0) << line << ": " << err;
    EXPECT_EQ(c.kind, PROTO_CMD_LIN);
    for (int j = 0; j < 3; j++) EXPECT_NEAR(c.u.lin.p[j], l.pose[i].p[j], 1e-15) << line;
    for (int j = 0; j < 3; j++) EXPECT_NEAR(c.u.lin.rpy[j], l.pose[i].rpy[j], 1e-15) << line;
  }
  EXPECT_EQ(teach_line(&l, 3, TEACH_PTP, line, sizeof line), TEACH_E_INDEX);
  EXPECT_NE(teach_line(&l, 0, TEACH_PTP, line, 10), TEACH_OK);  // does not fit
}

TEST(Teach, SaveAndLoadGiveTheSameBits) {
  TmpDir d;
  teach_list l = three_poses(), back;
  teach_init(&back);
  char err[256] = "";
  ASSERT_EQ(teach_save(&l, d.path.c_str(), "demo", err, sizeof err), TEACH_OK) << err;
  ASSERT_EQ(access((d.path + "/demo.json").c_str(), R_OK), 0);
  ASSERT_EQ(teach_load(&back, d.path.c_str(), "demo.json", err, sizeof err), TEACH_OK) << err;
  ASSERT_EQ(back.n, 3);
  for (int i = 0; i < 3; i++) {
    EXPECT_STREQ(back.pose[i].name, l.pose[i].name);
    EXPECT_EQ(std::memcmp(back.pose[i].q, l.pose[i].q, sizeof l.pose[i].q), 0);
    EXPECT_EQ(std::memcmp(back.pose[i].p, l.pose[i].p, sizeof l.pose[i].p), 0);
    EXPECT_EQ(std::memcmp(back.pose[i].rpy, l.pose[i].rpy, sizeof l.pose[i].rpy), 0);
  }
  char names[8][TEACH_FILE_MAX + 6];
  ASSERT_EQ(teach_list_files(d.path.c_str(), names, 8), 1);
  EXPECT_STREQ(names[0], "demo.json");
  // The file as jansson reads it: the documented keys.
  json_error_t je;
  json_t *o = json_load_file((d.path + "/demo.json").c_str(), 0, &je);
  ASSERT_NE(o, nullptr);
  EXPECT_STREQ(json_string_value(json_object_get(o, "format")), "modicas-teach/1");
  json_t *p0 = json_array_get(json_object_get(o, "poses"), 0);
  EXPECT_DOUBLE_EQ(json_number_value(json_array_get(json_object_get(p0, "q_rad"), 2)), 90 * kDeg);
  json_decref(o);
}

TEST(Teach, RefusesPathEscapesAndBadFiles) {
  TmpDir d;
  teach_list l = three_poses();
  char err[256];
  for (const char *bad : {"../x", "/etc/passwd", ".hidden", "", "a b", "x/y"})
    EXPECT_EQ(teach_save(&l, d.path.c_str(), bad, err, sizeof err), TEACH_E_NAME) << bad;
  EXPECT_EQ(teach_load(&l, d.path.c_str(), "missing", err, sizeof err), TEACH_E_IO);
  EXPECT_NE(std::strstr(err, "missing.json"), nullptr) << err;
  teach_list keep = three_poses();
  const char *docs[] = {
      "not json",
      "{\"format\": \"other\", \"poses\": []}",
      "{\"format\": \"modicas-teach/1\"}",
      "{\"format\": \"modicas-teach/1\", \"poses\": [{\"name\": \"a\", \"q_rad\": [1,2,3]}]}",
      "{\"format\": \"modicas-teach/1\", \"poses\": [{\"name\": \"a b\", \"q_rad\": [0,0,0,0,0,0],"
      " \"p_m\": [0,0,0], \"rpy_rad\": [0,0,0]}]}",
  };
  for (const char *doc : docs) {
    EXPECT_LT(teach_from_json(doc, &keep, err, sizeof err), 0) << doc;
    EXPECT_EQ(keep.n, 3) << "the list is untouched by a bad file";
  }
  EXPECT_EQ(teach_from_json("{\"format\": \"modicas-teach/1\", \"poses\": []}", &keep, err, sizeof err),
            TEACH_OK);
  EXPECT_EQ(keep.n, 0);
}

TEST(Teach, PlayerWalksTheListAndStopsOrFails) {
  teach_list l = three_poses();
  teach_player p;
  char line[256];
  ASSERT_EQ(teach_play_begin(&p, &l, TEACH_PTP, 0, -1), TEACH_OK);
  EXPECT_STREQ(teach_play_state_name(p.state), "running");
  for (int i = 0; i < 3; i++) {
    EXPECT_DOUBLE_EQ(teach_play_progress(&p), i / 3.0);
    char want[256];
    teach_line(&l, i, TEACH_PTP, want, sizeof want);
    ASSERT_EQ(teach_play_line(&p, &l, line, sizeof line), TEACH_OK);
    EXPECT_STREQ(line, want);
    teach_play_result(&p, 1, nullptr);
  }
  EXPECT_EQ(p.state, TEACH_PLAY_DONE);
  EXPECT_DOUBLE_EQ(teach_play_progress(&p), 1.0);
  EXPECT_EQ(teach_play_line(&p, &l, line, sizeof line), TEACH_E_EMPTY);

  ASSERT_EQ(teach_play_begin(&p, &l, TEACH_LIN, 1, 2), TEACH_OK);
  ASSERT_EQ(teach_play_line(&p, &l, line, sizeof line), TEACH_OK);
  EXPECT_EQ(std::strncmp(line, "LIN ", 4), 0);
  teach_play_result(&p, 1, nullptr);
  teach_play_stop(&p);
  EXPECT_EQ(p.state, TEACH_PLAY_STOPPED);
  EXPECT_DOUBLE_EQ(teach_play_progress(&p), 0.5);
  teach_play_result(&p, 1, nullptr);  // a late reply changes nothing
  EXPECT_EQ(p.reached, 1);

  ASSERT_EQ(teach_play_begin(&p, &l, TEACH_PTP, 0, -1), TEACH_OK);
  teach_play_result(&p, 0, "WRONG_STATE: not in RUNNING");
  EXPECT_EQ(p.state, TEACH_PLAY_FAILED);
  EXPECT_STREQ(p.reason, "WRONG_STATE: not in RUNNING");

  teach_list empty;
  teach_init(&empty);
  EXPECT_EQ(teach_play_begin(&p, &empty, TEACH_PTP, 0, -1), TEACH_E_EMPTY);
  EXPECT_EQ(teach_play_begin(&p, &l, TEACH_PTP, 2, 1), TEACH_E_INDEX);
}

namespace {
// R = Rz(yaw) Ry(pitch) Rx(roll), written out from the definition.
void rpy_matrix(double r, double p, double y, double R[9]) {
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p),
               cy = std::cos(y), sy = std::sin(y);
  const double Rz[9] = {cy, -sy, 0, sy, cy, 0, 0, 0, 1};
  const double Ry[9] = {cp, 0, sp, 0, 1, 0, -sp, 0, cp};
  const double Rx[9] = {1, 0, 0, 0, cr, -sr, 0, sr, cr};
  double T[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      T[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) T[3 * i + j] += Ry[3 * i + k] * Rx[3 * k + j];
    }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      R[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) R[3 * i + j] += Rz[3 * i + k] * T[3 * k + j];
    }
}
const double kTcpP[3] = {0.5, 0.1, 0.4};
const double kTcpR[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};  // Rz(90 deg)
}  // namespace

// rpy -> R (written out above) -> quaternion (Shepperd, here) -> teach's rpy.
TEST(Teach, QuaternionToRollPitchYaw) {
  const double cases[][3] = {{0, 0, 0}, {kPi - 1e-9, 0, -kPi / 2}, {0.3, -0.4, 2.5}, {-1.2, 1.2, -3.0},
                             {0.1, 0.2, 0.3}};
  for (const auto &c : cases) {
    double R[9];
    rpy_matrix(c[0], c[1], c[2], R);
    double q[4];
    const double t = R[0] + R[4] + R[8];
    if (t > 0) {
      double s = std::sqrt(t + 1) * 2;
      q[0] = s / 4; q[1] = (R[7] - R[5]) / s; q[2] = (R[2] - R[6]) / s; q[3] = (R[3] - R[1]) / s;
    } else if (R[0] > R[4] && R[0] > R[8]) {
      double s = std::sqrt(1 + R[0] - R[4] - R[8]) * 2;
      q[0] = (R[7] - R[5]) / s; q[1] = s / 4; q[2] = (R[1] + R[3]) / s; q[3] = (R[2] + R[6]) / s;
    } else if (R[4] > R[8]) {
      double s = std::sqrt(1 + R[4] - R[0] - R[8]) * 2;
      q[0] = (R[2] - R[6]) / s; q[1] = (R[1] + R[3]) / s; q[2] = s / 4; q[3] = (R[5] + R[7]) / s;
    } else {
      double s = std::sqrt(1 + R[8] - R[0] - R[4]) * 2;
      q[0] = (R[3] - R[1]) / s; q[1] = (R[2] + R[6]) / s; q[2] = (R[5] + R[7]) / s; q[3] = s / 4;
    }
    double rpy[3];
    teach_quat_to_rpy(q, rpy);
    for (int i = 0; i < 3; i++) EXPECT_NEAR(rpy[i], c[i], 1e-9) << c[0] << " " << c[1] << " " << c[2];
  }
}

TEST(GvfPreview, ConeOfTheIssueAtItsPose) {
  gvf_preview g;
  char err[256] = "";
  ASSERT_EQ(gvf_preview_parse("cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2", kTcpP, kTcpR, &g,
                              err, sizeof err), 0) << err;
  EXPECT_STREQ(g.cls, "cone");
  EXPECT_STREQ(gvf_preview_trans_name(g.trans), "CONE");
  EXPECT_STREQ(gvf_preview_rot_name(g.rot), "FIXED");
  EXPECT_EQ(g.at_tcp, 0);
  EXPECT_NEAR(g.p[0], 0.62, 1e-15);
  EXPECT_NEAR(g.p[1], 0.0, 1e-15);
  EXPECT_NEAR(g.p[2], 0.33, 1e-15);
  double R[9];
  rpy_matrix(180 * kDeg, 0, -90 * kDeg, R);
  for (int i = 0; i < 9; i++) EXPECT_NEAR(g.R[i], R[i], 1e-15) << i;
  EXPECT_NEAR(g.l[0][2], -1.0, 1e-15);
  EXPECT_NEAR(g.phi, 25 * kDeg, 1e-15);
  EXPECT_NEAR(g.mu_v, 2e-3, 1e-18);
  // "GVF " in front and a trailing wait are the same spec
  gvf_preview h;
  ASSERT_EQ(gvf_preview_parse("GVF cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2 wait", kTcpP,
                              kTcpR, &h, err, sizeof err), 0) << err;
  EXPECT_EQ(std::memcmp(h.p, g.p, sizeof g.p), 0);
  EXPECT_EQ(std::memcmp(h.l, g.l, sizeof g.l), 0);
}

TEST(GvfPreview, AtTcpAndTheUnitsFrames) {
  gvf_preview g;
  char err[256] = "";
  // at=tcp (the default): the TCP given; frame=tcp: l in the TCP's axes
  ASSERT_EQ(gvf_preview_parse("axis l=1,0,0 r=40 frame=tcp", kTcpP, kTcpR, &g, err, sizeof err), 0)
      << err;
  EXPECT_EQ(g.at_tcp, 1);
  for (int i = 0; i < 3; i++) EXPECT_EQ(g.p[i], kTcpP[i]);
  EXPECT_NEAR(g.l[0][0], 0.0, 1e-15);  // Rz(90) x = y
  EXPECT_NEAR(g.l[0][1], 1.0, 1e-15);
  EXPECT_EQ(g.bounded_u, 1);
  EXPECT_NEAR(g.r_u[0], 0.04, 1e-17);
  // frame=target with a target pose: R_tar l
  ASSERT_EQ(gvf_preview_parse("axis at=600,0,300,0,90,0 l=1,0,0 frame=target", kTcpP, kTcpR, &g, err,
                              sizeof err), 0) << err;
  double R[9];
  rpy_matrix(0, 90 * kDeg, 0, R);  // Ry(90): x -> -z
  for (int i = 0; i < 3; i++) EXPECT_NEAR(g.l[0][i], R[3 * i], 1e-15);
  EXPECT_NEAR(g.l[0][2], -1.0, 1e-15);
  EXPECT_EQ(g.bounded_u, 0);
  // base frame (the default): as given, normalised
  ASSERT_EQ(gvf_preview_parse("tube at=600,0,300,0,0,0 l=0,3,4 rv=10", kTcpP, kTcpR, &g, err,
                              sizeof err), 0) << err;
  EXPECT_NEAR(g.l[0][1], 0.6, 1e-15);
  EXPECT_NEAR(g.l[0][2], 0.8, 1e-15);
  EXPECT_NEAR(g.r_v, 0.01, 1e-17);
  EXPECT_NEAR(g.mu_v, 0.002, 1e-17);  // a fifth of rv, the parser's default
}

TEST(GvfPreview, PlaneSquareRotationsAndSpline) {
  gvf_preview g;
  char err[256] = "";
  ASSERT_EQ(gvf_preview_parse("square at=600,0,300,0,0,0 l=1,0,0 l2=0,1,0 r=30 r2=20", kTcpP, kTcpR,
                              &g, err, sizeof err), 0) << err;
  EXPECT_STREQ(gvf_preview_trans_name(g.trans), "PLANE");
  EXPECT_EQ(g.square, 1);
  EXPECT_NEAR(g.r_u[0], 0.03, 1e-17);
  EXPECT_NEAR(g.r_u[1], 0.02, 1e-17);
  ASSERT_EQ(gvf_preview_parse("rot2 a=0,0,1 a2=1,0,0 rur=20", kTcpP, kTcpR, &g, err, sizeof err), 0);
  EXPECT_STREQ(gvf_preview_rot_name(g.rot), "TWO_AXES");
  EXPECT_EQ(g.bounded_ur, 1);
  EXPECT_NEAR(g.r_ur, 20 * kDeg, 1e-15);
  ASSERT_EQ(gvf_preview_parse("spline pts=600,0,300;650,50,300;700,0,320", kTcpP, kTcpR, &g, err,
                              sizeof err), 0) << err;
  EXPECT_STREQ(gvf_preview_trans_name(g.trans), "SPLINE");
  ASSERT_EQ(g.n_pts, 3);
  EXPECT_NEAR(g.pts[1][1], 0.05, 1e-17);
  EXPECT_NEAR(g.pts[2][2], 0.32, 1e-17);
  EXPECT_EQ(g.at_tcp, 0);
}

TEST(GvfPreview, ErrorsAreTheParsers) {
  gvf_preview g;
  char err[256] = "";
  EXPECT_EQ(gvf_preview_parse("blob r=3", kTcpP, kTcpR, &g, err, sizeof err), -1);
  EXPECT_NE(std::strstr(err, "unknown class"), nullptr) << err;
  EXPECT_EQ(gvf_preview_parse("cone phi=abc", kTcpP, kTcpR, &g, err, sizeof err), -1);
  EXPECT_NE(std::strstr(err, "not a number"), nullptr) << err;
  EXPECT_EQ(gvf_preview_parse("axis l=0,0,0", kTcpP, kTcpR, &g, err, sizeof err), -1);
  EXPECT_EQ(gvf_preview_parse("spline pts=1,2,3", kTcpP, kTcpR, &g, err, sizeof err), -1);
  EXPECT_EQ(gvf_preview_parse(std::string(2000, 'x').c_str(), kTcpP, kTcpR, &g, err, sizeof err), -1);
}

TEST(GvfPreview, JsonHasTheDocumentedKeys) {
  gvf_preview g;
  char err[256] = "";
  ASSERT_EQ(gvf_preview_parse("cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2", kTcpP, kTcpR, &g,
                              err, sizeof err), 0);
  char *s = gvf_preview_json(&g, "GVF cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2");
  ASSERT_NE(s, nullptr);
  json_error_t je;
  json_t *o = json_loads(s, 0, &je);
  std::free(s);
  ASSERT_NE(o, nullptr) << je.text;
  for (const char *k : {"class", "trans", "rot", "frame", "at_tcp", "p", "R", "l", "a", "r_u", "square",
                        "bounded_u", "r_v", "mu_v", "phi", "r_ur", "bounded_ur", "pts", "line"})
    EXPECT_NE(json_object_get(o, k), nullptr) << k;
  EXPECT_STREQ(json_string_value(json_object_get(o, "trans")), "CONE");
  EXPECT_DOUBLE_EQ(json_number_value(json_object_get(o, "phi")), 25 * kDeg);
  EXPECT_DOUBLE_EQ(json_number_value(json_array_get(json_object_get(o, "p"), 2)), 0.33);
  json_decref(o);
}
