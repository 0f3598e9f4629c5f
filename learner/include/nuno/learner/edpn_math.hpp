#pragma once
// The EDPN equations of the paper ("Generator optimization", Eqs. 23-26) for one state,
// in plain double arithmetic. The tabular EDPN uses them directly; the network EDPN
// computes the same expressions on tensors and is tested against these.
//
// With beta = eta / (1 + sigma eta) and gap weight 1 / (1 + sigma eta):
//   policy    pi(a|s) = exp(beta P(s,a)) / sum_a' exp(beta P(s,a'))                 (Eq. 24)
//   value     V(s)    = (1 / beta) log sum_a exp(beta P(s,a))                        (Eq. 25)
//   update    P'(s,a) = (P(s,a) - V(s)) / (1 + sigma eta) + E[r + gamma V(s')]       (Eq. 23)
//   target    y       = (P-(s,a) - V-(s)) / (1 + sigma eta) + r_s' + gamma V-(s')    (Eq. 26)
// sigma = 0 gives Dynamic Policy Programming (Eqs. 9-11).

#include <span>

namespace nuno::learner {

/// EDPN's two regularisation weights: the KL term weighs 1/eta, the entropy term sigma
/// (Eq. 20). Precondition for every function below: eta > 0 and sigma >= 0 (checked by
/// validate()).
struct EdpnTemperature {
  double eta = 0.25;   // inverse temperature of the smooth (KL) update; the twice-reaching table's 0.25
  double sigma = 0.04;  // weight of the causal entropy; the twice-reaching table's 0.04

  /// eta / (1 + sigma eta): the inverse temperature of the policy (Eq. 24) and the value (Eq. 25).
  double beta() const { return eta / (1.0 + sigma * eta); }
  /// 1 / (1 + sigma eta): the weight of the action gap P - V in Eqs. 23 and 26.
  double gap_weight() const { return 1.0 / (1.0 + sigma * eta); }
  /// Throws std::invalid_argument naming the bad weight unless eta > 0 and sigma >= 0 (finite).
  void validate() const;
};

/// Eq. 25: V(s) = (1 + sigma eta) / eta * log sum_a exp(eta / (1 + sigma eta) P(s,a)),
/// computed stably (the maximum is factored out). `preferences` is P(s, .), non-empty.
double edpn_value(std::span<const double> preferences, const EdpnTemperature& t);

/// Eq. 24: the softmax policy pi(.|s) into `policy` (same size as `preferences`).
void edpn_policy(std::span<const double> preferences, const EdpnTemperature& t, std::span<double> policy);

/// Eq. 26: the teaching signal y for one transition (s, a, s', r_s') from the target
/// network's preferences P-(s, .) and P-(s', .). `terminal` drops the bootstrap term
/// gamma V-(s') (the paper's tasks never set it: episodes are cut at T and bootstrap).
double edpn_teaching_signal(std::span<const double> target_preferences_s, int action, double reward,
                            std::span<const double> target_preferences_next, double discount, bool terminal,
                            const EdpnTemperature& t);

}  // namespace nuno::learner
