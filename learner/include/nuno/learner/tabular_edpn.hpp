#pragma once
// EDPN on a small finite MDP with a known model (no networks): the exact update of Eq. 23
// iterated over all state-action pairs, Dynamic Policy Programming's update (Eq. 11) for
// comparison, and independent solvers for the optima they should reach. These pin the
// update rule the network EDPN approximates.
//
// Fixed point (derived in docs/learner.md): with KL weight 1/eta and entropy weight sigma,
// the policy update pi' ∝ pi^(1/(1+sigma eta)) exp(beta q) has the fixed point
// pi* ∝ exp(q*/sigma), the KL term vanishes there, and V*, q* solve the soft Bellman
// equation V*(s) = sigma log sum_a exp(q*(s,a)/sigma), q*(s,a) = E[r + gamma V*(s')];
// the preferences converge to P* = ((1 + sigma eta) q* - V*) / (sigma eta) (sigma > 0).
// With sigma = 0 EDPN is DPP, whose policy tends to the unregularised optimum.

#include <cstdint>
#include <span>
#include <vector>

#include "nuno/learner/edpn_math.hpp"

namespace nuno::learner {

/// A finite MDP with state-action-next-state rewards (the paper's r^a_ss').
struct TabularMdp {
  int state_count = 0;
  int action_count = 0;
  double discount = 0.9;           // gamma in (0, 1)
  std::vector<double> transition;  // T(s, a, s') at [(s * A + a) * S + s'], each (s, a) row sums to 1
  std::vector<double> reward;      // r(s, a, s') at the same index

  /// A random MDP: every (s, a) reaches `successors` random next states (at most
  /// state_count) with random probabilities; rewards uniform in [-1, 1]. Seeded.
  static TabularMdp random(int state_count, int action_count, double discount, int successors, std::uint64_t seed);

  /// Throws std::invalid_argument unless sizes match, rows are distributions and gamma in (0, 1).
  void validate() const;

  /// q(s, a) = sum_s' T(s, a, s') (r(s, a, s') + gamma V(s')) for all (s, a), S x A row-major.
  std::vector<double> backup(std::span<const double> value) const;

  /// V^pi for a stochastic policy (S x A row-major), solved exactly: (I - gamma T_pi) V = r_pi.
  std::vector<double> evaluate_policy(std::span<const double> policy) const;
};

/// The optimum of a (soft) Bellman equation, solved by value iteration.
struct BellmanSolution {
  std::vector<double> value;   // V*(s)
  std::vector<double> q;       // q*(s, a) = E[r + gamma V*(s')], S x A
  std::vector<double> policy;  // pi*(a|s): softmax(q*/sigma), or greedy (uniform over ties) for sigma = 0
  int iterations = 0;
};

/// Value iteration on V(s) = sigma log sum_a exp(q(s,a)/sigma) (sigma > 0), or on
/// V(s) = max_a q(s,a) (sigma = 0), until the sup-norm change is below `tolerance`.
BellmanSolution solve_soft_bellman(const TabularMdp& mdp, double sigma, double tolerance = 1e-13,
                                   int max_iterations = 1'000'000);

/// Eq. 11 (DPP): O P(s,a) = P(s,a) - L_eta P(s) + sum_s' T (r + gamma L_eta P(s')), with
/// L_eta P(s) = (1/eta) log sum_a exp(eta P(s,a)). Written out on its own, not through
/// the EDPN code, so that the sigma = 0 equivalence is a real check.
std::vector<double> dpp_update(const TabularMdp& mdp, std::span<const double> preferences, double eta);

/// Exact (model-based) EDPN: P_{t+1} = Eq. 23 applied to every (s, a).
class TabularEdpn {
 public:
  /// Starts from P_0 = 0 (uniform policy). Throws std::invalid_argument for a bad MDP or temperature.
  TabularEdpn(TabularMdp mdp, EdpnTemperature temperature);

  /// One application of Eq. 23 to all state-action pairs.
  void step();
  /// Replaces P (S x A row-major); throws std::invalid_argument on a size mismatch.
  void set_preferences(std::span<const double> preferences);

  const std::vector<double>& preferences() const { return p_; }
  /// V(s) of Eq. 25 for every state.
  std::vector<double> value() const;
  /// pi(a|s) of Eq. 24, S x A row-major.
  std::vector<double> policy() const;
  const TabularMdp& mdp() const { return mdp_; }

 private:
  TabularMdp mdp_;
  EdpnTemperature temperature_;
  std::vector<double> p_;
};

}  // namespace nuno::learner
