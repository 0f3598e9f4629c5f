#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "error_message.hpp"
#include "nuno/learner/discriminators.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner/grad_cam.hpp"
#include "nuno/learner/runtime.hpp"
#include "test_images.hpp"

namespace nuno::learner {
namespace {

using testing::Colour;
using testing::coloured_squares;
using testing::message_of;
using testing::refs;

constexpr int kActions = 4;
constexpr std::size_t kCells = std::size_t{kGradCamRows} * kGradCamCols;

class GradCamTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { set_compute_threads(1, 1); }
};

// Cells in [0, 1], finite, with maximum 1 or all 0.
void expect_normalised(const GradCam& cam) {
  ASSERT_EQ(cam.cells.size(), kCells);
  float top = 0;
  for (float v : cam.cells) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
    top = std::max(top, v);
  }
  if (cam.peak > 0) {
    EXPECT_EQ(top, 1.0f);
  } else {
    EXPECT_EQ(top, 0.0f);
  }
}

int argmax(const std::vector<float>& v, std::size_t first, std::size_t n) {
  return static_cast<int>(std::max_element(v.begin() + static_cast<long>(first), v.begin() + static_cast<long>(first + n)) -
                          (v.begin() + static_cast<long>(first)));
}

TEST_F(GradCamTest, MapIsTheLastConvGridInZeroToOneAndLeavesTheGeneratorAsItWas) {
  EdpnGenerator generator({.action_count = kActions, .random_seed = 3}, {0.25, 0.04});
  const auto images = coloured_squares(Colour::kGreen, 8, 5);
  const auto batch = refs(images, 0, images.size());
  const std::vector<int> actions{0, 1, 2, 3, 0, 1, 2, 3};
  generator.clone_update(batch, actions);  // so that every parameter has a gradient to keep
  const NetworkFingerprint before = network_fingerprint(generator);
  ASSERT_GT(before.parameters_with_gradient, 0);
  std::vector<float> values_before(images.size() * kActions), pi(images.size() * kActions);
  generator.values(batch, values_before);
  generator.policy(batch, pi);

  for (std::size_t i = 0; i < images.size(); ++i) {
    for (int action : {kBestAction, 0, 1, 2, 3}) {
      const GradCam cam = grad_cam(generator, images[i], action);
      expect_normalised(cam);
      const int best = argmax(values_before, i * kActions, kActions);
      EXPECT_EQ(cam.best_action, best);
      EXPECT_EQ(cam.action, action == kBestAction ? best : action);
      EXPECT_NEAR(cam.output, values_before[i * kActions + static_cast<std::size_t>(cam.action)], 1e-5);
      EXPECT_NEAR(cam.probability, pi[i * kActions + static_cast<std::size_t>(cam.action)], 1e-6);
      const auto on_image = grad_cam_on_observation(cam);
      ASSERT_EQ(on_image.size(), std::size_t{kObservationHeight_px} * kObservationWidth_px);
      EXPECT_TRUE(std::all_of(on_image.begin(), on_image.end(), [](float v) { return v >= 0.0f && v <= 1.0f; }));
    }
  }

  EXPECT_EQ(network_fingerprint(generator), before);  // parameters, their gradients, train mode
  std::vector<float> values_after(values_before.size());
  generator.values(batch, values_after);
  EXPECT_EQ(values_after, values_before);
}

TEST_F(GradCamTest, RefusesAnActionOutsideTheGenerators) {
  DqnGenerator generator({.action_count = kActions, .random_seed = 3}, 0.1);
  const auto image = coloured_squares(Colour::kRed, 1, 2).front();
  for (int action : {kActions, -2}) {
    const std::string message = message_of([&] { grad_cam(generator, image, action); });
    EXPECT_NE(message.find("action " + std::to_string(action)), std::string::npos) << message;
    EXPECT_NE(message.find("0..3"), std::string::npos) << message;
  }
  // DQN: the policy is epsilon-greedy, so the best action has 1 - epsilon + epsilon / A.
  const GradCam cam = grad_cam(generator, image);
  EXPECT_NEAR(cam.probability, 0.9 + 0.1 / kActions, 1e-6);
}

TEST_F(GradCamTest, ExplainsEachDiscriminatorsLogitAndLeavesThemAsTheyWere) {
  Discriminators discriminators({.random_seed = 4});  // D_D(s) and D_G(s), shared conv
  const auto generated = coloured_squares(Colour::kRed, 8, 6), demonstration = coloured_squares(Colour::kGreen, 8, 7),
             goal = coloured_squares(Colour::kBlue, 8, 8);
  discriminators.update(refs(generated, 0, 8), refs(demonstration, 0, 8), refs(goal, 0, 8));
  const auto before_d = network_fingerprint(discriminators, DiscriminatorOutput::kDemonstration);
  const auto before_g = network_fingerprint(discriminators, DiscriminatorOutput::kGoal);
  std::vector<float> logit_d(8), logit_g(8);
  discriminators.logits(refs(demonstration, 0, 8), logit_d, logit_g);

  for (std::size_t i = 0; i < demonstration.size(); ++i) {
    const GradCam d = grad_cam(discriminators, DiscriminatorOutput::kDemonstration, demonstration[i]);
    const GradCam g = grad_cam(discriminators, DiscriminatorOutput::kGoal, demonstration[i]);
    for (const GradCam* cam : {&d, &g}) {
      expect_normalised(*cam);
      EXPECT_EQ(cam->action, -1);
      EXPECT_EQ(cam->best_action, -1);
    }
    EXPECT_NEAR(d.output, logit_d[i], 1e-5);
    EXPECT_NEAR(g.output, logit_g[i], 1e-5);
    EXPECT_NEAR(d.probability, 1.0 / (1.0 + std::exp(-logit_d[i])), 1e-6);
    EXPECT_NEAR(g.probability, 1.0 / (1.0 + std::exp(-logit_g[i])), 1e-6);
  }
  EXPECT_EQ(network_fingerprint(discriminators, DiscriminatorOutput::kDemonstration), before_d);
  EXPECT_EQ(network_fingerprint(discriminators, DiscriminatorOutput::kGoal), before_g);

  EXPECT_NE(message_of([&] { grad_cam(discriminators, DiscriminatorOutput::kGoal, goal[0], 1); })
                .find("D_G(s) has a single output"),
            std::string::npos);
  Discriminators gail({.goal = false, .random_seed = 4});
  EXPECT_NE(message_of([&] { grad_cam(gail, DiscriminatorOutput::kGoal, goal[0]); }).find("no D_G(s)"),
            std::string::npos);
}

TEST_F(GradCamTest, StateActionDiscriminatorExplainsTheLogitAtTheAction) {
  Discriminators discriminators({.demonstration_action_count = kActions, .goal = false, .random_seed = 5});
  const auto image = coloured_squares(Colour::kBlue, 1, 9).front();
  const Observation* one[] = {&image, &image, &image, &image};
  const std::vector<int> each{0, 1, 2, 3};
  std::vector<float> logits(kActions);
  discriminators.logits(one, each, logits, {});
  const GradCam best = grad_cam(discriminators, DiscriminatorOutput::kDemonstration, image);
  EXPECT_EQ(best.best_action, argmax(logits, 0, kActions));
  EXPECT_EQ(best.action, best.best_action);
  const GradCam two = grad_cam(discriminators, DiscriminatorOutput::kDemonstration, image, 2);
  EXPECT_EQ(two.action, 2);
  EXPECT_NEAR(two.output, logits[2], 1e-5);
  EXPECT_NE(message_of([&] { grad_cam(discriminators, DiscriminatorOutput::kDemonstration, image, kActions); })
                .find("0..3"),
            std::string::npos);
}

TEST(GradCamOnObservation, SpreadsACellAroundItsReceptiveFieldCentre) {
  GradCam cam;
  cam.cells.assign(kCells, 0.0f);
  cam.cells[3 * kGradCamCols + 3] = 1.0f;  // the centre cell, centred on pixel coordinate 8 * 3 + 18 = 42
  const auto image = grad_cam_on_observation(cam);
  const auto at = [&](int row, int col) { return image[static_cast<std::size_t>(row * kObservationWidth_px + col)]; };
  // Pixels 41 and 42 (centres 41.5 and 42.5) are 1/16 of a cell from it on each axis.
  const float near = (15.0f / 16) * (15.0f / 16);
  for (int row : {41, 42}) {
    for (int col : {41, 42}) EXPECT_NEAR(at(row, col), near, 1e-6);
  }
  EXPECT_EQ(*std::max_element(image.begin(), image.end()), at(41, 41));
  // A neighbouring cell's centre (34 or 50) and beyond: nothing.
  for (int p = 0; p < kObservationWidth_px; ++p) {
    if (std::abs(p + 0.5 - 42.0) >= 8.0) {
      EXPECT_EQ(at(p, 42), 0.0f) << p;
      EXPECT_EQ(at(42, p), 0.0f) << p;
    }
  }
  cam.cells.assign(kCells, 1.0f);
  const auto ones = grad_cam_on_observation(cam);
  EXPECT_TRUE(std::all_of(ones.begin(), ones.end(), [](float v) { return v == 1.0f; }));
  cam.cells.resize(10);
  EXPECT_NE(message_of([&] { grad_cam_on_observation(cam); }).find("10 cells"), std::string::npos);
}

// A bright square in one quadrant of a dim noisy image; the quadrant (0 top left, 1 top
// right, 2 bottom left, 3 bottom right) is the action, and action 4 an image without a
// square (`blank_share` of them). Without the blank images a network can name one quadrant
// by the square's absence from the other three, and that quadrant's map is then all zero
// (Grad-CAM shows only what raises an output). The square lies inside its quadrant, its
// centre 14..70 px from the top and the left (where some cell is centred within 4 px).
struct SquareImage {
  Observation image{};
  int action = 0;
  int centre_row = 0, centre_col = 0;  // pixel coordinates (pixel k spans [k, k + 1)); none for action 4
};

constexpr int kSquare_px = 12;
constexpr int kBlankAction = 4;

SquareImage square_image(std::mt19937_64& rng, double blank_share) {
  std::uniform_int_distribution<int> noise(0, 70), bright(200, 255), quadrant(0, 3), offset(0, 42 - 8 - kSquare_px);
  SquareImage s;
  for (auto& byte : s.image) byte = static_cast<std::uint8_t>(noise(rng));
  s.action = quadrant(rng);
  if (std::uniform_real_distribution<double>(0.0, 1.0)(rng) < blank_share) {
    s.action = kBlankAction;
    return s;
  }
  const int row0 = (s.action / 2) * 42 + (s.action / 2 == 0 ? 8 : 0) + offset(rng);
  const int col0 = (s.action % 2) * 42 + (s.action % 2 == 0 ? 8 : 0) + offset(rng);
  for (int row = row0; row < row0 + kSquare_px; ++row) {
    for (int col = col0; col < col0 + kSquare_px; ++col) {
      auto* px = &s.image[(static_cast<std::size_t>(row) * kObservationWidth_px + col) * kObservationChannels];
      for (int c = 0; c < kObservationChannels; ++c) px[c] = static_cast<std::uint8_t>(bright(rng));
    }
  }
  s.centre_row = row0 + kSquare_px / 2;
  s.centre_col = col0 + kSquare_px / 2;
  return s;
}

// Whether the map's highest cell is centred within 10 px of the square's centre on both axes
// (the square covers one or two cells' centres).
bool peak_over(const GradCam& cam, const SquareImage& s) {
  const int peak = static_cast<int>(std::max_element(cam.cells.begin(), cam.cells.end()) - cam.cells.begin());
  const int row = kGradCamFirstCellCentre_px + kGradCamCellStride_px * (peak / kGradCamCols);
  const int col = kGradCamFirstCellCentre_px + kGradCamCellStride_px * (peak % kGradCamCols);
  return std::abs(row - s.centre_row) <= 10 && std::abs(col - s.centre_col) <= 10;
}

TEST_F(GradCamTest, PeakLiesOverTheSquareThatDecidesTheAction) {
  GeneratorSettings settings{.action_count = kBlankAction + 1, .random_seed = 11};
  settings.optimiser.learning_rate = 0.001;
  EdpnGenerator generator(settings, {1.0, 0.0});  // beta = 1: cloning fits softmax(P)
  std::mt19937_64 rng(12);
  constexpr int kSteps = 200;
  constexpr std::size_t kBatch = 16;
  std::vector<SquareImage> batch(kBatch);
  std::vector<const Observation*> states(kBatch);
  std::vector<int> actions(kBatch);
  for (int step = 0; step < kSteps; ++step) {
    for (std::size_t i = 0; i < kBatch; ++i) {
      batch[i] = square_image(rng, 0.2);
      states[i] = &batch[i].image;
      actions[i] = batch[i].action;
    }
    generator.clone_update(states, actions);
  }

  constexpr int kTests = 60;
  std::vector<SquareImage> tests;
  for (int i = 0; i < kTests; ++i) tests.push_back(square_image(rng, 0.0));
  std::vector<GradCam> cams;
  int correct = 0, hits = 0;
  for (const auto& s : tests) {
    cams.push_back(grad_cam(generator, s.image, s.action));
    correct += cams.back().best_action == s.action;
    hits += peak_over(cams.back(), s);
  }
  // Chance: the same maps against the squares of other images (whose quadrant is random).
  int chance_hits = 0;
  for (int shift = 1; shift <= 3; ++shift) {
    for (int i = 0; i < kTests; ++i) {
      chance_hits += peak_over(cams[static_cast<std::size_t>(i)], tests[static_cast<std::size_t>((i + shift) % kTests)]);
    }
  }
  const double hit_rate = static_cast<double>(hits) / kTests, chance_rate = chance_hits / (3.0 * kTests);
  ASSERT_GE(correct, kTests * 9 / 10) << "the generator did not learn the task; the maps would mean nothing";
  // Measured with 100 test images: 0.58 to 1.0 over seeds 1-9 (generator seed s, images s + 1),
  // 1.0 with these; the misses are mostly maps left all zero. Chance is about 0.12.
  EXPECT_GE(hit_rate, 0.5) << "chance " << chance_rate;
  EXPECT_GT(hit_rate, 3 * chance_rate) << "hits " << hit_rate;
}

}  // namespace
}  // namespace nuno::learner
