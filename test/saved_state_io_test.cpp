// The bytes a component hands its replacement at a swap (saved_state_io.hpp).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "foothold/saved_state_io.hpp"

namespace {

struct Pose {   // a struct of values, copied as bytes
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw = 0.0;
};

}  // namespace

TEST(SavedStateIo, RoundTripsValuesMatricesAndVectors) {
  foothold::SavedState bytes;
  const Pose pose{Eigen::Vector3d(1, 2, 3), 0.5};
  Eigen::VectorXd x(3);
  x << 4, 5, 6;
  const std::vector<char> flags = {1, 0, 1};
  foothold::StateWriter out(bytes, "thing", 2);
  out.value(pose);
  out.matrix(x);
  out.vector(flags);

  foothold::StateReader in(bytes, "thing", 2);
  ASSERT_TRUE(in.valid());
  Pose p;
  Eigen::VectorXd y(3);
  std::vector<char> f(3);
  in.value(p);
  in.matrix(y);
  in.vector(f);
  EXPECT_TRUE(in.at_end());
  EXPECT_EQ(p.position, pose.position);
  EXPECT_EQ(p.yaw, 0.5);
  EXPECT_EQ(y, x);
  EXPECT_EQ(f, flags);
}

TEST(SavedStateIo, AnotherTagOrVersionIsNotMine) {
  foothold::SavedState bytes;
  foothold::StateWriter(bytes, "thing", 2).value(1.0);
  EXPECT_FALSE(foothold::StateReader(bytes, "other", 2).valid());
  EXPECT_FALSE(foothold::StateReader(bytes, "thing", 3).valid());
  EXPECT_FALSE(foothold::StateReader(foothold::SavedState{}, "thing", 2).valid());
  EXPECT_FALSE(foothold::StateReader(foothold::SavedState(5, 0xff), "thing", 2).valid());
}

TEST(SavedStateIo, ShortStatesAndOtherSizesThrowNamingTheTag) {
  foothold::SavedState bytes;
  Eigen::VectorXd x = Eigen::VectorXd::Ones(4);
  foothold::StateWriter(bytes, "thing", 1).matrix(x);
  {
    foothold::StateReader in(bytes, "thing", 1);
    Eigen::VectorXd wrong(3);
    try {
      in.matrix(wrong);
      FAIL() << "accepted a 4-vector into a 3-vector";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find("saved state 'thing'"), std::string::npos) << error.what();
    }
  }
  {
    foothold::StateReader in(bytes, "thing", 1);
    Eigen::VectorXd any;
    in.matrix(any, true);
    EXPECT_EQ(any, x);
  }
  bytes.resize(bytes.size() - 1);   // cut
  foothold::StateReader in(bytes, "thing", 1);
  Eigen::VectorXd y(4);
  EXPECT_THROW(in.matrix(y), std::runtime_error);
  foothold::StateReader again(bytes, "thing", 1);
  Eigen::VectorXd z;
  EXPECT_THROW(again.matrix(z, true), std::runtime_error);
}
