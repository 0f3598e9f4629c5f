#include "nuno/learner/edpn_math.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "nuno/learner/optimiser.hpp"
#include "nuno/learner/number_text.hpp"

namespace nuno::learner {

void EdpnTemperature::validate() const {
  if (!(eta > 0.0) || !std::isfinite(eta)) {
    throw std::invalid_argument("EDPN eta = " + number_text(eta) + ": must be a finite number > 0");
  }
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) {
    throw std::invalid_argument("EDPN sigma = " + number_text(sigma) + ": must be a finite number >= 0");
  }
}

void RmsPropSettings::validate() const {
  auto fail = [](const char* field, double value, const char* rule) {
    throw std::invalid_argument(std::string("RMSProp ") + field + " = " + number_text(value) + ": must be " + rule);
  };
  if (!(learning_rate > 0.0)) fail("learning_rate", learning_rate, "> 0");
  if (!(decay >= 0.0 && decay < 1.0)) fail("decay", decay, "in [0, 1)");
  if (!(momentum >= 0.0 && momentum < 1.0)) fail("momentum", momentum, "in [0, 1)");
  if (!(epsilon > 0.0)) fail("epsilon", epsilon, "> 0");
}

double edpn_value(std::span<const double> preferences, const EdpnTemperature& t) {
  const double beta = t.beta();
  const double top = *std::max_element(preferences.begin(), preferences.end());
  double sum = 0.0;
  for (double p : preferences) sum += std::exp(beta * (p - top));
  return top + std::log(sum) / beta;  // (1/beta) log sum exp(beta P), max factored out
}

void edpn_policy(std::span<const double> preferences, const EdpnTemperature& t, std::span<double> policy) {
  const double beta = t.beta();
  const double top = *std::max_element(preferences.begin(), preferences.end());
  double sum = 0.0;
  for (std::size_t a = 0; a < preferences.size(); ++a) sum += policy[a] = std::exp(beta * (preferences[a] - top));
  for (double& p : policy) p /= sum;
}

double edpn_teaching_signal(std::span<const double> target_preferences_s, int action, double reward,
                            std::span<const double> target_preferences_next, double discount, bool terminal,
                            const EdpnTemperature& t) {
  const double gap = target_preferences_s[static_cast<std::size_t>(action)] - edpn_value(target_preferences_s, t);
  const double bootstrap = terminal ? 0.0 : discount * edpn_value(target_preferences_next, t);
  return t.gap_weight() * gap + reward + bootstrap;
}

}  // namespace nuno::learner
