// The electronic data sheets (proto/pa10_drive.eds, proto/pa10_fts.eds,
// CiA 306) against the virtual nodes' object dictionaries: every object of
// the EDS exists in the node with the same data type, access, PDO mapping
// and default value, and every object of the node is in the EDS. What a
// standard CANopen tool reads from the EDS is then what the nodes do.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>

extern "C" {
#include "can_profile.h"
#include "pa10-sim/drive_node.h"
#include "pa10-sim/fts_node.h"
#include "pa10-sim/maxis_node.h"
}

namespace {

using Section = std::map<std::string, std::string>;
using Eds = std::map<std::string, Section>;

Eds readEds(const std::string &path) {
  Eds eds;
  std::ifstream in(path);
  std::string line, cur;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == ';') continue;
    if (line[0] == '[') {
      cur = line.substr(1, line.find(']') - 1);
      eds[cur];
      continue;
    }
    size_t eq = line.find('=');
    if (eq != std::string::npos) eds[cur][line.substr(0, eq)] = line.substr(eq + 1);
  }
  return eds;
}

int edsType(od_type t) {
  switch (t) {
    case OD_U8: return 0x5;
    case OD_I8: return 0x2;
    case OD_U16: return 0x6;
    case OD_I16: return 0x3;
    case OD_U32: return 0x7;
    case OD_I32: return 0x4;
    case OD_R32: return 0x8;
    case OD_STR4: return 0x9;
    case OD_I24: return 0x10;
  }
  return -1;
}

// One VAR of the EDS: "[1018sub2]" or "[6041]".
struct EdsVar {
  uint16_t index;
  uint8_t sub;
  Section s;
};

std::vector<EdsVar> vars(const Eds &eds) {
  std::vector<EdsVar> v;
  for (const auto &kv : eds) {
    const std::string &name = kv.first;
    if (name.size() < 4 || !std::isxdigit((unsigned char)name[0])) continue;
    auto ot = kv.second.find("ObjectType");
    if (ot == kv.second.end() || std::strtol(ot->second.c_str(), nullptr, 0) != 0x7) continue;
    EdsVar e;
    e.index = (uint16_t)std::strtoul(name.substr(0, 4).c_str(), nullptr, 16);
    size_t p = name.find("sub");
    e.sub = p == std::string::npos ? 0 : (uint8_t)std::strtoul(name.substr(p + 3).c_str(), nullptr, 16);
    e.s = kv.second;
    v.push_back(e);
  }
  return v;
}

void checkAgainst(const std::string &path, const od_table *od, uint8_t node_id) {
  Eds eds = readEds(path);
  ASSERT_TRUE(eds.count("FileInfo")) << path;
  EXPECT_EQ(eds["FileInfo"]["EDSVersion"], "4.0");
  std::vector<EdsVar> vs = vars(eds);
  ASSERT_GT(vs.size(), 20u);
  int matched = 0;
  for (const auto &v : vs) {
    std::string where = path.substr(path.rfind('/') + 1) + " 0x" +
                        [&] { char b[16]; std::snprintf(b, sizeof b, "%04X:%02X", v.index, v.sub); return std::string(b); }();
    const od_entry *e = od_find(od, v.index, v.sub, nullptr);
    ASSERT_NE(e, nullptr) << where << " is in the EDS but not in the node";
    matched++;
    EXPECT_EQ(std::strtol(v.s.at("DataType").c_str(), nullptr, 0), edsType((od_type)e->type)) << where;
    std::string acc = v.s.at("AccessType");
    bool r = acc != "wo", w = acc == "rw" || acc == "rww" || acc == "rwr" || acc == "wo";
    EXPECT_EQ(r, (e->access & OD_R) != 0) << where << " access " << acc;
    EXPECT_EQ(w, (e->access & OD_W) != 0) << where << " access " << acc;
    EXPECT_EQ(v.s.at("PDOMapping") == "1", (e->access & OD_MAP) != 0) << where;
    auto dv = v.s.find("DefaultValue");
    if (dv == v.s.end()) continue;
    std::string d = dv->second;
    if (e->type == OD_STR4) {
      char got[5] = {0};
      std::memcpy(got, e->ptr, 4);
      EXPECT_EQ(d, std::string(got)) << where;
    } else if (e->type == OD_R32) {
      float f;
      uint32_t raw = od_get(e);
      std::memcpy(&f, &raw, 4);
      EXPECT_FLOAT_EQ((float)std::strtod(d.c_str(), nullptr), f) << where;
    } else {
      long long want;
      if (d.rfind("$NODEID+", 0) == 0)
        want = node_id + std::strtoll(d.c_str() + 8, nullptr, 0);
      else
        want = std::strtoll(d.c_str(), nullptr, 0);
      long long got = (long long)od_get(e);
      if (e->type == OD_I8) got = (int8_t)got;
      if (e->type == OD_I16) got = (int16_t)got;
      if (e->type == OD_I32) got = (int32_t)got;
      EXPECT_EQ(want, got) << where << " default";
    }
  }
  // and nothing the node has is missing from the EDS
  for (int i = 0; i < od->n; i++) {
    bool found = false;
    for (const auto &v : vs)
      if (v.index == od->e[i].index && v.sub == od->e[i].sub) found = true;
    EXPECT_TRUE(found) << "0x" << std::hex << od->e[i].index << ":" << (int)od->e[i].sub << " ("
                       << od->e[i].name << ") is in the node but not in " << path;
  }
  EXPECT_EQ(matched, od->n);
}

}  // namespace

TEST(CanEds, DriveEdsDescribesTheVirtualDrive) {
  static drive_node d;
  drive_node_init(&d, 0, 0);  // S1: the EDS's 0x607D/0x607F defaults are S1's
  checkAgainst(std::string(MODICAS_SOURCE_DIR) + "/proto/pa10_drive.eds", &d.base.od, 1);
}

TEST(CanEds, FtsEdsDescribesTheVirtualSensor) {
  static fts_node f;
  fts_node_init(&f, 0);
  checkAgainst(std::string(MODICAS_SOURCE_DIR) + "/proto/pa10_fts.eds", &f.base.od, CANP_NODE_FTS);
}

// The multi-axis profile's device (proto/pa10_maxis.eds, written by
// proto/gen_maxis_eds.py): every object of the six axes at +k x 0x800 with
// axis k's own defaults, the 48-byte mappings, the device's identity.
TEST(CanEds, MultiAxisEdsDescribesTheVirtualDevice) {
  static drive_node axes[6];
  static maxis_node dev;
  drive_node *p[6];
  for (int k = 0; k < 6; k++) {
    drive_node_init(&axes[k], k, 1);
    p[k] = &axes[k];
  }
  maxis_node_init(&dev, p);
  checkAgainst(std::string(MODICAS_SOURCE_DIR) + "/proto/pa10_maxis.eds", &dev.base.od, CANP_NODE_MAXIS);
  Eds eds = readEds(std::string(MODICAS_SOURCE_DIR) + "/proto/pa10_maxis.eds");
  EXPECT_EQ(std::strtoul(eds["DeviceInfo"]["ProductNumber"].c_str(), nullptr, 0), CANP_MAXIS_PRODUCT);
  // by hand: axis 3 (E1, k = 2) controlword at 0x6040 + 2 x 0x800 = 0x7040, 16 bits,
  // the 5th entry of the RPDO, its 24-bit velocity 0x2004 + 0x1000 = 0x3004 the 6th;
  // W3's position (k = 5) 0x8864, 32 bits, the 17th of the TPDO
  EXPECT_EQ(eds["1600sub5"]["DefaultValue"], "0x70400010");
  EXPECT_EQ(eds["1600sub6"]["DefaultValue"], "0x30040018");
  EXPECT_EQ(eds["1600subD"]["DefaultValue"], "0x20100008");
  EXPECT_EQ(eds["3004"]["DataType"], "0x0010");
  EXPECT_EQ(eds["1A00sub11"]["DefaultValue"], "0x88640020");  // sub 0x11 = 17
  EXPECT_EQ(eds["1600sub0"]["DefaultValue"], "14");
  EXPECT_EQ(eds["1A00sub0"]["DefaultValue"], "18");
  // E1's own limits (137 deg, 114 deg/s), not S1's
  EXPECT_EQ(eds["707Dsub2"]["DefaultValue"], "2391101");
  EXPECT_EQ(eds["707F"]["DefaultValue"], "1989675");
}

TEST(CanEds, DeviceInfoMatchesTheProfile) {
  Eds eds = readEds(std::string(MODICAS_SOURCE_DIR) + "/proto/pa10_drive.eds");
  EXPECT_EQ(std::strtoul(eds["DeviceInfo"]["VendorNumber"].c_str(), nullptr, 0), CANP_VENDOR_ID);
  EXPECT_EQ(std::strtoul(eds["DeviceInfo"]["ProductNumber"].c_str(), nullptr, 0), CANP_DRIVE_PRODUCT);
  EXPECT_EQ(eds["DeviceInfo"]["BaudRate_1000"], "1");
  EXPECT_EQ(eds["DeviceInfo"]["NrOfRXPDO"], "1");
  EXPECT_EQ(eds["DeviceInfo"]["NrOfTXPDO"], "1");
  for (int d = 2; d <= 7; d++) {
    char k[16];
    std::snprintf(k, sizeof k, "Dummy%04X", d);
    EXPECT_EQ(eds["DummyUsage"][k], "1") << k;  // the FD group RPDO maps dummies
  }
}

// Each EDS names the CAN profile it belongs to (issue 13 section 1): a
// comment line "CAN profile: NAME" with the name modicasd's --can takes.
TEST(CanEds, EachEdsNamesItsProfile) {
  const struct {
    const char *file, *want;
  } cases[] = {{"pa10_drive.eds", "CAN profile: per_joint"},
               {"pa10_maxis.eds", "CAN profile: multi_axis"},
               {"pa10_fts.eds", "CAN profile: both (per_joint and multi_axis)"}};
  for (const auto &c : cases) {
    Eds eds = readEds(std::string(MODICAS_SOURCE_DIR) + "/proto/" + c.file);
    auto &cm = eds["Comments"];
    int lines = std::atoi(cm["Lines"].c_str());
    ASSERT_GT(lines, 0) << c.file;
    int found = 0;
    for (int i = 1; i <= lines; i++) {
      const std::string &l = cm["Line" + std::to_string(i)];
      EXPECT_FALSE(l.empty()) << c.file << " Line" << i;  // Lines= counts them all
      if (l.rfind(c.want, 0) == 0) found++;
    }
    EXPECT_FALSE(cm.count("Line" + std::to_string(lines + 1))) << c.file;
    EXPECT_EQ(found, 1) << c.file;
  }
}
