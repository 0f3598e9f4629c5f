#include "nuno/learner/environment.hpp"

#include <stdexcept>
#include <string>

namespace nuno::learner {

void Environment::reset(std::uint64_t seed) {
  do_reset(seed);
  started_ = true;
}

StepResult Environment::step(int action) {
  if (!started_) throw std::logic_error("Environment::step before reset(): call reset(seed) to start an episode");
  const int count = do_action_count();
  if (action < 0 || action >= count) {
    throw std::out_of_range("Environment::step: action " + std::to_string(action) + " is outside 0.." +
                            std::to_string(count - 1));
  }
  return do_step(action);
}

const Observation& Environment::observation() const { return do_observation(); }
bool Environment::is_goal() const { return do_is_goal(); }
double Environment::evaluation_reward() const { return do_evaluation_reward(); }

}  // namespace nuno::learner
