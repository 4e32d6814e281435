// WalkLog on synthetic runs: the summary's figures, the CSV layout, the PNG files, and the
// errors a bad output path gives.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "foothold/recorder/walk_log.hpp"

using namespace foothold::recorder;

namespace {

constexpr double kPeriod = 0.01;

// A fresh empty folder for one test's files.
std::string make_folder(const std::string& name) {
  const std::string folder = testing::TempDir() + "walk_log_test_" + name + "_" +
                             std::to_string(::getpid());
  ::mkdir(folder.c_str(), 0755);
  return folder;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Sample k of a run at kPeriod with the CoM at `com` and its reference offset by `offset`.
WalkSample sample_at(std::size_t k, Vec3 com, Vec3 offset = {0, 0, 0}, bool walking = true) {
  WalkSample s;
  s.time = static_cast<double>(k) * kPeriod;
  s.walking = walking;
  s.com_measured = com;
  s.com_reference = {com[0] + offset[0], com[1] + offset[1], com[2] + offset[2]};
  s.left.measured = {com[0], com[1] + 0.1, 0.1};
  s.left.reference = {com[0], com[1] + 0.1, 0.1 + 0.02 * std::sin(s.time)};
  s.right.measured = {com[0], com[1] - 0.1, 0.1};
  s.right.reference = s.right.measured;
  s.left.mode = (k / 50) % 2 ? FootMode::swing : FootMode::support;
  s.left.contact_points = s.left.mode == FootMode::support ? 4 : 0;
  s.right.contact_points = 4;
  return s;
}

// 3 m along x, then 4 m along y, 1 cm per tick: path 7 m, displacement 5 m.
WalkLog l_shaped_walk() {
  WalkLog log(kPeriod, 7.01);
  for (std::size_t k = 0; k <= 700; ++k) {
    const double s = 0.01 * static_cast<double>(k);
    log.add(sample_at(k, s <= 3.0 ? Vec3{s, 0, 0.8} : Vec3{3.0, s - 3.0, 0.8}));
  }
  return log;
}

struct PngSize {
  bool signature_ok = false;
  std::uint32_t width = 0, height = 0;
};

PngSize png_size(const std::string& path) {
  const std::string bytes = read_file(path);
  PngSize size;
  if (bytes.size() < 24) return size;
  size.signature_ok = bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 &&
                      bytes.compare(12, 4, "IHDR") == 0;  // IHDR must come first
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<std::uint8_t>(bytes[at + i]);
    return v;
  };
  size.width = u32(16);
  size.height = u32(20);
  return size;
}

}  // namespace

TEST(WalkLog, ComTrackingErrorIsTheRmsAndMaxOfThePlaneDistance) {
  WalkLog log(kPeriod);
  // Walking: offsets 3 cm and 4 cm alternately (RMS 3.5355 cm, not the mean 3.5 cm); standing:
  // 3 cm x and 4 cm y (5 cm in the plane; the z offset does not count).
  for (std::size_t k = 0; k < 100; ++k)
    log.add(sample_at(k, {0.01 * k, 0, 0.8}, {k % 2 ? 0.03 : 0.0, k % 2 ? 0.0 : -0.04, 0.5}));
  for (std::size_t k = 100; k < 150; ++k)
    log.add(sample_at(k, {1.0, 0, 0.8}, {0.03, 0.04, 0.0}, false));
  const WalkSummary s = log.summary();
  EXPECT_EQ(s.com_error_walking.ticks, 100u);
  EXPECT_NEAR(s.com_error_walking.rms, std::sqrt((0.03 * 0.03 + 0.04 * 0.04) / 2), 1e-12);
  EXPECT_NEAR(s.com_error_walking.max, 0.04, 1e-12);
  EXPECT_EQ(s.com_error_all.ticks, 150u);
  EXPECT_NEAR(s.com_error_all.rms,
              std::sqrt((50 * 0.03 * 0.03 + 50 * 0.04 * 0.04 + 50 * 0.05 * 0.05) / 150), 1e-12);
  EXPECT_NEAR(s.com_error_all.max, 0.05, 1e-12);
  EXPECT_EQ(s.walking_ticks, 100u);
}

TEST(WalkLog, TicksWithoutAReferenceAreLeftOutOfTheTrackingError) {
  WalkLog log(kPeriod);
  log.add(sample_at(0, {0, 0, 0.8}, {std::nan(""), std::nan(""), 0}));
  log.add(sample_at(1, {0, 0, 0.8}, {0.02, 0, 0}));
  const WalkSummary s = log.summary();
  EXPECT_EQ(s.com_error_all.ticks, 1u);
  EXPECT_NEAR(s.com_error_all.rms, 0.02, 1e-12);
}

TEST(WalkLog, DistanceIsThePathLengthAndTheDisplacementInThePlane) {
  const WalkSummary s = l_shaped_walk().summary();
  EXPECT_NEAR(s.path_length, 7.0, 1e-9);
  EXPECT_NEAR(s.displacement, 5.0, 1e-9);
}

TEST(WalkLog, DurationAndEarlyEndAgainstThePlannedDuration) {
  WalkLog full(kPeriod, 1.0), early(kPeriod, 1.0), unknown(kPeriod);
  for (std::size_t k = 0; k < 100; ++k) {
    full.add(sample_at(k, {0, 0, 0.8}));
    unknown.add(sample_at(k, {0, 0, 0.8}));
    if (k < 50) early.add(sample_at(k, {0, 0, 0.8}));
  }
  EXPECT_NEAR(full.summary().duration, 1.0, 1e-12);
  EXPECT_FALSE(full.summary().ended_early);
  EXPECT_NE(to_text(full.summary()).find("planned duration    1.000 s: ran to the end"),
            std::string::npos);
  EXPECT_TRUE(early.summary().ended_early);
  EXPECT_NE(to_text(early.summary()).find("ended at t = 0.490 s of planned 1.000 s"),
            std::string::npos) << to_text(early.summary());
  EXPECT_FALSE(unknown.summary().ended_early);
  EXPECT_NE(to_text(unknown.summary()).find("unknown"), std::string::npos);
}

TEST(WalkLog, CountersAreTheTaskStacksAtTheLastTick) {
  WalkLog log(kPeriod);
  for (std::size_t k = 0; k < 10; ++k) {
    WalkSample s = sample_at(k, {0, 0, 0.8});
    s.steps = k;
    s.one_point_landings = k / 2;
    s.two_point_landings = k / 3;
    s.patch_landings = k / 6;
    s.rejected_contacts = k / 4;
    s.stale_references = k / 5;
    log.add(s);
  }
  const WalkSummary s = log.summary();
  EXPECT_EQ(s.steps, 9u);
  EXPECT_EQ(s.one_point_landings, 4u);
  EXPECT_EQ(s.two_point_landings, 3u);
  EXPECT_EQ(s.patch_landings, 1u);
  EXPECT_EQ(s.rejected_contacts, 2u);
  EXPECT_EQ(s.stale_references, 1u);
  const std::string text = to_text(s);
  EXPECT_NE(text.find("steps               9\n"), std::string::npos) << text;
  EXPECT_NE(text.find("4 one-point, 3 two-point, 1 patch"), std::string::npos) << text;
}

TEST(WalkLog, AnEmptyLogSaysSoAndHasNoFigure) {
  const WalkLog log(kPeriod);
  EXPECT_EQ(log.summary().ticks, 0u);
  EXPECT_EQ(to_text(log.summary()), "walk summary\n  no sample recorded\n");
  EXPECT_THROW(log.write_figures(make_folder("empty") + "/walk"), std::logic_error);
}

TEST(WalkLog, PreallocatedCapacityIsReported) {
  WalkLog log(kPeriod);
  log.reserve(2);
  EXPECT_TRUE(log.has_room());
  log.add(sample_at(0, {0, 0, 0}));
  log.add(sample_at(1, {0, 0, 0}));
  EXPECT_FALSE(log.has_room());
}

TEST(WalkLog, CsvHasAHeaderWithUnitsAndOneRowPerTickOfEqualWidth) {
  const WalkLog log = l_shaped_walk();
  const std::string path = make_folder("csv") + "/walk.csv";
  log.write_csv(path);
  std::istringstream in(read_file(path));
  std::string header;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("t_s,com_x_m,com_y_m,com_z_m,com_ref_x_m,", 0), 0u) << header;
  const auto columns = [](const std::string& line) {
    return 1 + static_cast<std::size_t>(std::count(line.begin(), line.end(), ','));
  };
  EXPECT_EQ(columns(header), 32u);
  std::size_t rows = 0;
  std::string row, last;
  for (; std::getline(in, row); ++rows) {
    ASSERT_EQ(columns(row), columns(header)) << "row " << rows << ": " << row;
    last = row;
  }
  EXPECT_EQ(rows, log.samples().size());
  // The last row: t = 7 s, CoM at (3, 4), walking, no walking_reference (zmp nan).
  EXPECT_EQ(last.rfind("7.000000,3,4,0.8,", 0), 0u) << last;
  EXPECT_NE(last.find(",support,support,4,4,0,1,0,0,0,0,0,nan,nan"), std::string::npos) << last;
}

TEST(WalkLog, FiguresArePngFilesOfTheExpectedSize) {
  const std::string prefix = make_folder("figures") + "/walk";
  l_shaped_walk().write_figures(prefix);
  for (const char* foot : {"_right_foot.png", "_left_foot.png"}) {
    const PngSize size = png_size(prefix + foot);
    EXPECT_TRUE(size.signature_ok) << foot;
    EXPECT_EQ(size.width, static_cast<std::uint32_t>(kFootFigureWidth)) << foot;
    EXPECT_EQ(size.height, static_cast<std::uint32_t>(kFootFigureHeight)) << foot;
  }
  // Equal scales: the walk spans 3 m in x and 4 m in y, so the plane figure is taller than
  // wide, and the taller side takes the full height.
  const PngSize com = png_size(prefix + "_com.png");
  EXPECT_TRUE(com.signature_ok);
  EXPECT_EQ(com.height, static_cast<std::uint32_t>(kComFigureMaxHeight));
  EXPECT_LT(com.width, com.height);
}

TEST(WalkLog, AFlatWalkStillGetsAReadablePlaneFigure) {
  WalkLog log(kPeriod);
  for (std::size_t k = 0; k < 10; ++k) log.add(sample_at(k, {0, 0, 0.8}));  // not moving
  const std::string prefix = make_folder("flat") + "/walk";
  log.write_figures(prefix);
  const PngSize com = png_size(prefix + "_com.png");
  EXPECT_TRUE(com.signature_ok);
  EXPECT_GE(com.width, 320u);
  EXPECT_GE(com.height, 320u);
}

TEST(WalkLog, WritingIntoAMissingFolderNamesThePathAndTheReason) {
  const WalkLog log = l_shaped_walk();
  const std::string missing = make_folder("missing") + "/no_such_folder";
  try {
    log.write_csv(missing + "/walk.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write '" + missing + "/walk.csv': No such file or directory");
  }
  try {
    log.write_figures(missing + "/walk");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write '" + missing + "/walk_com.png': No such file or directory");
  }
}

TEST(WalkLog, TheOutputPrefixIsCheckedBeforeTheRun) {
  const std::string folder = make_folder("prefix");
  EXPECT_NO_THROW(WalkLog::check_output_prefix(folder + "/walk"));
  const auto check_error = [](const std::string& prefix) {
    try {
      WalkLog::check_output_prefix(prefix);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(check_error(folder + "/nowhere/walk"),
            "output folder '" + folder + "/nowhere' (of '" + folder +
                "/nowhere/walk'): No such file or directory");
  write_text_file(folder + "/file", "not a folder");
  EXPECT_EQ(check_error(folder + "/file/walk"),
            "output folder '" + folder + "/file' (of '" + folder + "/file/walk') is not a folder");
  EXPECT_EQ(check_error(folder + "/"),
            "output prefix '" + folder + "/' names no file; expected a path prefix such as "
            "'results/walk'");
}
