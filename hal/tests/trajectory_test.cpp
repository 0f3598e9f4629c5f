// Trajectory validation (one test per rule) and cubic Hermite sampling.

#include "nuno/hal/trajectory.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace nuno::hal {
namespace {

using ::testing::HasSubstr;

class TrajectoryValidationTest : public ::testing::Test {
 protected:
  std::shared_ptr<const RobotModel> model_ = RobotModel::from_urdf_file(NUNO_URDF_PATH);
  std::vector<double> current_ = model_->initial_positions_rad();

  // A valid larm request moving LARM_JOINT0 and LARM_JOINT1 slowly.
  TrajectoryRequest larm_request() const {
    TrajectoryRequest r;
    r.joint_names = {"LARM_JOINT0", "LARM_JOINT1"};
    r.points.push_back({{0.2, -0.2}, {}, {}, {}, 1.0});
    r.points.push_back({{0.4, -0.4}, {}, {}, {}, 2.0});
    return r;
  }

  TrajectoryValidation validate(const TrajectoryRequest& r, const std::string& group = "larm",
                                const TrajectoryRules& rules = {}) const {
    return validate_trajectory(*model_, group, r, current_, rules);
  }

  std::string refusal(const TrajectoryRequest& r, const std::string& group = "larm",
                      const TrajectoryRules& rules = {}) const {
    const auto v = validate(r, group, rules);
    EXPECT_FALSE(v.ok()) << "accepted but should not be";
    EXPECT_FALSE(v.error.empty());
    return v.error;
  }
};

TEST_F(TrajectoryValidationTest, AcceptsAValidRequest) {
  const auto v = validate(larm_request());
  ASSERT_TRUE(v.ok()) << v.error;
  EXPECT_TRUE(v.error.empty());
  EXPECT_EQ(v.trajectory->group, "larm");
  EXPECT_EQ(v.trajectory->joint_indices, model_->group("larm")->joint_indices);
  EXPECT_EQ(v.trajectory->points.size(), 2u);
  EXPECT_DOUBLE_EQ(v.trajectory->duration_s(), 2.0);
}

TEST_F(TrajectoryValidationTest, RefusesUnknownGroup) {
  const std::string e = refusal(larm_request(), "leftarm");
  EXPECT_THAT(e, HasSubstr("unknown group 'leftarm'"));
  EXPECT_THAT(e, HasSubstr("torso, head, rarm, larm"));
}

TEST_F(TrajectoryValidationTest, RefusesEmptyJointNames) {
  auto r = larm_request();
  r.joint_names.clear();
  EXPECT_THAT(refusal(r), HasSubstr("joint_names is empty"));
}

TEST_F(TrajectoryValidationTest, RefusesUnknownJoint) {
  auto r = larm_request();
  r.joint_names[1] = "LARM_JOINT9";
  const std::string e = refusal(r);
  EXPECT_THAT(e, HasSubstr("joint_names[1] 'LARM_JOINT9'"));
  EXPECT_THAT(e, HasSubstr("LARM_JOINT0, LARM_JOINT1"));
}

TEST_F(TrajectoryValidationTest, RefusesJointOfAnotherGroup) {
  auto r = larm_request();
  r.joint_names[0] = "RARM_JOINT0";
  EXPECT_THAT(refusal(r), HasSubstr("belongs to group rarm, not larm"));
}

TEST_F(TrajectoryValidationTest, RefusesDuplicateJoint) {
  auto r = larm_request();
  r.joint_names[1] = "LARM_JOINT0";
  EXPECT_THAT(refusal(r), HasSubstr("'LARM_JOINT0' twice"));
}

TEST_F(TrajectoryValidationTest, RefusesEmptyTrajectory) {
  auto r = larm_request();
  r.points.clear();
  EXPECT_THAT(refusal(r), HasSubstr("no points"));
}

TEST_F(TrajectoryValidationTest, RefusesMismatchedArrayLengths) {
  auto r = larm_request();
  r.points[1].positions.push_back(0.0);
  EXPECT_THAT(refusal(r), HasSubstr("points[1].positions has 3 values but joint_names has 2"));
  r = larm_request();
  r.points[0].velocities = {0.1};
  EXPECT_THAT(refusal(r), HasSubstr("points[0].velocities has 1 values"));
  r = larm_request();
  r.points[0].accelerations = {0.1, 0.1, 0.1};
  EXPECT_THAT(refusal(r), HasSubstr("points[0].accelerations"));
  r = larm_request();
  r.points[1].effort = {1.0};
  EXPECT_THAT(refusal(r), HasSubstr("points[1].effort"));
}

TEST_F(TrajectoryValidationTest, RefusesNaNPosition) {
  auto r = larm_request();
  r.points[1].positions[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(refusal(r), HasSubstr("points[1].positions[0] (LARM_JOINT0) is NaN"));
}

TEST_F(TrajectoryValidationTest, RefusesInfiniteVelocity) {
  auto r = larm_request();
  r.points[0].velocities = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_THAT(refusal(r), HasSubstr("is inf"));
}

TEST_F(TrajectoryValidationTest, RefusesNaNTime) {
  auto r = larm_request();
  r.points[1].time_from_start_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(refusal(r), HasSubstr("points[1].time_from_start is NaN"));
}

TEST_F(TrajectoryValidationTest, RefusesPositionOutsideLimits) {
  auto r = larm_request();
  r.points[1].positions[1] = 1.2;  // LARM_JOINT1 upper limit is 1.0472
  const std::string e = refusal(r);
  EXPECT_THAT(e, HasSubstr("LARM_JOINT1 is outside its limits [-2.44346, 1.0472]"));
  EXPECT_THAT(e, HasSubstr("= 1.2 rad"));
}

TEST_F(TrajectoryValidationTest, RefusesFasterThanVelocityLimit) {
  auto r = larm_request();
  r.points[0].velocities = {3.5, 0.0};  // LARM_JOINT0 limit is 3.0019663
  EXPECT_THAT(refusal(r), HasSubstr("points[0].velocities[0] = 3.5 rad/s for LARM_JOINT0 is above its limit"));
}

TEST_F(TrajectoryValidationTest, RefusesImpliedVelocityFromCurrentPositionAboveLimit) {
  auto r = larm_request();
  r.points[0].positions[0] = 1.5;  // 1.49 rad in 0.1 s
  r.points[0].time_from_start_s = 0.1;
  const std::string e = refusal(r);
  EXPECT_THAT(e, HasSubstr("from the current position to points[0]"));
  EXPECT_THAT(e, HasSubstr("at least"));
}

TEST_F(TrajectoryValidationTest, RefusesImpliedVelocityBetweenPointsAboveLimit) {
  auto r = larm_request();
  r.points[1].positions[1] = -2.4;  // 2.2 rad in 0.5 s > 2.32 rad/s
  r.points[1].time_from_start_s = 1.5;
  EXPECT_THAT(refusal(r), HasSubstr("LARM_JOINT1 moves 2.2 rad from points[0] to points[1]"));
}

TEST_F(TrajectoryValidationTest, AcceptsVelocityWithinTolerance) {
  TrajectoryRequest r;
  r.joint_names = {"LARM_JOINT0"};
  const double limit = 3.0019663;
  // From rest to rest the cubic peaks at 1.5x the mean speed: this peak is 1.005x the limit.
  r.points.push_back({{current_[9] + limit * 1.005 * 0.1 / 1.5}, {}, {}, {}, 0.1});
  EXPECT_TRUE(validate(r).ok());
  TrajectoryRules strict;
  strict.velocity_tolerance = 1.0;
  EXPECT_FALSE(validate(r, "larm", strict).ok());
}

TEST_F(TrajectoryValidationTest, RefusesNonIncreasingTime) {
  auto r = larm_request();
  r.points[1].time_from_start_s = 1.0;
  EXPECT_THAT(refusal(r), HasSubstr("points[1].time_from_start is 1 s, not after points[0]"));
  r.points[1].time_from_start_s = 0.5;
  EXPECT_THAT(refusal(r), HasSubstr("must increase strictly"));
}

TEST_F(TrajectoryValidationTest, RefusesFirstPointAtTimeZero) {
  auto r = larm_request();
  r.points[0].time_from_start_s = 0.0;
  EXPECT_THAT(refusal(r), HasSubstr("points[0].time_from_start is 0 s"));
}

TEST_F(TrajectoryValidationTest, AcceptsAndDropsAFirstPointAtTimeZeroThatIsTheCurrentPosition) {
  auto r = larm_request();
  TrajectoryRequest::Point here;
  for (const auto& name : r.joint_names) here.positions.push_back(current_[*model_->joint_index(name)]);
  here.time_from_start_s = 0.0;
  r.points.insert(r.points.begin(), here);
  const auto v = validate(r);
  ASSERT_TRUE(v.ok()) << v.error;
  EXPECT_EQ(v.trajectory->points.size(), r.points.size() - 1);
}

TEST_F(TrajectoryValidationTest, RefusesACurveThatPeaksAboveTheVelocityLimitThoughItsMeanIsWithin) {
  // From rest to rest the cubic peaks at 1.5x the mean speed: a mean of 0.8x the limit is too fast.
  const std::size_t j = *model_->joint_index("LARM_JOINT0");
  const double limit = model_->joints()[j].limits.velocity_rad_s;
  TrajectoryRequest r;
  r.joint_names = {"LARM_JOINT0"};
  r.points.push_back({{current_[j] + 0.8 * limit * 0.5}, {}, {}, {}, 0.5});
  EXPECT_THAT(refusal(r), HasSubstr("peaks at 1.5x its mean speed"));
  r.points[0].positions[0] = current_[j] + 0.6 * limit * 0.5;  // peak 0.9x the limit
  EXPECT_TRUE(validate(r).ok()) << validate(r).error;
}

TEST_F(TrajectoryValidationTest, RefusesGivenVelocitiesThatOvershootAPositionLimit) {
  // LARM_JOINT2's upper limit is 0: arriving there fast, the curve overshoots it.
  TrajectoryRequest r;
  r.joint_names = {"LARM_JOINT2"};
  r.points.push_back({{-0.5}, {3.0}, {}, {}, 2.0});
  r.points.push_back({{-0.01}, {0.0}, {}, {}, 3.0});
  EXPECT_THAT(refusal(r), HasSubstr("overshoot"));
}

TEST_F(TrajectoryValidationTest, RefusesMorePointsThanTheLimit) {
  TrajectoryRules rules;
  rules.max_points = 1;
  EXPECT_THAT(refusal(larm_request(), "larm", rules), HasSubstr("2 points, more than the limit of 1"));
}

TEST_F(TrajectoryValidationTest, RefusesLongerThanMaxDuration) {
  auto r = larm_request();
  r.points[1].time_from_start_s = 700;
  EXPECT_THAT(refusal(r), HasSubstr("lasts 700 s, longer than the limit of 600 s"));
}

TEST_F(TrajectoryValidationTest, HoldsUnnamedJointsAtCurrentPosition) {
  const auto v = validate(larm_request());
  ASSERT_TRUE(v.ok()) << v.error;
  for (const auto& p : v.trajectory->points) {
    ASSERT_EQ(p.position_rad.size(), 6u);
    for (std::size_t k = 2; k < 6; ++k) {
      EXPECT_EQ(p.position_rad[k], current_[9 + k]);
      EXPECT_EQ(p.velocity_rad_s[k], 0.0);
    }
  }
  EXPECT_EQ(v.trajectory->start_position_rad[2], current_[11]);
}

TEST_F(TrajectoryValidationTest, ReordersColumnsIntoGroupOrder) {
  TrajectoryRequest r;
  r.joint_names = {"LARM_JOINT1", "LARM_JOINT0"};
  r.points.push_back({{-0.3, 0.3}, {}, {}, {}, 1.0});
  const auto v = validate(r);
  ASSERT_TRUE(v.ok()) << v.error;
  EXPECT_EQ(v.trajectory->points[0].position_rad[0], 0.3);
  EXPECT_EQ(v.trajectory->points[0].position_rad[1], -0.3);
}

TEST_F(TrajectoryValidationTest, FillsVelocitiesThatStopAtTurnsAndAtTheEnd) {
  TrajectoryRequest r;
  r.joint_names = {"HEAD_JOINT0", "HEAD_JOINT1"};
  // HEAD_JOINT0: up, up, down (turn at point 1), HEAD_JOINT1: up steeply then slowly
  r.points.push_back({{0.2, 0.5}, {}, {}, {}, 1.0});
  r.points.push_back({{0.4, 0.55}, {}, {}, {}, 2.0});
  r.points.push_back({{0.1, 0.6}, {}, {}, {}, 3.0});
  const auto v = validate(r, "head");
  ASSERT_TRUE(v.ok()) << v.error;
  const auto& p = v.trajectory->points;
  EXPECT_NEAR(p[0].velocity_rad_s[0], 0.2, 1e-12);   // mean of 0.2 and 0.2 rad/s
  EXPECT_EQ(p[1].velocity_rad_s[0], 0.0);            // turns at point 1
  EXPECT_NEAR(p[0].velocity_rad_s[1], 0.15, 1e-12);  // min(mean 0.275, 3 * 0.05)
  EXPECT_EQ(p[2].velocity_rad_s[0], 0.0);            // ends at rest
  EXPECT_EQ(p[2].velocity_rad_s[1], 0.0);
}

TEST_F(TrajectoryValidationTest, KeepsGivenVelocities) {
  auto r = larm_request();
  r.points[0].velocities = {0.1, -0.05};
  const auto v = validate(r);
  ASSERT_TRUE(v.ok()) << v.error;
  EXPECT_EQ(v.trajectory->points[0].velocity_rad_s[0], 0.1);
  EXPECT_EQ(v.trajectory->points[0].velocity_rad_s[1], -0.05);
}

TEST_F(TrajectoryValidationTest, InterpolationHitsTheWaypoints) {
  TrajectoryRequest r;
  r.joint_names = {"LARM_JOINT0", "LARM_JOINT1", "LARM_JOINT4"};
  r.points.push_back({{0.3, -0.2, 0.4}, {}, {}, {}, 0.7});
  r.points.push_back({{0.5, -0.6, 0.2}, {}, {}, {}, 1.5});
  r.points.push_back({{0.1, -0.7, 0.2}, {}, {}, {}, 2.5});
  const auto v = validate(r);
  ASSERT_TRUE(v.ok()) << v.error;
  const Trajectory& t = *v.trajectory;
  std::vector<double> q(6), qd(6);
  t.sample(0.0, q, qd);
  EXPECT_EQ(q, t.start_position_rad);
  for (double x : qd) EXPECT_EQ(x, 0.0);
  for (const auto& p : t.points) {
    t.sample(p.time_from_start_s, q, qd);
    for (std::size_t k = 0; k < 6; ++k) {
      EXPECT_NEAR(q[k], p.position_rad[k], 1e-12);
      EXPECT_NEAR(qd[k], p.velocity_rad_s[k], 1e-9);
    }
  }
  t.sample(100.0, q, qd);  // clamped to the end
  EXPECT_NEAR(q[0], 0.1, 1e-12);
  t.sample(-1.0, q, qd);  // clamped to the start
  EXPECT_EQ(q, t.start_position_rad);
}

TEST_F(TrajectoryValidationTest, InterpolationNeverOvershootsAndVelocityIsTheDerivative) {
  TrajectoryRequest r;
  r.joint_names = {"LARM_JOINT0"};
  // a long fast segment then a short slow one: naive averaging would overshoot
  r.points.push_back({{1.0}, {}, {}, {}, 1.0});
  r.points.push_back({{1.02}, {}, {}, {}, 2.0});
  r.points.push_back({{0.5}, {}, {}, {}, 3.0});
  const auto v = validate(r);
  ASSERT_TRUE(v.ok()) << v.error;
  std::vector<double> q(6), qd(6), q2(6), qd2(6);
  double previous = v.trajectory->start_position_rad[0];
  for (double t = 0.0; t <= 2.0; t += 0.01) {
    v.trajectory->sample(t, q, qd);
    EXPECT_GE(q[0], previous - 1e-12) << "at t = " << t;  // monotone while rising
    EXPECT_LE(q[0], 1.02 + 1e-12);
    previous = q[0];
    const double h = 1e-6;
    v.trajectory->sample(t + h, q2, qd2);
    if (t + h < 2.0 && std::fmod(t, 1.0) > 1e-3) {
      EXPECT_NEAR((q2[0] - q[0]) / h, qd[0], 1e-4) << "at t = " << t;
    }
  }
}

TEST(TrajectorySample, RefusesWrongBufferSize) {
  Trajectory t;
  t.start_position_rad = {0.0, 0.0};
  std::vector<double> q(1), qd(1);
  EXPECT_THROW(t.sample(0.5, q, qd), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::hal
