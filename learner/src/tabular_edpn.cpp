#include "nuno/learner/tabular_edpn.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "nuno/learner/number_text.hpp"

namespace nuno::learner {
namespace {

std::size_t index(const TabularMdp& m, int s, int a, int s2) {
  return (static_cast<std::size_t>(s) * m.action_count + a) * m.state_count + s2;
}

double log_sum_exp(std::span<const double> x, double scale) {
  const double top = *std::max_element(x.begin(), x.end());
  double sum = 0.0;
  for (double v : x) sum += std::exp(scale * (v - top));
  return scale * top + std::log(sum);
}

}  // namespace

TabularMdp TabularMdp::random(int state_count, int action_count, double discount, int successors, std::uint64_t seed) {
  if (state_count < 1 || action_count < 1 || successors < 1) {
    throw std::invalid_argument("TabularMdp::random: state_count, action_count and successors must be >= 1");
  }
  TabularMdp m;
  m.state_count = state_count;
  m.action_count = action_count;
  m.discount = discount;
  const std::size_t size = static_cast<std::size_t>(state_count) * action_count * state_count;
  m.transition.assign(size, 0.0);
  m.reward.assign(size, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<int> next(static_cast<std::size_t>(state_count));
  for (int s = 0; s < state_count; ++s) {
    for (int a = 0; a < action_count; ++a) {
      std::iota(next.begin(), next.end(), 0);
      std::shuffle(next.begin(), next.end(), rng);
      const int k = std::min(successors, state_count);
      double total = 0.0;
      for (int i = 0; i < k; ++i) total += m.transition[index(m, s, a, next[i])] = 0.05 + unit(rng);
      for (int i = 0; i < k; ++i) m.transition[index(m, s, a, next[i])] /= total;
      for (int s2 = 0; s2 < state_count; ++s2) m.reward[index(m, s, a, s2)] = 2.0 * unit(rng) - 1.0;
    }
  }
  m.validate();
  return m;
}

void TabularMdp::validate() const {
  if (state_count < 1 || action_count < 1) throw std::invalid_argument("TabularMdp: state_count and action_count must be >= 1");
  const std::size_t size = static_cast<std::size_t>(state_count) * action_count * state_count;
  if (transition.size() != size || reward.size() != size) {
    throw std::invalid_argument("TabularMdp: transition and reward must hold S*A*S = " + std::to_string(size) + " values");
  }
  if (!(discount > 0.0 && discount < 1.0)) throw std::invalid_argument("TabularMdp: discount must be in (0, 1)");
  for (int s = 0; s < state_count; ++s) {
    for (int a = 0; a < action_count; ++a) {
      double total = 0.0;
      for (int s2 = 0; s2 < state_count; ++s2) {
        const double p = transition[index(*this, s, a, s2)];
        if (p < 0.0) throw std::invalid_argument("TabularMdp: negative transition probability");
        total += p;
      }
      if (std::fabs(total - 1.0) > 1e-9) {
        throw std::invalid_argument("TabularMdp: T(s=" + std::to_string(s) + ", a=" + std::to_string(a) +
                                    ", .) sums to " + number_text(total) + ", not 1");
      }
    }
  }
}

std::vector<double> TabularMdp::backup(std::span<const double> value) const {
  std::vector<double> q(static_cast<std::size_t>(state_count) * action_count, 0.0);
  for (int s = 0; s < state_count; ++s) {
    for (int a = 0; a < action_count; ++a) {
      double sum = 0.0;
      for (int s2 = 0; s2 < state_count; ++s2) {
        const std::size_t i = index(*this, s, a, s2);
        sum += transition[i] * (reward[i] + discount * value[static_cast<std::size_t>(s2)]);
      }
      q[static_cast<std::size_t>(s) * action_count + a] = sum;
    }
  }
  return q;
}

std::vector<double> TabularMdp::evaluate_policy(std::span<const double> policy) const {
  Eigen::MatrixXd system = Eigen::MatrixXd::Identity(state_count, state_count);
  Eigen::VectorXd expected_reward = Eigen::VectorXd::Zero(state_count);
  for (int s = 0; s < state_count; ++s) {
    for (int a = 0; a < action_count; ++a) {
      const double pi = policy[static_cast<std::size_t>(s) * action_count + a];
      for (int s2 = 0; s2 < state_count; ++s2) {
        const std::size_t i = index(*this, s, a, s2);
        system(s, s2) -= discount * pi * transition[i];
        expected_reward(s) += pi * transition[i] * reward[i];
      }
    }
  }
  const Eigen::VectorXd v = system.partialPivLu().solve(expected_reward);
  return {v.data(), v.data() + v.size()};
}

BellmanSolution solve_soft_bellman(const TabularMdp& mdp, double sigma, double tolerance, int max_iterations) {
  mdp.validate();
  if (!(sigma >= 0.0)) throw std::invalid_argument("solve_soft_bellman: sigma must be >= 0");
  const auto n_s = static_cast<std::size_t>(mdp.state_count);
  const auto n_a = static_cast<std::size_t>(mdp.action_count);
  BellmanSolution out;
  out.value.assign(n_s, 0.0);
  for (out.iterations = 1; out.iterations <= max_iterations; ++out.iterations) {
    out.q = mdp.backup(out.value);
    double change = 0.0;
    for (std::size_t s = 0; s < n_s; ++s) {
      std::span<const double> q_s(out.q.data() + s * n_a, n_a);
      const double v = sigma > 0.0 ? sigma * log_sum_exp(q_s, 1.0 / sigma) : *std::max_element(q_s.begin(), q_s.end());
      change = std::max(change, std::fabs(v - out.value[s]));
      out.value[s] = v;
    }
    if (change < tolerance) break;
  }
  out.q = mdp.backup(out.value);
  out.policy.assign(n_s * n_a, 0.0);
  for (std::size_t s = 0; s < n_s; ++s) {
    std::span<const double> q_s(out.q.data() + s * n_a, n_a);
    std::span<double> pi_s(out.policy.data() + s * n_a, n_a);
    if (sigma > 0.0) {
      const double lse = log_sum_exp(q_s, 1.0 / sigma);
      for (std::size_t a = 0; a < n_a; ++a) pi_s[a] = std::exp(q_s[a] / sigma - lse);
    } else {
      const double top = *std::max_element(q_s.begin(), q_s.end());
      int ties = 0;
      for (std::size_t a = 0; a < n_a; ++a) ties += q_s[a] >= top - 1e-12;
      for (std::size_t a = 0; a < n_a; ++a) pi_s[a] = q_s[a] >= top - 1e-12 ? 1.0 / ties : 0.0;
    }
  }
  return out;
}

std::vector<double> dpp_update(const TabularMdp& mdp, std::span<const double> preferences, double eta) {
  const auto n_s = static_cast<std::size_t>(mdp.state_count);
  const auto n_a = static_cast<std::size_t>(mdp.action_count);
  // L_eta P(s) = (1/eta) log sum_a exp(eta P(s,a))  (Eq. 9, the DPP value).
  std::vector<double> l_eta(n_s);
  for (std::size_t s = 0; s < n_s; ++s) l_eta[s] = log_sum_exp(preferences.subspan(s * n_a, n_a), eta) / eta;
  const std::vector<double> q = mdp.backup(l_eta);
  std::vector<double> next(n_s * n_a);
  for (std::size_t s = 0; s < n_s; ++s) {
    for (std::size_t a = 0; a < n_a; ++a) next[s * n_a + a] = preferences[s * n_a + a] - l_eta[s] + q[s * n_a + a];
  }
  return next;  // Eq. 11
}

TabularEdpn::TabularEdpn(TabularMdp mdp, EdpnTemperature temperature)
    : mdp_(std::move(mdp)), temperature_(temperature),
      p_(static_cast<std::size_t>(mdp_.state_count) * mdp_.action_count, 0.0) {
  mdp_.validate();
  temperature_.validate();
}

void TabularEdpn::set_preferences(std::span<const double> preferences) {
  if (preferences.size() != p_.size()) {
    throw std::invalid_argument("TabularEdpn::set_preferences: expected S*A = " + std::to_string(p_.size()) +
                                " values, got " + std::to_string(preferences.size()));
  }
  p_.assign(preferences.begin(), preferences.end());
}

std::vector<double> TabularEdpn::value() const {
  const auto n_a = static_cast<std::size_t>(mdp_.action_count);
  std::vector<double> v(static_cast<std::size_t>(mdp_.state_count));
  for (std::size_t s = 0; s < v.size(); ++s) v[s] = edpn_value(std::span(p_).subspan(s * n_a, n_a), temperature_);
  return v;
}

std::vector<double> TabularEdpn::policy() const {
  const auto n_a = static_cast<std::size_t>(mdp_.action_count);
  std::vector<double> pi(p_.size());
  for (std::size_t s = 0; s * n_a < p_.size(); ++s) {
    edpn_policy(std::span(p_).subspan(s * n_a, n_a), temperature_, std::span(pi).subspan(s * n_a, n_a));
  }
  return pi;
}

void TabularEdpn::step() {
  // Eq. 23: P_{t+1}(s,a) = (P_t(s,a) - V_t(s)) / (1 + sigma eta) + sum_s' T (r + gamma V_t(s')),
  // V_t from Eq. 25. The paper's sum index reads "s in S"; it is over the next state s'.
  const auto n_a = static_cast<std::size_t>(mdp_.action_count);
  const std::vector<double> v = value();
  const std::vector<double> q = mdp_.backup(v);
  const double w = temperature_.gap_weight();
  for (std::size_t i = 0; i < p_.size(); ++i) p_[i] = w * (p_[i] - v[i / n_a]) + q[i];
}

}  // namespace nuno::learner
