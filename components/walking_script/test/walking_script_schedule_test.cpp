// The walking_script schedule: parsing, the errors researchers will see, and lookup by time.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "walking_script_schedule.hpp"

using foothold::walking_script::Command;
using foothold::walking_script::Schedule;

namespace {

// The message of the std::invalid_argument that parsing `text` throws ("" if none).
std::string parse_error(const std::string& text, double stop_at = 0.0) {
  try {
    Schedule::parse(text, stop_at);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Schedule, ParsesSegmentsInOrderWithATrailingSemicolon) {
  const Schedule s = Schedule::parse(" 0.5 0.2 0 0;\n 8.5 0.2 -0.05 0.1 ; 14 0 0 0; ");
  ASSERT_EQ(s.segments().size(), 3u);
  EXPECT_DOUBLE_EQ(s.segments()[0].start_time, 0.5);
  EXPECT_DOUBLE_EQ(s.segments()[1].forward, 0.2);
  EXPECT_DOUBLE_EQ(s.segments()[1].lateral, -0.05);
  EXPECT_DOUBLE_EQ(s.segments()[1].yaw_rate, 0.1);
  EXPECT_DOUBLE_EQ(s.segments()[2].start_time, 14.0);
  EXPECT_TRUE(s.segments()[2].stands());
}

TEST(Schedule, StandsBeforeTheFirstSegmentAndInAllZeroSegments) {
  const Schedule s = Schedule::parse("1 0.2 0 0; 3 0 0 0; 4 0 0.1 0");
  EXPECT_EQ(s.segment_at(0.999), Schedule::kNone);
  EXPECT_FALSE(s.command_at(0.5).walk);
  const Command walking = s.command_at(2.0);
  EXPECT_TRUE(walking.walk);
  EXPECT_DOUBLE_EQ(walking.forward, 0.2);
  EXPECT_EQ(s.segment_at(3.5), 1);
  EXPECT_FALSE(s.command_at(3.5).walk);
  EXPECT_TRUE(s.command_at(100.0).walk);  // the last segment holds
  EXPECT_DOUBLE_EQ(s.command_at(100.0).lateral, 0.1);
}

TEST(Schedule, ATimeARoundingErrorShortOfAStartTimeStartsTheSegment) {
  const Schedule s = Schedule::parse("0 0 0 0; 1 0.2 0 0", 3.0);
  EXPECT_EQ(s.segment_at(1.0 - 1e-12), 1);
  EXPECT_EQ(s.segment_at(1.0 - 1e-6), 0);  // a microsecond early is not a rounding error
  EXPECT_EQ(s.segment_at(3.0 - 1e-12), Schedule::kNone);
  EXPECT_EQ(s.segment_at(3.0 - 1e-6), 1);
}

TEST(Schedule, StopAtEndsEverySegment) {
  const Schedule s = Schedule::parse("0 0.2 0 0", 5.0);
  EXPECT_TRUE(s.command_at(4.99).walk);
  EXPECT_EQ(s.segment_at(5.0), Schedule::kNone);
  EXPECT_FALSE(s.command_at(5.0).walk);
  EXPECT_FALSE(s.command_at(50.0).walk);
  EXPECT_TRUE(Schedule::parse("0 0.2 0 0", 0.0).command_at(1e6).walk);  // 0: never
}

TEST(Schedule, ErrorsNameTheParameterTheSegmentAndTheProblem) {
  EXPECT_EQ(parse_error("0 0.2 0 0; 1 0.2 0"),
            "parameter 'schedule': segment 2 (\"1 0.2 0\"): 3 values; expected 4: t vx vy wz "
            "(s, m/s, m/s, rad/s)");
  EXPECT_EQ(parse_error("0 0.2 fast 0"),
            "parameter 'schedule': segment 1 (\"0 0.2 fast 0\"): lateral velocity 'fast' is not a "
            "number");
  EXPECT_EQ(parse_error("0 0.2x 0 0"),
            "parameter 'schedule': segment 1 (\"0 0.2x 0 0\"): forward velocity '0.2x' is not a "
            "number");
  EXPECT_EQ(parse_error("0 0 0 0; 2 0.1 0 0; 2 0.2 0 0"),
            "parameter 'schedule': segment 3 (\"2 0.2 0 0\"): start time 2 s does not come after "
            "the previous segment's (2 s); start times must increase");
  EXPECT_EQ(parse_error("0 0 0 0; 1 0.1 0 0; 0.5 0 0 0"),
            "parameter 'schedule': segment 3 (\"0.5 0 0 0\"): start time 0.5 s does not come after "
            "the previous segment's (1 s); start times must increase");
  EXPECT_EQ(parse_error("0 nan 0 0"),
            "parameter 'schedule': segment 1 (\"0 nan 0 0\"): forward velocity is nan; expected a "
            "finite number");
  EXPECT_EQ(parse_error("0 0 0 inf"),
            "parameter 'schedule': segment 1 (\"0 0 0 inf\"): yaw rate is inf; expected a finite "
            "number");
  EXPECT_EQ(parse_error("-1 0 0 0"),
            "parameter 'schedule': segment 1 (\"-1 0 0 0\"): start time -1 s is negative");
  EXPECT_EQ(parse_error("0 0 0 0;; 1 0 0 0"),
            "parameter 'schedule': segment 2 (\"\"): 0 values; expected 4: t vx vy wz (s, m/s, "
            "m/s, rad/s)");
  EXPECT_EQ(parse_error("  "),
            "parameter 'schedule' is empty; expected segments \"t vx vy wz; t vx vy wz; ...\"");
  EXPECT_EQ(parse_error("0 0 0 0", -1.0),
            "parameter 'stop_at' must be a finite time >= 0 s (0: never)");
}

TEST(Schedule, ErrorsUseTheGivenParameterName) {
  try {
    Schedule::parse("0 0 0", 0.0, "script");
    FAIL() << "a 3-value segment was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("parameter 'script': segment 1", 0), 0u) << e.what();
  }
}
