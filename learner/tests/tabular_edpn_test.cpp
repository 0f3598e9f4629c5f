#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "nuno/learner/tabular_edpn.hpp"

namespace nuno::learner {
namespace {

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
  return d;
}

TabularMdp test_mdp(std::uint64_t seed = 7) { return TabularMdp::random(6, 3, 0.9, 3, seed); }

// The paper's two simulation settings and a strongly regularised one.
class EdpnFixedPoint : public ::testing::TestWithParam<EdpnTemperature> {};

TEST_P(EdpnFixedPoint, ConvergesToTheEntropyRegularisedOptimumOfSoftValueIteration) {
  const EdpnTemperature t = GetParam();
  const TabularMdp mdp = test_mdp();
  TabularEdpn edpn(mdp, t);
  // Contraction factor max(gamma, 1/(1 + sigma eta)); iterate until the update is ~1e-12.
  const double rate = std::max(mdp.discount, t.gap_weight());
  const int iterations = static_cast<int>(std::ceil(std::log(1e-14) / std::log(rate))) + 200;
  for (int i = 0; i < iterations; ++i) edpn.step();

  const BellmanSolution soft = solve_soft_bellman(mdp, t.sigma);  // independent: V = sigma log sum exp(q / sigma)
  EXPECT_LT(max_abs_diff(edpn.value(), soft.value), 1e-8);
  EXPECT_LT(max_abs_diff(edpn.policy(), soft.policy), 1e-8);
  // The preferences themselves: P* = ((1 + sigma eta) q* - V*) / (sigma eta).
  std::vector<double> p_star(soft.q.size());
  for (std::size_t i = 0; i < p_star.size(); ++i) {
    p_star[i] = ((1.0 + t.sigma * t.eta) * soft.q[i] - soft.value[i / 3]) / (t.sigma * t.eta);
  }
  EXPECT_LT(max_abs_diff(edpn.preferences(), p_star), 1e-6 * (1.0 + 1.0 / (t.sigma * t.eta)));
  // And it is a fixed point: one more step changes nothing.
  const auto before = edpn.preferences();
  edpn.step();
  EXPECT_LT(max_abs_diff(edpn.preferences(), before), 1e-8);
}

INSTANTIATE_TEST_SUITE_P(PaperAndStrongRegularisation, EdpnFixedPoint,
                         ::testing::Values(EdpnTemperature{0.25, 0.04}, EdpnTemperature{0.2, 0.05},
                                           EdpnTemperature{1.0, 0.5}, EdpnTemperature{5.0, 2.0}),
                         [](const ::testing::TestParamInfo<EdpnTemperature>& info) {
                           auto name = [](double x) {
                             std::string s = std::to_string(x);
                             s.erase(s.find_last_not_of('0') + 1);
                             if (s.back() == '.') s.pop_back();
                             for (char& c : s) c = c == '.' ? 'p' : c;
                             return s;
                           };
                           return "eta" + name(info.param.eta) + "_sigma" + name(info.param.sigma);
                         });

TEST(TabularEdpn, RegularisedOptimumDependsOnSigmaButNotOnEta) {
  const TabularMdp mdp = test_mdp(11);
  auto converge = [&](EdpnTemperature t) {
    TabularEdpn e(mdp, t);
    for (int i = 0; i < 3000; ++i) e.step();
    return e.policy();
  };
  EXPECT_LT(max_abs_diff(converge({0.5, 1.0}), converge({4.0, 1.0})), 1e-9);  // eta sets the speed only
  EXPECT_GT(max_abs_diff(converge({1.0, 0.3}), converge({1.0, 1.0})), 1e-3);
}

TEST(TabularEdpn, WithSigmaZeroEqualsDynamicPolicyProgrammingStepForStep) {
  const TabularMdp mdp = test_mdp(3);
  const double eta = 0.25;
  TabularEdpn edpn(mdp, {eta, 0.0});
  std::vector<double> dpp(edpn.preferences().size());
  // Start both from the same non-trivial preferences.
  for (std::size_t i = 0; i < dpp.size(); ++i) dpp[i] = std::sin(1.7 * static_cast<double>(i));
  edpn.set_preferences(dpp);
  for (int k = 0; k < 300; ++k) {
    edpn.step();
    dpp = dpp_update(mdp, dpp, eta);  // Eq. 11 as written
    ASSERT_LT(max_abs_diff(edpn.preferences(), dpp), 1e-9 * (1.0 + k)) << "iteration " << k;
  }
}

TEST(TabularEdpn, WithSigmaZeroApproachesTheUnregularisedOptimumAtDppsRate) {
  const TabularMdp mdp = test_mdp(5);
  const double eta = 0.25;
  TabularEdpn edpn(mdp, {eta, 0.0});
  const BellmanSolution optimum = solve_soft_bellman(mdp, 0.0);
  const double r_max = 1.0, v_max = r_max / (1.0 - mdp.discount);
  for (int k = 1; k <= 4000; ++k) {
    edpn.step();
    if (k % 1000 != 0) continue;
    // Azar et al. (2012), Theorem 2: ||V* - V^{pi_k}|| <= 2 gamma (4 V_max + log|A| / eta) / ((1 - gamma)^2 k).
    const double bound = 2.0 * mdp.discount * (4.0 * v_max + std::log(3.0) / eta) / ((1.0 - mdp.discount) * (1.0 - mdp.discount) * k);
    const auto v_pi = mdp.evaluate_policy(edpn.policy());
    EXPECT_LT(max_abs_diff(v_pi, optimum.value), bound) << "iteration " << k;
  }
  // The policy concentrates on the optimal actions and its value is close to V*.
  const auto pi = edpn.policy();
  for (int s = 0; s < mdp.state_count; ++s) {
    const auto* q = &optimum.q[static_cast<std::size_t>(s) * 3];
    const auto best = std::max_element(q, q + 3) - q;
    EXPECT_GT(pi[static_cast<std::size_t>(s) * 3 + best], 0.95) << "state " << s;
  }
  EXPECT_LT(max_abs_diff(mdp.evaluate_policy(pi), optimum.value), 0.05);
}

TEST(TabularEdpn, SoftValueIterationSatisfiesItsBellmanEquation) {
  const TabularMdp mdp = test_mdp(9);
  const BellmanSolution soft = solve_soft_bellman(mdp, 0.3);
  // The regularised criterion of the softmax policy equals V*: V^pi + sigma H terms, checked
  // through V*(s) = sum_a pi (q* - sigma log pi).
  for (int s = 0; s < mdp.state_count; ++s) {
    double v = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double pi = soft.policy[static_cast<std::size_t>(s) * 3 + a];
      v += pi * (soft.q[static_cast<std::size_t>(s) * 3 + a] - 0.3 * std::log(pi));
    }
    EXPECT_NEAR(v, soft.value[static_cast<std::size_t>(s)], 1e-10);
  }
}

TEST(EdpnMath, TeachingSignalIsEquation26) {
  const EdpnTemperature t{0.25, 0.04};
  const std::vector<double> p_s = {1.0, -2.0, 0.5}, p_next = {0.0, 3.0, -1.0};
  const double beta = 0.25 / 1.01;
  auto v = [&](const std::vector<double>& p) {
    double sum = 0;
    for (double x : p) sum += std::exp(beta * x);
    return std::log(sum) / beta;
  };
  EXPECT_NEAR(edpn_value(p_s, t), v(p_s), 1e-12);
  const double y = edpn_teaching_signal(p_s, 2, 0.7, p_next, 0.99, false, t);
  EXPECT_NEAR(y, (0.5 - v(p_s)) / 1.01 + 0.7 + 0.99 * v(p_next), 1e-12);
  EXPECT_NEAR(edpn_teaching_signal(p_s, 2, 0.7, p_next, 0.99, true, t), (0.5 - v(p_s)) / 1.01 + 0.7, 1e-12);
}

TEST(EdpnMath, ValueIsStableForHugePreferences) {
  const EdpnTemperature t{1.0, 0.05};
  const std::vector<double> p = {1e6, 1e6 - 1.0, -1e6};
  EXPECT_TRUE(std::isfinite(edpn_value(p, t)));
  std::vector<double> pi(3);
  edpn_policy(p, t, pi);
  EXPECT_NEAR(pi[0] + pi[1] + pi[2], 1.0, 1e-12);
  EXPECT_GT(pi[0], pi[1]);
}

TEST(EdpnMath, RefusesBadTemperatures) {
  EXPECT_THROW((EdpnTemperature{0.0, 0.1}).validate(), std::invalid_argument);
  EXPECT_THROW((EdpnTemperature{1.0, -0.1}).validate(), std::invalid_argument);
  EXPECT_THROW(TabularEdpn(test_mdp(), EdpnTemperature{-1.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace nuno::learner
