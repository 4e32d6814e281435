// The robot description: what the components read beside the URDF, and the clear errors of a
// malformed one (file:line).
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "foothold/model/robot_description.hpp"

using namespace foothold::model;

namespace {

const std::string kSource = FOOTHOLD_SOURCE_DIR;

/// A description file in a fresh folder beside a copy of HRP-2's URDF and posture.
struct Folder {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("foothold_description_" + std::to_string(getpid()));
  Folder() {
    std::filesystem::create_directories(dir);
    std::filesystem::copy_file(kSource + "/sim/robots/hrp2/hrp2.urdf", dir / "robot.urdf",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(kSource + "/sim/robots/hrp2/half_sitting.txt", dir / "posture.txt",
                               std::filesystem::copy_options::overwrite_existing);
  }
  ~Folder() { std::filesystem::remove_all(dir); }
  std::string write(const std::string& text) const {
    const std::string path = (dir / "description.xml").string();
    std::ofstream(path) << text;
    return path;
  }
};

std::string error_of(const std::string& path) {
  try {
    read_robot_description(path);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST(RobotDescription, Hrp2sNamesItsFeetWaistAndPostureBesideItsUrdf) {
  const RobotDescription robot = read_robot_description(kSource + "/sim/robots/hrp2/robot.xml");
  EXPECT_EQ(robot.urdf, kSource + "/sim/robots/hrp2/hrp2.urdf");
  EXPECT_EQ(robot.feet, (std::vector<std::string>{"RLEG_LINK5", "LLEG_LINK5"}));
  EXPECT_EQ(robot.waist, "BODY");
  EXPECT_EQ(robot.posture, kSource + "/sim/robots/hrp2/half_sitting.txt");
  EXPECT_TRUE(robot.sole_box.empty()) << "HRP-2's soles are its URDF collision boxes";
}

TEST(RobotDescription, ABareUrdfIsADescriptionWithOnlyItsUrdf) {
  const std::string urdf = kSource + "/sim/robots/hrp2/hrp2.urdf";
  const RobotDescription robot = read_robot_description(urdf);
  EXPECT_EQ(robot.urdf, urdf);
  EXPECT_TRUE(robot.feet.empty());
  EXPECT_TRUE(robot.waist.empty());
  // The components then need their own parameters, and say so.
  try {
    described_feet(robot, "");
    FAIL() << "no feet accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("parameter 'feet'"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find(urdf), std::string::npos) << error.what();
  }
  EXPECT_EQ(described_feet(robot, "A B"), (std::vector<std::string>{"A", "B"}));
  EXPECT_THROW(described_waist(robot, ""), std::invalid_argument);
}

TEST(RobotDescription, ParametersWinOverTheDescription) {
  const RobotDescription robot = read_robot_description(kSource + "/sim/robots/hrp2/robot.xml");
  EXPECT_EQ(described_feet(robot, "LEFT RIGHT"), (std::vector<std::string>{"LEFT", "RIGHT"}));
  EXPECT_EQ(described_waist(robot, "CHEST"), "CHEST");
  EXPECT_EQ(described_sole(robot, {0, 0, -0.1, 0.2, 0.1, 0.02}).size(), 6u);
  EXPECT_EQ(described_posture(robot, ""), robot.posture);
  EXPECT_EQ(described_posture(robot, "/root/mine.txt"), "/root/mine.txt");
  try {
    read_robot_parameter("", "/anything");
    FAIL() << "an empty robot parameter was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("parameter 'robot' is required"), std::string::npos) << error.what();
  }
}

TEST(RobotDescription, ReadsASoleAndResolvesPathsAgainstItsFolder) {
  Folder folder;
  const std::string path = folder.write(
      "<robot_description urdf=\"robot.urdf\">\n"
      "  <feet right=\"RLEG_LINK5\" left=\"LLEG_LINK5\"/>\n"
      "  <sole centre=\"0.02 0 -0.09\" size=\"0.22 0.12 0.02\"/>\n"
      "  <posture file=\"posture.txt\"/>\n"
      "</robot_description>\n");
  const RobotDescription robot = read_robot_description(path);
  EXPECT_EQ(robot.urdf, (folder.dir / "robot.urdf").string());
  EXPECT_EQ(robot.posture, (folder.dir / "posture.txt").string());
  EXPECT_EQ(robot.sole_box, (std::vector<double>{0.02, 0, -0.09, 0.22, 0.12, 0.02}));
}

TEST(RobotDescription, AMalformedOneNamesFileLineAndWhat) {
  Folder folder;
  struct Bad {
    const char* text;
    int line;
    const char* what;
  };
  const Bad cases[] = {
      {"<robot_description urdf=\"robot.urdf\">\n<feet right=\"A\"/>\n</robot_description>", 2, "needs attribute 'left'"},
      {"<robot_description urdf=\"robot.urdf\">\n<hands/>\n</robot_description>", 2, "unknown element <hands>"},
      {"<robot_description urdf=\"robot.urdf\">\n<waist link=\"B\" side=\"x\"/>\n</robot_description>", 2, "unknown attribute 'side'"},
      {"<robot_description urdf=\"robot.urdf\">\n<waist link=\"B\"/>\n<waist link=\"C\"/>\n</robot_description>", 3, "given twice"},
      {"<robot_description urdf=\"robot.urdf\">\n<sole centre=\"0 0\" size=\"1 1 1\"/>\n</robot_description>", 2, "expected three numbers"},
      {"<robot_description urdf=\"robot.urdf\">\n<sole centre=\"0 0 0\" size=\"1 0 1\"/>\n</robot_description>", 2, "positive numbers"},
      {"<robot_description urdf=\"missing.urdf\">\n</robot_description>", 1, "does not exist"},
      {"<robot_description>\n</robot_description>", 1, "needs attribute 'urdf'"},
      {"<robot_description urdf=\"robot.urdf\">\n<posture file=\"none.txt\"/>\n</robot_description>", 2, "does not exist"},
      {"<robots/>", 1, "expected <robot_description>"},
      {"<robot_description urdf=\"robot.urdf\">\n<feet right=\"A\" left=\"B\">\n</robot_description>", 2, "cannot read"},
  };
  for (const Bad& bad : cases) {
    const std::string path = folder.write(bad.text);
    const std::string error = error_of(path);
    EXPECT_NE(error.find(bad.what), std::string::npos) << bad.text << "\n -> " << error;
    EXPECT_EQ(error.rfind(path + ":" + std::to_string(bad.line) + ": ", 0), 0u) << bad.text << "\n -> " << error;
  }
}
