// test_hal_registry.cpp - HAL instances register themselves (hal_registry.h):
// the registry lists exactly the instances linked into this program, with
// unique names; hal_find takes a linked name without touching the module
// directory; modules are loaded, checked and refused as the header says
// (test modules from tests/hal/hal_testmod.c in build/lib/test/).
//
// Oracle for "exactly the linked ones": MODICAS_TEST_LINKED_HALS, the list
// the Makefile links this program with (-Wl,-u,modicas_hal_<id> per name);
// the registry is what the linker put into the section.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include "hal.h"
#include "hal_path.h"
#include "hal_registry.h"
#include "mujoco_plant.h"
#include "pa10_can.h"
}

#ifndef MODICAS_TEST_LINKED_HALS
#error "MODICAS_TEST_LINKED_HALS must be defined (the Makefile does it for this file)"
#endif

namespace {

std::vector<std::string> linkedByMakefile() {
  std::istringstream in(MODICAS_TEST_LINKED_HALS);
  std::vector<std::string> v;
  for (std::string w; in >> w;) v.push_back(w);
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<std::string> registryNames() {
  size_t n = 0;
  hal_instance *const *list = hal_registry_linked(&n);
  std::vector<std::string> v;
  for (size_t i = 0; i < n; i++) v.push_back(list[i]->name);
  return v;
}

std::string testModule(const char *file) {
  char dir[512], err[256];
  EXPECT_EQ(hal_path_exe_dir(dir, sizeof dir, err, sizeof err), 0) << err;
  return std::string(dir) + "/../lib/test/" + file;
}

// Sets an environment variable for one scope.
struct ScopedEnv {
  std::string name;
  std::string old;
  bool had;
  ScopedEnv(const char *n, const char *v) : name(n) {
    const char *o = std::getenv(n);
    had = o != nullptr;
    if (had) old = o;
    if (v)
      setenv(n, v, 1);
    else
      unsetenv(n);
  }
  ~ScopedEnv() {
    if (had)
      setenv(name.c_str(), old.c_str(), 1);
    else
      unsetenv(name.c_str());
  }
};

}  // namespace

TEST(HalRegistry, ListsExactlyTheLinkedInstances) {
  std::vector<std::string> got = registryNames();
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, linkedByMakefile());
  // and hal_names() is the same list, NULL-terminated
  std::vector<std::string> names;
  for (const char *const *p = hal_names(); *p; p++) names.push_back(*p);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, got);
}

TEST(HalRegistry, NamesAreUniqueAndEveryEntryIsComplete) {
  size_t n = 0;
  hal_instance *const *list = hal_registry_linked(&n);
  ASSERT_GT(n, 0u);
  std::set<std::string> seen;
  for (size_t i = 0; i < n; i++) {
    ASSERT_NE(list[i], nullptr);
    EXPECT_TRUE(seen.insert(list[i]->name).second) << "twice: " << list[i]->name;
    EXPECT_NE(list[i]->api->open, nullptr);
    EXPECT_NE(list[i]->api->close, nullptr);
  }
  char err[256] = "";
  EXPECT_EQ(hal_registry_check(list, n, err, sizeof err), 0) << err;
}

TEST(HalRegistry, TheSectionHoldsTheDescriptorsTheFilesDefine) {
  // each instance file's own accessor returns the registered descriptor
  EXPECT_EQ(hal_find("mujoco"), hal_mujoco_instance());
  EXPECT_EQ(hal_find("pa10_can"), hal_pa10_can_instance());
  ASSERT_NE(hal_find("ideal"), nullptr);
  EXPECT_STREQ(hal_find("ideal")->name, "ideal");
}

TEST(HalRegistry, CheckRefusesDuplicatesBadNamesAndMissingSlots) {
  hal_instance *ideal = hal_find("ideal");
  ASSERT_NE(ideal, nullptr);
  char err[256];
  hal_instance *dup[2] = {ideal, ideal};
  EXPECT_EQ(hal_registry_check(dup, 2, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("registered twice"), std::string::npos) << err;

  hal_instance bad = *ideal;
  bad.name = "Bad-Name";
  hal_instance *one[1] = {&bad};
  EXPECT_EQ(hal_registry_check(one, 1, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("not a HAL name"), std::string::npos) << err;

  hal_api noclose = *ideal->api;
  noclose.close = nullptr;
  hal_instance half = *ideal;
  half.name = "half";
  half.api = &noclose;
  one[0] = &half;
  EXPECT_EQ(hal_registry_check(one, 1, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("open/close"), std::string::npos) << err;

  hal_instance other = *ideal;
  other.name = "other";
  hal_instance *two[2] = {ideal, &other};
  EXPECT_EQ(hal_registry_check(two, 2, err, sizeof err), 0) << err;
}

TEST(HalRegistry, ALinkedNameNeverLooksAtTheModuleDirectory) {
  // a module directory that does not exist: linked names still resolve
  ScopedEnv e("MODICAS_HAL_DIR", "/nonexistent/modicas-hal-dir");
  hal_instance *h = nullptr;
  char err[256] = "";
  EXPECT_EQ(hal_lookup("ideal", &h, err, sizeof err), HAL_OK) << err;
  EXPECT_EQ(h, hal_find("ideal"));
  EXPECT_EQ(hal_lookup("nosuch", &h, err, sizeof err), HAL_ENOENT);
  EXPECT_EQ(h, nullptr);
  EXPECT_NE(std::string(err).find("/nonexistent/modicas-hal-dir/hal_nosuch.so"), std::string::npos)
      << err;
  EXPECT_EQ(hal_find("nosuch"), nullptr);
}

TEST(HalRegistry, LookupRefusesWhatIsNotAName) {
  hal_instance *h = nullptr;
  char err[256] = "";
  for (const char *bad : {"", "../evil", "a/b", "UPPER", "x.so",
                          "a_name_that_is_much_longer_than_31_chars"}) {
    EXPECT_EQ(hal_lookup(bad, &h, err, sizeof err), HAL_EINVAL) << bad;
    EXPECT_EQ(h, nullptr);
  }
  EXPECT_EQ(hal_lookup(nullptr, &h, err, sizeof err), HAL_EINVAL);
}

TEST(HalRegistry, AModuleIsFoundByNameInTheModuleDirectory) {
  char dir[512], err[256] = "";
  ASSERT_EQ(hal_path_exe_dir(dir, sizeof dir, err, sizeof err), 0) << err;
  ScopedEnv e("MODICAS_HAL_DIR", (std::string(dir) + "/../lib/test").c_str());
  hal_instance *h = nullptr;
  ASSERT_EQ(hal_lookup("testmod", &h, err, sizeof err), HAL_OK) << err;
  ASSERT_NE(h, nullptr);
  EXPECT_STREQ(h->name, "testmod");
  // the module's instance works through the HAL like a linked one
  hal_options o;
  hal_options_default(&o);
  ASSERT_EQ(hal_open(h, &o), HAL_OK);
  hal_robot_state st;
  EXPECT_EQ(hal_robot_read(h, &st), HAL_OK);
  EXPECT_EQ(st.q[0], 0.25);
  EXPECT_EQ(hal_fts_read(h, nullptr), HAL_ENOTSUP);
  hal_close(h);
  // found again: the same descriptor (the loader keeps the module)
  EXPECT_EQ(hal_find("testmod"), h);
  // a module is not a linked instance
  std::vector<std::string> got = registryNames();
  EXPECT_EQ(std::count(got.begin(), got.end(), "testmod"), 0);
}

TEST(HalRegistry, ModulesThatBreakTheRulesAreRefused) {
  hal_instance *h = nullptr;
  char err[512] = "";
  EXPECT_EQ(hal_module_load(testModule("hal_twomods.so").c_str(), nullptr, &h, err, sizeof err),
            HAL_EMODULE);
  EXPECT_NE(std::string(err).find("holds 2 instances"), std::string::npos) << err;
  EXPECT_EQ(h, nullptr);

  EXPECT_EQ(hal_module_load(testModule("hal_ideal.so").c_str(), "ideal", &h, err, sizeof err),
            HAL_EMODULE);
  EXPECT_NE(std::string(err).find("linked into the program already"), std::string::npos) << err;

  EXPECT_EQ(hal_module_load(testModule("hal_badabi.so").c_str(), nullptr, &h, err, sizeof err),
            HAL_EMODULE);
  EXPECT_NE(std::string(err).find("another HAL ABI"), std::string::npos) << err;

  EXPECT_EQ(hal_module_load(testModule("hal_testmod.so").c_str(), "other", &h, err, sizeof err),
            HAL_EMODULE);
  EXPECT_NE(std::string(err).find("not 'other'"), std::string::npos) << err;

  EXPECT_EQ(hal_module_load(testModule("hal_none.so").c_str(), nullptr, &h, err, sizeof err),
            HAL_ENOENT);

  // a file that is not a shared object: dlopen's reason
  EXPECT_EQ(hal_module_load(MODICAS_SOURCE_DIR "/hal/module/hal_module.map", nullptr, &h, err,
                            sizeof err),
            HAL_EMODULE);
  EXPECT_FALSE(std::string(err).empty());
  EXPECT_EQ(h, nullptr);
}

TEST(HalPath, ModelAndModuleDirectoriesFollowTheEnvironmentElseTheExecutable) {
  char exe[512], buf[512], err[256] = "";
  ASSERT_EQ(hal_path_exe_dir(exe, sizeof exe, err, sizeof err), 0) << err;
  std::string up = std::string(exe).substr(0, std::string(exe).rfind('/'));
  {
    ScopedEnv a("MODICAS_MODEL_DIR", nullptr), b("MODICAS_HAL_DIR", "");
    ASSERT_EQ(hal_path_model("pa10_6c.xml", buf, sizeof buf, err, sizeof err), 0) << err;
    EXPECT_EQ(std::string(buf), up + "/share/modicas/models/pa10_6c.xml");
    ASSERT_EQ(hal_path_module_dir(buf, sizeof buf, err, sizeof err), 0) << err;
    EXPECT_EQ(std::string(buf), up + "/lib/modicas");
  }
  {
    ScopedEnv a("MODICAS_MODEL_DIR", "/opt/m"), b("MODICAS_HAL_DIR", "/opt/h");
    ASSERT_EQ(hal_path_model("x.xml", buf, sizeof buf, err, sizeof err), 0) << err;
    EXPECT_STREQ(buf, "/opt/m/x.xml");
    ASSERT_EQ(hal_path_module_dir(buf, sizeof buf, err, sizeof err), 0) << err;
    EXPECT_STREQ(buf, "/opt/h");
    char small[8];
    EXPECT_EQ(hal_path_model("x.xml", small, sizeof small, err, sizeof err), -1);
    EXPECT_EQ(hal_path_model("", buf, sizeof buf, err, sizeof err), -1);
  }
}
