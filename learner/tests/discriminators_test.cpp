#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <unistd.h>
#include <vector>

#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/reward.hpp"
#include "nuno/learner/runtime.hpp"
#include "error_message.hpp"
#include "test_images.hpp"

namespace nuno::learner {
namespace {

using testing::Colour;
using testing::coloured_squares;
using testing::message_of;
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

// The what() of the std::invalid_argument `f` throws; empty when it throws none (any other
// exception escapes and fails the test).
std::string invalid_argument_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

double mean(const std::vector<float>& values) {
  double sum = 0;
  for (float v : values) sum += v;
  return sum / static_cast<double>(values.size());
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

// GA-GAIL w/ D_D(s,a) and D_G(s) (demonstration_action_count > 0).

TEST_F(DiscriminatorsTest, ActionAwareDemonstrationDiscriminatorSeparatesPairsThatShareStatesAndDifferOnlyInAction) {
  // Demonstration and generated pairs hold the same red images, with action 0 and 1: no
  // D_D(s) can tell them apart (its loss stays at 2 log 2), D_D(s,a) must.
  constexpr std::size_t kSmallBatch = 8;
  constexpr int kActions = 3;
  Discriminators d({.demonstration_action_count = kActions, .random_seed = 7});
  const std::vector<int> zeros(kSmallBatch, 0), ones(kSmallBatch, 1);
  int steps = 0, good_in_a_row = 0;
  for (; steps < 400 && good_in_a_row < 10; ++steps) {
    const std::size_t first = static_cast<std::size_t>(steps) * kSmallBatch;
    const auto states = refs(red, first, kSmallBatch);
    const auto next = refs(green, first, kSmallBatch);
    const auto goals = refs(blue, first, kSmallBatch);
    const auto s = d.update({.generated_states = states,
                             .generated_actions = ones,
                             .generated_next_states = next,
                             .demonstration_states = states,
                             .demonstration_actions = zeros,
                             .goal_states = goals});
    good_in_a_row = s.demonstration_loss < 0.1 && s.goal_loss < 0.1 ? good_in_a_row + 1 : 0;
  }
  std::cout << "[ info ] D_D(s,a): steps until both losses stayed below 0.1 for 10 steps: " << steps << "\n";
  EXPECT_LT(steps, 400);

  // Held-out images: the same states score high with the demonstrator's action, low with the generator's.
  constexpr int kTest = 128;
  const auto red_test = coloured_squares(Colour::kRed, kTest, 101);
  const auto green_test = coloured_squares(Colour::kGreen, kTest, 102);
  const auto blue_test = coloured_squares(Colour::kBlue, kTest, 103);
  const std::vector<int> test_zeros(kTest, 0), test_ones(kTest, 1);
  std::vector<float> dd_demo(kTest), dd_gen(kTest), dg_blue(kTest), dg_green(kTest);
  d.logits(refs(red_test, 0, kTest), test_zeros, dd_demo, {});
  d.logits(refs(red_test, 0, kTest), test_ones, dd_gen, {});
  d.logits(refs(blue_test, 0, kTest), {}, dg_blue);  // D_G needs no actions
  d.logits(refs(green_test, 0, kTest), {}, dg_green);
  EXPECT_GT(share_positive(dd_demo, true), 0.95);   // D_D(s, 0) > 1/2
  EXPECT_GT(share_positive(dd_gen, false), 0.95);   // D_D(s, 1) < 1/2
  EXPECT_GT(share_positive(dg_blue, true), 0.95);   // D_G(goal) > 1/2
  EXPECT_GT(share_positive(dg_green, false), 0.95);  // D_G(generated) < 1/2

  // The reward of (s, a, s') prefers the demonstrator's action in the same s and s'.
  std::vector<float> r_demo(kTest), r_gen(kTest);
  d.rewards(refs(red_test, 0, kTest), test_zeros, refs(green_test, 0, kTest), r_demo);
  d.rewards(refs(red_test, 0, kTest), test_ones, refs(green_test, 0, kTest), r_gen);
  EXPECT_GT(mean(r_demo), mean(r_gen) + 1.0);
}

TEST_F(DiscriminatorsTest, ActionAwareRewardIsSoftplusOfThePairLogitPlusSoftplusOfTheNextStateGoalLogit) {
  Discriminators d({.demonstration_action_count = 4, .random_seed = 8});
  const std::vector<int> batch_actions = {0, 1, 2, 3, 3, 2, 1, 0};
  d.update({.generated_states = refs(red, 0, 8),
            .generated_actions = batch_actions,
            .generated_next_states = refs(green, 0, 8),
            .demonstration_states = refs(red, 8, 8),
            .demonstration_actions = batch_actions,
            .goal_states = refs(blue, 0, 8)});
  const auto states = refs(red, 40, 8), next = refs(green, 40, 8);
  const std::vector<int> actions = {3, 0, 2, 1, 1, 2, 0, 3};
  std::vector<float> x_d(8), x_g(8), r(8), x_d_other(8);
  d.logits(states, actions, x_d, {});  // x_D(s, a)
  d.logits(next, {}, x_g);             // x_G(s')
  d.rewards(states, actions, next, r);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(r[i], ga_gail_reward(x_d[i], x_g[i]), 1e-5) << i;
  // Each action has its own logit.
  const std::vector<int> other = {0, 1, 3, 2, 0, 1, 3, 2};
  d.logits(states, other, x_d_other, {});
  EXPECT_NE(x_d, x_d_other);
}

TEST_F(DiscriminatorsTest, StateOnlyDemonstrationDiscriminatorIgnoresActionsGivenToTheNewCalls) {
  // D_D(s) through the DiscriminatorBatch / (s, a, s') calls gives what the old calls give.
  Discriminators old_calls({.random_seed = 9}), new_calls({.random_seed = 9});
  const std::vector<int> actions(8, 5);  // out of range for any D_D(s,a): must not be read
  old_calls.update(refs(green, 0, 8), refs(red, 0, 8), refs(blue, 0, 8));
  new_calls.update({.generated_states = refs(red, 100, 8),
                    .generated_actions = actions,
                    .generated_next_states = refs(green, 0, 8),
                    .demonstration_states = refs(red, 0, 8),
                    .demonstration_actions = actions,
                    .goal_states = refs(blue, 0, 8)});
  std::vector<float> old_r(8), new_r(8), old_d(8), new_d(8);
  old_calls.rewards(refs(green, 20, 8), old_r);
  new_calls.rewards(refs(red, 20, 8), actions, refs(green, 20, 8), new_r);
  EXPECT_EQ(old_r, new_r);
  old_calls.logits(refs(red, 20, 8), old_d, {});
  new_calls.logits(refs(red, 20, 8), actions, new_d, {});
  EXPECT_EQ(old_d, new_d);
}

TEST_F(DiscriminatorsTest, ActionAwareDemonstrationDiscriminatorRefusesMissingShortOrOutOfRangeActions) {
  Discriminators d({.demonstration_action_count = 3, .random_seed = 10});
  const auto states = refs(red, 0, 4), next = refs(green, 0, 4), goals = refs(blue, 0, 4);
  const std::vector<int> good = {0, 1, 2, 0}, short_actions = {0, 1, 2};
  const std::vector<int> too_big = {0, 3, 1, 1}, negative = {-1, 0, 0, 0};
  auto batch = [&](std::span<const int> generated_actions, std::span<const int> demonstration_actions) {
    return DiscriminatorBatch{.generated_states = states,
                              .generated_actions = generated_actions,
                              .generated_next_states = next,
                              .demonstration_states = states,
                              .demonstration_actions = demonstration_actions,
                              .goal_states = goals};
  };
  std::string e = invalid_argument_of([&] { d.update(batch(short_actions, good)); });
  EXPECT_TRUE(contains(e, "generated_actions has 3 actions for 4 generated_states")) << e;
  e = invalid_argument_of([&] { d.update(batch(good, {})); });
  EXPECT_TRUE(contains(e, "demonstration_actions has 0 actions for 4 demonstration_states")) << e;
  e = invalid_argument_of([&] { d.update(batch(good, too_big)); });
  EXPECT_TRUE(contains(e, "demonstration_actions[1] = 3 is outside [0, 3)")) << e;
  e = invalid_argument_of([&] { d.update(batch(negative, good)); });
  EXPECT_TRUE(contains(e, "generated_actions[0] = -1 is outside [0, 3)")) << e;
  e = invalid_argument_of([&] {
    d.update({.generated_next_states = next, .demonstration_states = states, .demonstration_actions = good,
              .goal_states = goals});
  });
  EXPECT_TRUE(contains(e, "generated_states is empty")) << e;
  e = invalid_argument_of([&] { d.update(next, states, goals); });  // the D_D(s) call
  EXPECT_TRUE(contains(e, "needs the generated and demonstration actions")) << e;

  std::vector<float> x(4), r(4);
  e = invalid_argument_of([&] { d.logits(states, x, {}); });
  EXPECT_TRUE(contains(e, "actions has 0 actions for 4 states")) << e;
  e = invalid_argument_of([&] { d.logits(states, too_big, x, {}); });
  EXPECT_TRUE(contains(e, "actions[1] = 3 is outside [0, 3)")) << e;
  EXPECT_EQ(invalid_argument_of([&] { d.logits(goals, {}, x); }), "");  // D_G alone needs no actions
  e = invalid_argument_of([&] { d.rewards(next, r); });
  EXPECT_TRUE(contains(e, "scores the pair (s, a)")) << e;
  e = invalid_argument_of([&] { d.rewards(refs(red, 0, 3), short_actions, next, r); });
  EXPECT_TRUE(contains(e, "3 states for 4 next states")) << e;
  e = invalid_argument_of([&] { d.rewards(states, short_actions, next, r); });
  EXPECT_TRUE(contains(e, "actions has 3 actions for 4 states")) << e;

  e = invalid_argument_of([] { Discriminators({.demonstration_action_count = -1}); });
  EXPECT_TRUE(contains(e, "demonstration_action_count is -1")) << e;
  e = invalid_argument_of([] { Discriminators({.demonstration = false, .demonstration_action_count = 3}); });
  EXPECT_TRUE(contains(e, "demonstration_action_count is 3 but demonstration is false")) << e;
}

TEST_F(DiscriminatorsTest, ActionAwareCheckpointRestoresOutputsAndRefusesAnotherActionCount) {
  Discriminators a({.demonstration_action_count = 3, .random_seed = 11});
  const std::vector<int> actions = {0, 1, 2, 0, 1, 2, 0, 1};
  auto step = [&](Discriminators& d, std::size_t first) {
    d.update({.generated_states = refs(red, first, 8),
              .generated_actions = actions,
              .generated_next_states = refs(green, first, 8),
              .demonstration_states = refs(red, first + 8, 8),
              .demonstration_actions = actions,
              .goal_states = refs(blue, first, 8)});
  };
  for (std::size_t i = 0; i < 3; ++i) step(a, i * 16);
  const auto path = temp_path("dsa.pt");
  a.save(path);

  Discriminators b({.demonstration_action_count = 3, .random_seed = 99});
  b.load(path);
  const auto probe = refs(red, 200, 8);
  std::vector<float> a_d(8), a_g(8), b_d(8), b_g(8);
  a.logits(probe, actions, a_d, a_g);
  b.logits(probe, actions, b_d, b_g);
  EXPECT_EQ(a_d, b_d);
  EXPECT_EQ(a_g, b_g);
  step(a, 100);  // the optimiser state came along too
  step(b, 100);
  a.logits(probe, actions, a_d, a_g);
  b.logits(probe, actions, b_d, b_g);
  EXPECT_EQ(a_d, b_d);
  EXPECT_EQ(a_g, b_g);

  Discriminators state_only({.random_seed = 1}), four_actions({.demonstration_action_count = 4, .random_seed = 1});
  for (Discriminators* other : {&state_only, &four_actions}) {
    try {
      other->load(path);
      FAIL() << "loaded a D_D(s,a) checkpoint of 3 actions with demonstration_action_count "
             << other->settings().demonstration_action_count;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_TRUE(contains(what, path.string())) << what;
      EXPECT_TRUE(contains(what, "checkpoint's D_D is D_D(s,a) over 3 actions")) << what;
      EXPECT_TRUE(contains(what, "demonstration_action_count = 3")) << what;
    }
  }
  const auto state_only_path = temp_path("dd_s.pt");
  state_only.save(state_only_path);
  const std::string e = message_of([&] { b.load(state_only_path); });
  EXPECT_TRUE(contains(e, "checkpoint's D_D is D_D(s) but these discriminators' is D_D(s,a) over 3 actions")) << e;
}

// `image` moved by (dx, dy) pixels, the border repeated (as DiscriminatorSettings::input_shift_px shifts).
Observation moved(const Observation& image, int dx, int dy) {
  Observation out;
  for (int row = 0; row < kObservationHeight_px; ++row) {
    for (int col = 0; col < kObservationWidth_px; ++col) {
      const int from_row = std::clamp(row - dy, 0, kObservationHeight_px - 1);
      const int from_col = std::clamp(col - dx, 0, kObservationWidth_px - 1);
      for (int c = 0; c < kObservationChannels; ++c) {
        out[(static_cast<std::size_t>(row) * kObservationWidth_px + col) * kObservationChannels + c] =
            image[(static_cast<std::size_t>(from_row) * kObservationWidth_px + from_col) * kObservationChannels + c];
      }
    }
  }
  return out;
}

TEST_F(DiscriminatorsTest, InputShiftsKeepAGoalDiscriminatorFromTellingGoalFramesFromCopiesTwoPixelsOff) {
  // What the shifts are for: a few goal frames, and generated states that are those frames
  // 2 px off. D_G learns to tell them apart by pixel positions alone unless its inputs are
  // shifted by more than that (then the two sets overlap and it stays near chance).
  const std::vector<Observation> goals(blue.begin(), blue.begin() + 8);
  std::vector<Observation> copies;
  for (const auto& g : goals) copies.push_back(moved(g, 2, 2));
  const auto accuracy_after_training = [&](int shift_px) {
    Discriminators d({.demonstration = false,
                      .goal = true,
                      .optimiser = {.learning_rate = 0.001},
                      .random_seed = 12,
                      .input_shift_px = shift_px});
    for (int step = 0; step < 300; ++step) d.update(refs(copies, step, 8), {}, refs(goals, step + 3, 8));
    std::vector<float> on_goals(8), on_copies(8);
    d.logits(refs(goals, 0, 8), {}, on_goals);
    d.logits(refs(copies, 0, 8), {}, on_copies);
    return (share_positive(on_goals, true) + share_positive(on_copies, false)) / 2;
  };
  const double unshifted = accuracy_after_training(0), shifted = accuracy_after_training(4);
  std::cout << "[ info ] D_G accuracy, goal frames against copies 2 px off: " << unshifted << " unshifted, "
            << shifted << " with shifts of up to 4 px\n";
  EXPECT_GE(unshifted, 0.9);
  EXPECT_LE(shifted, 0.75);
}

TEST_F(DiscriminatorsTest, InputShiftsFollowTheSeedAndACheckpointCarriesThemOn) {
  const auto trained = [&](int shift_px, int updates) {
    auto d = std::make_unique<Discriminators>(DiscriminatorSettings{.random_seed = 7, .input_shift_px = shift_px});
    for (int i = 0; i < updates; ++i) d->update(refs(green, i * 8, 8), refs(red, i * 8, 8), refs(blue, i * 8, 8));
    return d;
  };
  const auto probe = refs(blue, 100, 8);
  const auto logits_of = [&](const Discriminators& d) {
    std::vector<float> x(8), x_g(8);
    d.logits(probe, x, x_g);
    x.insert(x.end(), x_g.begin(), x_g.end());
    return x;
  };
  EXPECT_EQ(logits_of(*trained(4, 4)), logits_of(*trained(4, 4)));  // seeded
  EXPECT_NE(logits_of(*trained(4, 4)), logits_of(*trained(0, 4)));  // shifted
  // Resumed after 3 updates (as a trainer resumes: the run's seed, the checkpoint), the 4th
  // update shifts as in the unbroken run.
  const auto path = temp_path("shifted.pt");
  trained(4, 3)->save(path);
  Discriminators resumed({.random_seed = 7, .input_shift_px = 4});
  resumed.load(path);
  resumed.update(refs(green, 24, 8), refs(red, 24, 8), refs(blue, 24, 8));
  EXPECT_EQ(logits_of(resumed), logits_of(*trained(4, 4)));
}

TEST_F(DiscriminatorsTest, AGradientPenaltyKeepsTheLogitFromJumpingBetweenGeneratedAndLabelledStates) {
  // Trained alike on green (generated) against red (demonstrations) and blue (goals), 60
  // steps (fewer leave both near chance): without the penalty the logits of the two sides
  // drift apart; with it they stay several times closer, still on the right sides.
  const auto trained = [&](double penalty) {
    auto d = std::make_unique<Discriminators>(
        DiscriminatorSettings{.optimiser = {.learning_rate = 0.001}, .random_seed = 9, .gradient_penalty = penalty});
    for (int i = 0; i < 60; ++i) d->update(refs(green, i * 8, 8), refs(red, i * 8, 8), refs(blue, i * 8, 8));
    return d;
  };
  const auto gap = [&](const Discriminators& d) {
    std::vector<float> on_red(16), on_green(16), on_blue(16), goal_red(16), goal_green(16), goal_blue(16);
    d.logits(refs(red, 200, 16), on_red, goal_red);
    d.logits(refs(green, 200, 16), on_green, goal_green);
    d.logits(refs(blue, 200, 16), on_blue, goal_blue);
    return std::pair{mean(on_red) - mean(on_green), mean(goal_blue) - mean(goal_green)};
  };
  const auto [free_d, free_g] = gap(*trained(0));
  const auto [penalised_d, penalised_g] = gap(*trained(10));
  std::cout << "[ info ] logit gaps D_D / D_G: " << free_d << " / " << free_g << " free, " << penalised_d << " / "
            << penalised_g << " with a penalty of 10\n";
  EXPECT_GT(free_d, 0);
  EXPECT_GT(penalised_d, 0);  // still tells them apart
  EXPECT_GT(penalised_g, 0);
  EXPECT_LT(penalised_d, 0.5 * free_d);
  EXPECT_LT(penalised_g, 0.5 * free_g);
}

TEST_F(DiscriminatorsTest, AGradientPenaltyOnOneDiscriminatorLeavesTheOtherAsWithoutIt) {
  const auto trained = [&](DiscriminatorSettings s) {
    s.optimiser = {.learning_rate = 0.001};
    s.random_seed = 9;
    auto d = std::make_unique<Discriminators>(s);
    for (int i = 0; i < 6; ++i) {
      const auto none = std::vector<const Observation*>{};
      d->update(refs(green, i * 8, 8), s.demonstration ? refs(red, i * 8, 8) : none, s.goal ? refs(blue, i * 8, 8) : none);
    }
    return d;
  };
  const auto logits_of = [&](const Discriminators& d) {  // of the discriminators there are
    std::vector<float> x(d.settings().demonstration ? 16 : 0), x_g(d.settings().goal ? 16 : 0);
    d.logits(refs(red, 200, 16), x, x_g);
    x.insert(x.end(), x_g.begin(), x_g.end());
    return x;
  };
  using P = PenalisedDiscriminators;
  // Alone, D_D(s) with the penalty on D_G trains as without one, and with it on D_D(s) as with both.
  const DiscriminatorSettings dd_only{.goal = false, .gradient_penalty = 10};
  auto on = [](DiscriminatorSettings s, P p) { s.gradient_penalty_on = p; return s; };
  auto free = [](DiscriminatorSettings s) { s.gradient_penalty = 0; return s; };
  EXPECT_EQ(logits_of(*trained(on(dd_only, P::kGoal))), logits_of(*trained(free(dd_only))));
  EXPECT_EQ(logits_of(*trained(on(dd_only, P::kDemonstration))), logits_of(*trained(dd_only)));
  EXPECT_NE(logits_of(*trained(dd_only)), logits_of(*trained(free(dd_only))));
  const DiscriminatorSettings dg_only{.demonstration = false, .gradient_penalty = 10};
  EXPECT_EQ(logits_of(*trained(on(dg_only, P::kDemonstration))), logits_of(*trained(free(dg_only))));
  EXPECT_EQ(logits_of(*trained(on(dg_only, P::kGoal))), logits_of(*trained(dg_only)));
  // Both, sharing their trunk: the penalty on D_G alone is another run than on both or none.
  const DiscriminatorSettings both{.gradient_penalty = 10};
  EXPECT_NE(logits_of(*trained(on(both, P::kGoal))), logits_of(*trained(both)));
  EXPECT_NE(logits_of(*trained(on(both, P::kGoal))), logits_of(*trained(free(both))));
  for (auto p : {P::kBoth, P::kDemonstration, P::kGoal})
    EXPECT_EQ(parse_penalised_discriminators(penalised_discriminators_name(p)), p);
  EXPECT_TRUE(contains(invalid_argument_of([] { parse_penalised_discriminators("d_d"); }), "use both, demonstration or goal"));
}

TEST_F(DiscriminatorsTest, TheGradientPenaltyFollowsTheSeedAndACheckpointCarriesItOn) {
  const auto trained = [&](int updates) {
    auto d = std::make_unique<Discriminators>(DiscriminatorSettings{.random_seed = 7, .gradient_penalty = 1});
    for (int i = 0; i < updates; ++i) d->update(refs(green, i * 8, 8), refs(red, i * 8, 8), refs(blue, i * 8, 8));
    return d;
  };
  const auto logits_of = [&](const Discriminators& d) {
    std::vector<float> x(8), x_g(8);
    d.logits(refs(blue, 100, 8), x, x_g);
    x.insert(x.end(), x_g.begin(), x_g.end());
    return x;
  };
  EXPECT_EQ(logits_of(*trained(4)), logits_of(*trained(4)));
  const auto path = temp_path("penalised.pt");
  trained(3)->save(path);
  Discriminators resumed({.random_seed = 7, .gradient_penalty = 1});
  resumed.load(path);
  resumed.update(refs(green, 24, 8), refs(red, 24, 8), refs(blue, 24, 8));
  EXPECT_EQ(logits_of(resumed), logits_of(*trained(4)));
  for (double bad : {-1.0, std::nan(""), 2 * DiscriminatorSettings::kMaxGradientPenalty}) {
    const std::string e = invalid_argument_of([&] { Discriminators({.gradient_penalty = bad}); });
    EXPECT_TRUE(contains(e, "gradient_penalty is ")) << e;
  }
}

TEST_F(DiscriminatorsTest, RefuseAnInputShiftOutsideZeroToTwentyPixels) {
  for (int px : {-1, 21}) {
    const std::string e = invalid_argument_of([&] { Discriminators({.input_shift_px = px}); });
    EXPECT_TRUE(contains(e, "input_shift_px is " + std::to_string(px))) << e;
  }
}

}  // namespace
}  // namespace nuno::learner
