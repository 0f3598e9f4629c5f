#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include "nuno/learner/edpn_math.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner/runtime.hpp"
#include "test_images.hpp"

namespace nuno::learner {
namespace {

using testing::Colour;
using testing::coloured_squares;
using testing::refs;

constexpr int kActions = 4;
constexpr std::size_t kBatch = 8;

class GeneratorsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { set_compute_threads(1, 1); }

  GeneratorsTest() {
    states = refs(images, 0, kBatch);
    next_states = refs(images, 5, kBatch);
    for (std::size_t i = 0; i < kBatch; ++i) {
      actions.push_back(static_cast<int>(i % kActions));
      rewards.push_back(0.1f * static_cast<float>(i) - 0.3f);
      terminal.push_back(i == 3 ? 1 : 0);
    }
  }
  TransitionBatch batch() const { return {states, actions, next_states, rewards, terminal}; }

  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("nuno_generators_test_" + std::to_string(::getpid()));
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }

  const GeneratorSettings settings{.action_count = kActions, .discount = 0.99, .random_seed = 3};
  const EdpnTemperature temperature{0.25, 0.04};
  std::vector<Observation> images = coloured_squares(Colour::kRed, 16, 1);
  std::vector<const Observation*> states, next_states;
  std::vector<int> actions;
  std::vector<float> rewards;
  std::vector<std::uint8_t> terminal;
};

std::vector<double> row(const std::vector<float>& values, std::size_t i) {
  return {values.begin() + static_cast<long>(i * kActions), values.begin() + static_cast<long>((i + 1) * kActions)};
}

// Eq. 26 from the (target = online, before any update) network's preferences, in double.
std::vector<double> scalar_teaching_signals(const Generator& g, const EdpnTemperature& t, ObservationRefs s,
                                            ObservationRefs s2, const std::vector<int>& a, const std::vector<float>& r,
                                            const std::vector<std::uint8_t>& done, double gamma) {
  std::vector<float> p(s.size() * kActions), p2(s.size() * kActions);
  g.values(s, p);
  g.values(s2, p2);
  std::vector<double> y;
  for (std::size_t i = 0; i < s.size(); ++i) {
    y.push_back(edpn_teaching_signal(row(p, i), a[i], r[i], row(p2, i), gamma, done[i] != 0, t));
  }
  return y;
}

TEST_F(GeneratorsTest, EdpnTeachingSignalIsEquation26OnTheTargetNetwork) {
  EdpnGenerator g(settings, temperature);
  std::vector<float> y(kBatch);
  g.teaching_signals(batch(), y);
  const auto expected = scalar_teaching_signals(g, temperature, states, next_states, actions, rewards, terminal, 0.99);
  for (std::size_t i = 0; i < kBatch; ++i) EXPECT_NEAR(y[i], expected[i], 1e-4 * (1 + std::fabs(expected[i]))) << i;
}

TEST_F(GeneratorsTest, TargetNetworkMovesOnlyOnUpdateTarget) {
  EdpnGenerator g(settings, temperature);
  std::vector<float> y0(kBatch), y1(kBatch), v0(kBatch * kActions), v1(kBatch * kActions);
  g.teaching_signals(batch(), y0);
  g.values(states, v0);
  for (int i = 0; i < 3; ++i) g.update(batch());
  g.teaching_signals(batch(), y1);
  g.values(states, v1);
  EXPECT_EQ(y0, y1);  // theta- untouched by updates of theta
  EXPECT_NE(v0, v1);
  g.update_target();
  g.teaching_signals(batch(), y1);
  EXPECT_NE(y0, y1);
  const auto expected = scalar_teaching_signals(g, temperature, states, next_states, actions, rewards, terminal, 0.99);
  for (std::size_t i = 0; i < kBatch; ++i) EXPECT_NEAR(y1[i], expected[i], 1e-4 * (1 + std::fabs(expected[i]))) << i;
}

TEST_F(GeneratorsTest, EdpnPolicyIsTheSoftmaxOfEquation24) {
  EdpnGenerator g(settings, {1.0, 0.5});
  std::vector<float> p(kBatch * kActions), pi(kBatch * kActions);
  g.values(states, p);
  g.policy(states, pi);
  for (std::size_t i = 0; i < kBatch; ++i) {
    std::vector<double> expected(kActions);
    edpn_policy(row(p, i), {1.0, 0.5}, expected);
    for (int a = 0; a < kActions; ++a) EXPECT_NEAR(pi[i * kActions + a], expected[a], 1e-6);
  }
}

TEST_F(GeneratorsTest, EachUpdateMovesDownhillOnTheSquaredLossOfAFixedTarget) {
  // Without momentum (the paper's 0.95 makes the fixed-batch loss oscillate before it
  // settles), every step lowers Eq. 27 for the unchanged target network.
  GeneratorSettings plain = settings;
  plain.optimiser.momentum = 0.0;
  plain.optimiser.learning_rate = 0.0025;
  EdpnGenerator g(plain, temperature);
  const double first = g.update(batch()).loss;
  double previous = first;
  for (int i = 0; i < 10; ++i) {
    const double loss = g.update(batch()).loss;
    EXPECT_LT(loss, previous) << "step " << i;
    previous = loss;
  }
  EXPECT_LT(previous, 0.9 * first);
}

TEST_F(GeneratorsTest, SampledActionsAreSeededAndInRange) {
  EdpnGenerator g(settings, temperature);
  std::mt19937_64 a(7), b(7);
  for (int i = 0; i < 20; ++i) {
    const int x = g.sample_action(images[static_cast<std::size_t>(i % 4)], a);
    EXPECT_EQ(x, g.sample_action(images[static_cast<std::size_t>(i % 4)], b));
    EXPECT_GE(x, 0);
    EXPECT_LT(x, kActions);
  }
}

TEST_F(GeneratorsTest, DqnTargetIsRewardPlusDiscountedMaxAndPolicyIsEpsilonGreedy) {
  DqnGenerator g(settings, 0.2);
  std::vector<float> y(kBatch), q2(kBatch * kActions), q(kBatch * kActions), pi(kBatch * kActions);
  g.teaching_signals(batch(), y);
  g.values(next_states, q2);
  for (std::size_t i = 0; i < kBatch; ++i) {
    const auto r2 = row(q2, i);
    const double expected = rewards[i] + (terminal[i] ? 0.0 : 0.99 * *std::max_element(r2.begin(), r2.end()));
    EXPECT_NEAR(y[i], expected, 1e-5) << i;
  }
  g.values(states, q);
  g.policy(states, pi);
  for (std::size_t i = 0; i < kBatch; ++i) {
    const auto qi = row(q, i);
    const auto best = std::max_element(qi.begin(), qi.end()) - qi.begin();
    for (int a = 0; a < kActions; ++a) EXPECT_NEAR(pi[i * kActions + a], a == best ? 0.85 : 0.05, 1e-6);
  }
  EXPECT_THROW(g.set_exploration_epsilon(1.5), std::invalid_argument);
}

TEST_F(GeneratorsTest, CheckpointRestoresNetworksTargetAndOptimiser) {
  EdpnGenerator a(settings, temperature);
  a.update(batch());
  a.update_target();
  a.update(batch());  // online and target now differ
  const auto path = dir / "edpn.pt";
  a.save(path);
  EdpnGenerator b({.action_count = kActions, .random_seed = 77}, temperature);
  b.load(path);
  std::vector<float> va(kBatch * kActions), vb(kBatch * kActions), ya(kBatch), yb(kBatch);
  a.values(states, va);
  b.values(states, vb);
  EXPECT_EQ(va, vb);
  a.teaching_signals(batch(), ya);
  b.teaching_signals(batch(), yb);
  EXPECT_EQ(ya, yb);
  EXPECT_EQ(a.update(batch()).loss, b.update(batch()).loss);
  a.values(states, va);
  b.values(states, vb);
  EXPECT_EQ(va, vb);
}

TEST_F(GeneratorsTest, LoadRefusesAnotherKindOrActionCountNamingTheFile) {
  DqnGenerator dqn(settings, 0.1);
  const auto path = dir / "dqn.pt";
  dqn.save(path);
  EdpnGenerator edpn(settings, temperature);
  try {
    edpn.load(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("DQN generator with 4 actions"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  DqnGenerator other({.action_count = 5}, 0.1);
  EXPECT_THROW(other.load(path), std::runtime_error);
}

TEST_F(GeneratorsTest, UpdateRefusesInconsistentBatches) {
  EdpnGenerator g(settings, temperature);
  auto b = batch();
  std::vector<int> bad_actions(kBatch, kActions);
  b.actions = bad_actions;
  EXPECT_THROW(g.update(b), std::invalid_argument);
  b = batch();
  b.rewards = std::span(rewards).first(3);
  EXPECT_THROW(g.update(b), std::invalid_argument);
  EXPECT_THROW(EdpnGenerator({.action_count = 0}, temperature), std::invalid_argument);
  EXPECT_THROW(EdpnGenerator(settings, {0.0, 0.1}), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::learner
