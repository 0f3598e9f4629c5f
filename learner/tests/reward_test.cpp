#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/reward.hpp"

namespace nuno::learner {
namespace {

double literal_reward_term(double logit) { return -std::log(1.0 - 1.0 / (1.0 + std::exp(-logit))); }

TEST(Reward, LabelsAreOneForDemonstrationAndGoalAndZeroForGenerated) {
  EXPECT_EQ(kDemonstrationLabel, 1.0f);
  EXPECT_EQ(kGoalLabel, 1.0f);
  EXPECT_EQ(kGeneratedLabel, 0.0f);
}

TEST(Reward, SoftplusEqualsMinusLogOneMinusSigmoidWhereTheLiteralFormIsAccurate) {
  for (double x = -20.0; x <= 15.0; x += 0.25) EXPECT_NEAR(softplus(x), literal_reward_term(x), 1e-9 * (1 + std::fabs(x))) << x;
}

TEST(Reward, SoftplusStaysFiniteAndExactAtLargeLogits) {
  EXPECT_TRUE(std::isinf(literal_reward_term(40.0)));  // what the stable form avoids
  EXPECT_DOUBLE_EQ(softplus(1e4), 1e4);
  EXPECT_DOUBLE_EQ(softplus(800.0), 800.0);
  EXPECT_NEAR(softplus(-800.0), 0.0, 1e-300);
  EXPECT_GE(softplus(-800.0), 0.0);
  EXPECT_NEAR(softplus(-40.0), std::exp(-40.0), 1e-30);  // log1p(e^x) ~ e^x, kept to full relative precision
}

TEST(Reward, IsNonNegativeAndGrowsAsTheNextStateLooksLikeADemonstrationOrAGoal) {
  double previous = -1.0;
  for (double x = -30.0; x <= 30.0; x += 1.0) {
    const double r = ga_gail_reward(x, -5.0);
    EXPECT_GE(r, 0.0);
    EXPECT_GT(r, previous);  // D_D(s') up (label 1 = demonstration) => reward up
    previous = r;
  }
  EXPECT_GT(ga_gail_reward(-5.0, 3.0), ga_gail_reward(-5.0, -3.0));  // the same for D_G
  EXPECT_DOUBLE_EQ(ga_gail_reward(0.0, 0.0), 2.0 * std::log(2.0));  // D = 1/2 for both
}

TEST(Reward, TensorRewardsFromLogitsMatchTheScalarFormIncludingExtremes) {
  const std::vector<float> d = {-1e4f, -80.f, -20.f, -1.f, 0.f, 1.f, 19.f, 21.f, 80.f, 1e4f};
  const std::vector<float> g = {3.f, -1e4f, 1e4f, 0.5f, -0.5f, 0.f, -30.f, 30.f, -2.f, 2.f};
  std::vector<float> r(d.size()), r_d(d.size());
  rewards_from_logits(d, g, r);
  rewards_from_logits(d, {}, r_d);  // GAIL: D_D only
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_TRUE(std::isfinite(r[i])) << i;
    EXPECT_NEAR(r[i], ga_gail_reward(d[i], g[i]), 1e-6 * (1.0 + std::fabs(ga_gail_reward(d[i], g[i])))) << i;
    EXPECT_NEAR(r_d[i], softplus(d[i]), 1e-6 * (1.0 + softplus(d[i]))) << i;
  }
}

}  // namespace
}  // namespace nuno::learner
