// Seeded, bounded mutation fuzzing of every text input a user hands foothold: deployment XML,
// scene XML, URDF and HQP JSON. Each mutated text is parsed; it is accepted, or rejected with
// the exception type of its parser and a message naming the file (the line too, where the
// format has lines). No crash, no other exception, no hang (every case is bounded).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>

#include "foothold/model/robot_model.hpp"
#include "foothold/runtime/deployment.hpp"
#include "foothold/runtime/mcap.hpp"
#include "foothold/sim/scene.hpp"
#include "hqp_json.hpp"
#include "support/mcap_sample.hpp"

namespace {

std::string source(const std::string& relative) { return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative; }

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// One to four edits: a byte replaced by a character that matters to the format, a byte
/// removed, a piece of the text duplicated, a number made huge, negative, NaN or empty.
std::string mutate(std::string text, std::mt19937& random) {
  static const char* const specials[] = {"<", ">", "\"", "/", "=", " ", "\n", "[", "]", "{", "}",
                                         ",", ":", "-", "e", "0", "nan", "inf", "1e308", "-1",
                                         "&", "<!--", "\0"};
  const int edits = 1 + static_cast<int>(random() % 4);
  for (int e = 0; e < edits && !text.empty(); ++e) {
    const std::size_t at = random() % text.size();
    switch (random() % 4) {
      case 0: text.replace(at, 1, specials[random() % (sizeof specials / sizeof *specials)]); break;
      case 1: text.erase(at, 1 + random() % 8); break;
      case 2: {
        const std::size_t length = std::min<std::size_t>(1 + random() % 40, text.size() - at);
        text.insert(random() % text.size(), text.substr(at, length));
        break;
      }
      default: {
        // A number somewhere: made extreme.
        const std::size_t digit = text.find_first_of("0123456789", at);
        if (digit == std::string::npos) break;
        static const char* const numbers[] = {"1e999", "-0", "nan", "", "99999999999", "-7", "0.0"};
        const std::size_t end = text.find_first_not_of("0123456789.e-", digit);
        text.replace(digit, (end == std::string::npos ? text.size() : end) - digit,
                     numbers[random() % (sizeof numbers / sizeof *numbers)]);
      }
    }
  }
  return text;
}

struct Counts {
  int cases = 0, accepted = 0, rejected = 0;
};

/// Parses `cases` mutations of `base`; `parse` throws what its parser throws.
template <class Error>
Counts fuzz(const std::string& base, const std::string& name, int cases, unsigned seed,
            const std::function<void(const std::string&)>& parse, bool needs_line) {
  std::mt19937 random(seed);
  Counts counts;
  for (int i = 0; i < cases; ++i) {
    const std::string text = mutate(base, random);
    const auto start = std::chrono::steady_clock::now();
    try {
      parse(text);
      ++counts.accepted;
    } catch (const Error& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find(name), std::string::npos) << "case " << i << ": " << what;
      if (needs_line) {
        EXPECT_NE(what.find(name + ":"), std::string::npos) << "case " << i << ": " << what;
      }
      ++counts.rejected;
    }
    // Not a benchmark: a parser that takes seconds on a few-kB text is looping.
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5))
        << "case " << i << ", input:\n" << text.substr(0, 600);
    ++counts.cases;
  }
  std::printf("%s: %d cases, %d accepted, %d rejected with a located error, 0 crashes\n", name.c_str(),
              counts.cases, counts.accepted, counts.rejected);
  return counts;
}

}  // namespace

TEST(ParserFuzz, DeploymentXml) {
  const std::string base = read_text(source("deploy/walk_obstacles.xml"));
  ASSERT_FALSE(base.empty());
  const Counts c = fuzz<foothold::runtime::DeploymentError>(
      base, "walk_obstacles.xml", 5000, 1,
      [](const std::string& text) { foothold::runtime::parse_deployment(text, "walk_obstacles.xml", source("deploy")); },
      true);
  EXPECT_GT(c.rejected, c.cases / 10);
  EXPECT_GT(c.accepted, 0);
}

TEST(ParserFuzz, SceneXml) {
  const std::string base = read_text(source("sim/scenes/random_obstacles.xml"));
  ASSERT_FALSE(base.empty());
  const Counts c = fuzz<foothold::sim::SceneError>(
      base, "random_obstacles.xml", 5000, 2,
      [](const std::string& text) { foothold::sim::parse_scene(text, "random_obstacles.xml"); }, true);
  EXPECT_GT(c.rejected, c.cases / 10);
  EXPECT_GT(c.accepted, 0);
}

TEST(ParserFuzz, Urdf) {
  const std::string base = read_text(source("sim/robots/hrp2/hrp2.urdf"));
  ASSERT_FALSE(base.empty());
  // urdfdom reports no line numbers: the file name is what a message must carry.
  const Counts c = fuzz<foothold::model::ModelError>(
      base, "hrp2.urdf", 2000, 3,
      [](const std::string& text) { foothold::model::RobotModel::from_urdf_string(text, "hrp2.urdf"); }, false);
  EXPECT_GT(c.rejected, c.cases / 20);
  EXPECT_GT(c.accepted, 0);
}

TEST(ParserFuzz, HqpJson) {
  const std::string base = R"({
  "num_variables": 3,
  "solver": "hcod",
  "levels": [
    { "name": "dynamics", "A": [[1, 0, 0], [0, 1, 1]], "lower": [0, -1], "upper": [0, "inf"] },
    { "name": "task", "A": [[1, 1, 1]], "lower": [1], "upper": [1], "damping": 0.001 }
  ]
})";
  const Counts c = fuzz<std::runtime_error>(
      base, "problem.json", 10000, 4,
      [](const std::string& text) { foothold::hqp::problem_from_json(text, "problem.json"); }, false);
  EXPECT_GT(c.rejected, c.cases / 10);
  EXPECT_GT(c.accepted, 0);
}

namespace {
std::string temp(const std::string& name) { return ::testing::TempDir() + "/fuzz_" + name; }
void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}
}  // namespace

// Seeded, bounded mutation fuzzing: every mutated file is read completely or rejected with an
// McapError naming the file; no crash, no other exception, no hang (the loop is bounded).
// Half the cases start from a file without CRCs (as other writers may write), so that the
// parsers behind the CRC checks meet corrupt structures too.
TEST(ParserFuzz, McapRecordings) {
  std::string bases[2];
  for (int with_crc = 0; with_crc < 2; ++with_crc) {
    const std::string path = temp("fuzz_base.mcap");
    foothold::test::write_sample(path, with_crc ? foothold::runtime::mcap::Compression::zstd
                                                : foothold::runtime::mcap::Compression::none,
                                 300, 2000, with_crc == 1);
    bases[with_crc] = read_text(path);
  }
  std::mt19937 random(2026);
  int accepted = 0, rejected = 0;
  const int cases = 4000;
  for (int i = 0; i < cases; ++i) {
    std::string bytes = bases[i % 2];
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = random() % bytes.size();
      switch (random() % 4) {
        case 0: bytes[at] = static_cast<char>(random()); break;
        case 1: bytes[at] ^= static_cast<char>(1u << (random() % 8)); break;
        case 2: bytes.resize(at); break;
        default: bytes.insert(at, std::string(1 + random() % 9, static_cast<char>(random())));
      }
      if (bytes.empty()) bytes = "x";
    }
    const std::string fuzz_path = temp("fuzz.mcap");
    write_file(fuzz_path, bytes);
    try {
      const foothold::runtime::mcap::Reader reader(fuzz_path);
      std::size_t n = 0;
      reader.for_each_message([&](const foothold::runtime::mcap::MessageView&) { ++n; });
      ++accepted;
    } catch (const foothold::runtime::mcap::McapError& error) {
      ASSERT_NE(std::string(error.what()).find(fuzz_path), std::string::npos) << error.what();
      ++rejected;
    }
  }
  std::printf("fuzz: %d cases, %d read, %d rejected with a located error, 0 crashes\n", cases,
              accepted, rejected);
  // Both outcomes occur: the mutations reach past the checks into the parsers.
  EXPECT_GT(rejected, cases / 10);
  EXPECT_GT(accepted, cases / 10);
}

