// Plugin loading errors name the library; a loaded plugin really comes from dlopen.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "foothold/component.hpp"
#include "foothold/parameters.hpp"
#include "foothold/runtime/plugin_loader.hpp"

using namespace foothold::runtime;

namespace {
std::string test_plugin(const std::string& name) {
  return std::string(FOOTHOLD_TEST_PLUGIN_DIR) + "/libfoothold_" + name + ".so";
}
std::string load_error(const std::string& what) {
  PluginLoader loader;
  try {
    loader.create(what);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}
}  // namespace

TEST(PluginLoader, MissingFileNamesTheLibraryAndTheFolders) {
  const std::string error = load_error("does_not_exist");
  EXPECT_NE(error.find("libfoothold_does_not_exist.so not found in ["), std::string::npos) << error;
  EXPECT_NE(error.find(FOOTHOLD_PLUGIN_DIR), std::string::npos) << error;
  const std::string by_path = load_error("/nowhere/libfoothold_x.so");
  EXPECT_NE(by_path.find("'/nowhere/libfoothold_x.so' not found"), std::string::npos) << by_path;
}

TEST(PluginLoader, MissingSymbolNamesTheLibrary) {
  const std::string error = load_error(test_plugin("test_no_symbol"));
  EXPECT_NE(error.find("libfoothold_test_no_symbol.so': symbol foothold_plugin_abi_version is missing"),
            std::string::npos) << error;
}

TEST(PluginLoader, AbiMismatchNamesBothVersions) {
  const std::string error = load_error(test_plugin("test_bad_abi"));
  EXPECT_NE(error.find("libfoothold_test_bad_abi.so': plugin ABI version 999, this runtime needs version " +
                       std::to_string(FOOTHOLD_PLUGIN_ABI_VERSION)),
            std::string::npos) << error;
}

TEST(PluginLoader, NotASharedLibraryIsADlopenError) {
  const std::string error = load_error(std::string(FOOTHOLD_SOURCE_DIR) + "/test/netns_run.sh");
  EXPECT_NE(error.find("netns_run.sh': dlopen failed"), std::string::npos) << error;
}

TEST(PluginLoader, LoadsAShippedPluginAndSharesTheLibrary) {
  PluginLoader loader;
  ComponentHandle a = loader.create("joint_pd");
  ComponentHandle b = loader.create("joint_pd");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a.library(), b.library());
  EXPECT_STREQ(a.library()->descriptor().name, "joint_pd");
  foothold::Declarations declarations;
  a->declare(declarations);
  ASSERT_EQ(declarations.ports().size(), 2u);
  EXPECT_EQ(declarations.ports()[0].type_name, "foothold::msg::RobotState");
}

// Declared defaults are shown (describe, the component READMEs) as the shortest text that
// reads back as the same double, and parsing that text gives the value back exactly.
TEST(Declarations, DefaultsAreTheShortestTextThatRoundTrips) {
  foothold::Declarations declarations;
  double tenth = 0, third = 0, tiny = 0;
  std::vector<double> list;
  declarations.parameter("tenth", tenth, 0.1, "a tenth");
  declarations.parameter("third", third, 1.0 / 3.0, "a third");
  declarations.parameter("tiny", tiny, 1e-9, "tiny");
  declarations.parameter("list", list, {0.3, -0.045, 2.0}, "a list");
  const auto& specs = declarations.parameters();
  EXPECT_EQ(specs[0].default_text, "0.1");
  EXPECT_EQ(specs[2].default_text, "1e-09");
  EXPECT_EQ(specs[3].default_text, "0.3 -0.045 2");
  EXPECT_EQ(std::stod(specs[1].default_text), 1.0 / 3.0);   // exact, all 16 digits kept
  EXPECT_EQ(foothold::real_text(1.0 / 3.0), specs[1].default_text);
  foothold::assign_parameter(specs[1], specs[1].default_text);
  EXPECT_EQ(third, 1.0 / 3.0);
}
