#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <unistd.h>
#include <vector>

#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/reward.hpp"
#include "nuno/learner/runtime.hpp"
#include "test_images.hpp"

namespace nuno::learner {
namespace {

using testing::Colour;
using testing::coloured_squares;
using testing::refs;

constexpr std::size_t kBatch = 32;

class DiscriminatorsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { set_compute_threads(1, 1); }

  std::filesystem::path temp_path(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("nuno_learner_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir / name;
  }
  void TearDown() override {
    std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("nuno_learner_test_" + std::to_string(::getpid())));
  }

  // Demonstrations are red squares, goals blue squares, the generator's states green squares.
  std::vector<Observation> red = coloured_squares(Colour::kRed, 256, 1);
  std::vector<Observation> green = coloured_squares(Colour::kGreen, 256, 2);
  std::vector<Observation> blue = coloured_squares(Colour::kBlue, 256, 3);
};

double share_positive(const std::vector<float>& logits, bool positive) {
  double n = 0;
  for (float x : logits) n += positive ? x > 0 : x < 0;
  return n / static_cast<double>(logits.size());
}

TEST_F(DiscriminatorsTest, LearnToSeparateDemonstrationAndGoalImagesFromGeneratedOnesWithLabelOneForDemonstrations) {
  // The paper's optimiser (lr 0.00025, eps 0.01 inside the root) is deliberately slow: the
  // losses leave 2 log 2 after ~100 steps. Minibatches of 8 per set keep this test short.
  constexpr std::size_t kSmallBatch = 8;
  Discriminators d({.random_seed = 5});
  int steps = 0, good_in_a_row = 0;
  for (; steps < 400 && good_in_a_row < 10; ++steps) {
    const std::size_t first = static_cast<std::size_t>(steps) * kSmallBatch;
    const auto s = d.update(refs(green, first, kSmallBatch), refs(red, first, kSmallBatch), refs(blue, first, kSmallBatch));
    good_in_a_row = s.demonstration_loss < 0.1 && s.goal_loss < 0.1 ? good_in_a_row + 1 : 0;
  }
  std::cout << "[ info ] steps until both losses stayed below 0.1 for 10 steps: " << steps << "\n";
  EXPECT_LT(steps, 400);

  // Held-out images from other seeds.
  const auto red_test = coloured_squares(Colour::kRed, 128, 101);
  const auto green_test = coloured_squares(Colour::kGreen, 128, 102);
  const auto blue_test = coloured_squares(Colour::kBlue, 128, 103);
  std::vector<float> dd_red(128), dd_green(128), dg_blue(128), dg_green(128), r_red(128), r_green(128);
  d.logits(refs(red_test, 0, 128), dd_red, {});
  d.logits(refs(green_test, 0, 128), dd_green, dg_green);
  d.logits(refs(blue_test, 0, 128), {}, dg_blue);
  EXPECT_GT(share_positive(dd_red, true), 0.95);    // D_D(demonstration) > 1/2
  EXPECT_GT(share_positive(dd_green, false), 0.95);  // D_D(generated) < 1/2
  EXPECT_GT(share_positive(dg_blue, true), 0.95);    // D_G(goal) > 1/2
  EXPECT_GT(share_positive(dg_green, false), 0.95);  // D_G(generated) < 1/2

  // The reward prefers demonstration-like next states to generated-like ones (Eq. 19).
  d.rewards(refs(red_test, 0, 128), r_red);
  d.rewards(refs(green_test, 0, 128), r_green);
  double mean_red = 0, mean_green = 0;
  for (int i = 0; i < 128; ++i) {
    mean_red += r_red[i] / 128.0;
    mean_green += r_green[i] / 128.0;
    EXPECT_GE(r_green[i], 0.0f);
  }
  EXPECT_GT(mean_red, mean_green + 1.0);
}

TEST_F(DiscriminatorsTest, RewardIsTheSumOfSoftplusOfBothLogits) {
  Discriminators d({.random_seed = 2});
  d.update(refs(green, 0, kBatch), refs(red, 0, kBatch), refs(blue, 0, kBatch));
  const auto states = refs(red, 40, 16);
  std::vector<float> x_d(16), x_g(16), r(16);
  d.logits(states, x_d, x_g);
  d.rewards(states, r);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(r[i], ga_gail_reward(x_d[i], x_g[i]), 1e-5) << i;
}

TEST_F(DiscriminatorsTest, GailWithoutGoalDiscriminatorIgnoresGoalsAndRefusesGoalLogits) {
  Discriminators d({.goal = false, .random_seed = 3});
  const auto s = d.update(refs(green, 0, kBatch), refs(red, 0, kBatch), {});
  EXPECT_GT(s.demonstration_loss, 0.0);
  EXPECT_EQ(s.goal_loss, 0.0);
  std::vector<float> x(4), r(4);
  EXPECT_THROW(d.logits(refs(red, 0, 4), {}, x), std::logic_error);
  d.logits(refs(red, 0, 4), x, {});
  d.rewards(refs(red, 0, 4), r);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r[i], softplus(x[i]), 1e-5);
}

TEST_F(DiscriminatorsTest, RefuseEmptyMinibatches) {
  Discriminators d({.random_seed = 4});
  EXPECT_THROW(d.update({}, refs(red, 0, 4), refs(blue, 0, 4)), std::invalid_argument);
  EXPECT_THROW(d.update(refs(green, 0, 4), {}, refs(blue, 0, 4)), std::invalid_argument);
  EXPECT_THROW(d.update(refs(green, 0, 4), refs(red, 0, 4), {}), std::invalid_argument);
  EXPECT_THROW(Discriminators({.demonstration = false, .goal = false}), std::invalid_argument);
}

TEST_F(DiscriminatorsTest, CheckpointRestoresOutputsAndOptimiserState) {
  Discriminators a({.random_seed = 6});
  for (std::size_t i = 0; i < 3; ++i) a.update(refs(green, i * 8, 8), refs(red, i * 8, 8), refs(blue, i * 8, 8));
  const auto path = temp_path("discriminators.pt");
  a.save(path);

  Discriminators b({.random_seed = 99});
  b.load(path);
  const auto probe = refs(blue, 100, 8);
  std::vector<float> a_d(8), a_g(8), b_d(8), b_g(8);
  a.logits(probe, a_d, a_g);
  b.logits(probe, b_d, b_g);
  EXPECT_EQ(a_d, b_d);
  EXPECT_EQ(a_g, b_g);

  // The same next step from both: the optimiser's running means and momentum came along.
  a.update(refs(green, 50, 8), refs(red, 50, 8), refs(blue, 50, 8));
  b.update(refs(green, 50, 8), refs(red, 50, 8), refs(blue, 50, 8));
  a.logits(probe, a_d, a_g);
  b.logits(probe, b_d, b_g);
  EXPECT_EQ(a_d, b_d);
  EXPECT_EQ(a_g, b_g);
}

TEST_F(DiscriminatorsTest, LoadNamesTheFileWhenItIsMissingBrokenOrOfOtherSettings) {
  Discriminators ga_gail({.random_seed = 1});
  const auto path = temp_path("ga_gail.pt");
  ga_gail.save(path);
  Discriminators gail({.goal = false});
  try {
    gail.load(path);
    FAIL() << "loaded a GA-GAIL checkpoint into GAIL discriminators";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("D_D+D_G"), std::string::npos) << e.what();
  }
  const auto missing = temp_path("missing.pt");
  try {
    ga_gail.load(missing);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  const auto junk = temp_path("junk.pt");
  std::ofstream(junk) << "not a checkpoint";
  try {
    ga_gail.load(junk);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(junk.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nuno::learner
