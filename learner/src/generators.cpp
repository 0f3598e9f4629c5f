#include "nuno/learner/generators.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "nuno/learner/runtime.hpp"
#include "nuno/learner/number_text.hpp"
#include "torch_nets.hpp"

namespace nuno::learner {
namespace {

constexpr int64_t kCheckpointVersion = 1;
constexpr int64_t kKindEdpn = 1, kKindDqn = 2, kKindDqfd = 3, kKindNac = 4;
constexpr std::size_t kInferenceChunk = 256;

const char* kind_name(int64_t kind) {
  switch (kind) {
    case kKindEdpn: return "EDPN";
    case kKindDqn: return "DQN";
    case kKindDqfd: return "DQfD";
    case kKindNac: return "NAC";
    default: return "unknown";
  }
}

void validate(const GeneratorSettings& s) {
  if (s.action_count < 1) {
    throw std::invalid_argument("generator action_count = " + std::to_string(s.action_count) + ": must be >= 1");
  }
  if (!(s.discount >= 0.0 && s.discount < 1.0)) {
    throw std::invalid_argument("generator discount = " + number_text(s.discount) + ": must be in [0, 1)");
  }
  s.optimiser.validate();
}

// A uniform double in [0, 1) from 53 random bits: the same on every standard library.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

void write_double(torch::serialize::OutputArchive& a, const std::string& key, double value) {
  a.write(key, torch::tensor({value}, torch::kDouble), /*is_buffer=*/true);
}

/// Refuses a checkpoint whose setting `key` (called `name`) differs from `expected`.
void check_double(torch::serialize::InputArchive& a, const std::string& key, const char* name, double expected,
                  const std::string& what) {
  torch::Tensor t;
  if (!a.try_read(key, t, true) || t.numel() != 1) {
    throw std::runtime_error(what + ": no '" + key + "' entry; is this checkpoint from this build?");
  }
  const double stored = t.item<double>();
  if (stored != expected) {
    throw std::runtime_error(what + ": checkpoint has " + name + " = " + number_text(stored) + ", this generator has " +
                             number_text(expected) + "; construct the generator with the checkpoint's settings");
  }
}

}  // namespace

void DqfdSettings::validate() const {
  if (!(std::isfinite(margin) && margin >= 0.0)) {
    throw std::invalid_argument("DQfD margin = " + number_text(margin) + ": must be finite and >= 0 (default 0.8, the DQfD paper's)");
  }
  if (!(std::isfinite(supervised_weight) && supervised_weight >= 0.0)) {
    throw std::invalid_argument("DQfD supervised_weight (lambda_E) = " + number_text(supervised_weight) +
                                ": must be finite and >= 0 (default 1)");
  }
  if (!(exploration_epsilon >= 0.0 && exploration_epsilon <= 1.0)) {
    throw std::invalid_argument("DQfD exploration_epsilon = " + number_text(exploration_epsilon) + ": must be in [0, 1]");
  }
}

void NacSettings::validate() const {
  if (!(std::isfinite(temperature) && temperature > 0.0)) {
    throw std::invalid_argument("NAC temperature (alpha) = " + number_text(temperature) + ": must be finite and > 0");
  }
}

struct Generator::Impl {
  Impl(const GeneratorSettings& s, int64_t kind_) : settings(s), kind(kind_) {
    validate(s);
    seed_torch(s.random_seed);
    online = detail::ValueNet(s.action_count);
    target = detail::ValueNet(s.action_count);
    for (auto& p : target->parameters()) p.set_requires_grad(false);
    detail::copy_weights(*online, *target);  // Algorithm 1: theta- = theta at initialisation
    optimiser = std::make_unique<detail::GravesRmsProp>(online->parameters(), s.optimiser);
  }
  virtual ~Impl() = default;

  /// pi(.|s) from the online network's outputs [n, A].
  virtual torch::Tensor policy_from_values(const torch::Tensor& values) const = 0;
  /// Teaching signal y [n] from the target network's outputs at s and s' (each [n, A]).
  virtual torch::Tensor targets(const torch::Tensor& target_s, const torch::Tensor& target_next,
                                const torch::Tensor& actions, const torch::Tensor& rewards,
                                const torch::Tensor& not_terminal) const = 0;
  virtual void save_extra(torch::serialize::OutputArchive&) const {}
  /// Refuses a checkpoint whose settings written by save_extra differ (kinds that check them).
  virtual void check_extra(torch::serialize::InputArchive&, const std::string& /*what*/) const {}
  /// The objective to descend and the loss to report, from the online outputs at s [n, A],
  /// the actions [n] and the teaching signals [n]. Default: the squared error (Eq. 27).
  virtual std::pair<torch::Tensor, torch::Tensor> update_objective(const torch::Tensor& online_s,
                                                                   const torch::Tensor& actions,
                                                                   const torch::Tensor& y) const {
    const auto loss = (y - online_s.gather(1, actions.unsqueeze(1)).squeeze(1)).pow(2).mean();  // Eq. 27, averaged
    return {loss, loss};
  }
  /// The factor on the network's outputs inside the softmax that cloning fits.
  virtual double cloning_scale() const { return 1.0; }

  /// Online outputs for states, in chunks, without gradients.
  torch::Tensor infer(ObservationRefs states) {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> parts;
    for (std::size_t first = 0; first < states.size(); first += kInferenceChunk) {
      const auto chunk = states.subspan(first, std::min(kInferenceChunk, states.size() - first));
      parts.push_back(online->forward(detail::to_input({chunk})));
    }
    return parts.size() == 1 ? parts.front() : torch::cat(parts);
  }

  void check(const TransitionBatch& b) const {
    const std::size_t n = b.states.size();
    if (n == 0) throw std::invalid_argument("generator update: the minibatch is empty");
    if (b.actions.size() != n || b.next_states.size() != n || b.rewards.size() != n ||
        (!b.terminal.empty() && b.terminal.size() != n)) {
      throw std::invalid_argument("generator update: states, actions, next_states, rewards (and terminal, if given) "
                                  "must have one length; got " + std::to_string(n) + ", " +
                                  std::to_string(b.actions.size()) + ", " + std::to_string(b.next_states.size()) + ", " +
                                  std::to_string(b.rewards.size()) + ", " + std::to_string(b.terminal.size()));
    }
    for (int a : b.actions) {
      if (a < 0 || a >= settings.action_count) {
        throw std::invalid_argument("generator update: action " + std::to_string(a) + " is outside 0.." +
                                    std::to_string(settings.action_count - 1));
      }
    }
  }

  /// y for the batch from theta- (no gradients), and the action index tensor.
  std::pair<torch::Tensor, torch::Tensor> batch_targets(const TransitionBatch& b) {
    torch::NoGradGuard no_grad;
    const auto n = static_cast<int64_t>(b.states.size());
    // s and s' through the target network in one pass.
    const auto both = target->forward(detail::to_input({b.states, b.next_states}));
    const auto actions = torch::from_blob(const_cast<int*>(b.actions.data()), {n}, torch::kInt).to(torch::kLong);
    const auto rewards = torch::from_blob(const_cast<float*>(b.rewards.data()), {n}, torch::kFloat);
    const auto not_terminal =
        b.terminal.empty()
            ? torch::ones({n}, torch::kFloat)
            : 1.0f - torch::from_blob(const_cast<std::uint8_t*>(b.terminal.data()), {n}, torch::kUInt8).ne(0).to(torch::kFloat);
    return {targets(both.narrow(0, 0, n), both.narrow(0, n, n), actions, rewards, not_terminal), actions};
  }

  GeneratorSettings settings;
  int64_t kind;
  detail::ValueNet online{nullptr}, target{nullptr};
  std::unique_ptr<detail::GravesRmsProp> optimiser;
};

namespace {

struct EdpnImpl final : Generator::Impl {
  EdpnImpl(const GeneratorSettings& s, const EdpnTemperature& t) : Impl(s, kKindEdpn), temperature(t) { t.validate(); }

  /// Eq. 25 on tensors: (1 / beta) logsumexp(beta P) over actions.
  torch::Tensor value(const torch::Tensor& preferences) const {
    const double beta = temperature.beta();
    return torch::logsumexp(preferences * beta, 1) / beta;
  }

  torch::Tensor policy_from_values(const torch::Tensor& preferences) const override {
    return torch::softmax(preferences * temperature.beta(), 1);  // Eq. 24
  }

  torch::Tensor targets(const torch::Tensor& target_s, const torch::Tensor& target_next, const torch::Tensor& actions,
                        const torch::Tensor& rewards, const torch::Tensor& not_terminal) const override {
    // Eq. 26: y = (P-(s,a) - V-(s)) / (1 + sigma eta) + r_s' + gamma V-(s')
    const auto p_sa = target_s.gather(1, actions.unsqueeze(1)).squeeze(1);
    const auto gap = p_sa - value(target_s);
    return gap * temperature.gap_weight() + rewards + not_terminal * value(target_next) * settings.discount;
  }

  double cloning_scale() const override { return temperature.beta(); }

  void save_extra(torch::serialize::OutputArchive& a) const override {
    a.write("nuno.eta", torch::tensor({temperature.eta}, torch::kDouble), true);
    a.write("nuno.sigma", torch::tensor({temperature.sigma}, torch::kDouble), true);
  }

  EdpnTemperature temperature;
};

/// DQN and DQfD: epsilon-greedy on Q, target r + gamma max_a' Q-(s', a').
struct EpsilonGreedyImpl : Generator::Impl {
  EpsilonGreedyImpl(const GeneratorSettings& s, int64_t kind_, double epsilon_, const char* name_)
      : Impl(s, kind_), name(name_) {
    set_epsilon(epsilon_);
  }

  void set_epsilon(double e) {
    if (!(e >= 0.0 && e <= 1.0)) {
      throw std::invalid_argument(std::string(name) + " exploration epsilon = " + number_text(e) + ": must be in [0, 1]");
    }
    epsilon = e;
  }

  torch::Tensor policy_from_values(const torch::Tensor& q) const override {
    // epsilon-greedy: epsilon / A everywhere plus 1 - epsilon on the first maximising action.
    const auto a = q.size(1);
    auto pi = torch::full_like(q, epsilon / static_cast<double>(a));
    pi.scatter_add_(1, q.argmax(1, /*keepdim=*/true), torch::full({q.size(0), 1}, 1.0 - epsilon, q.options()));
    return pi;
  }

  torch::Tensor targets(const torch::Tensor&, const torch::Tensor& target_next, const torch::Tensor&,
                        const torch::Tensor& rewards, const torch::Tensor& not_terminal) const override {
    return rewards + not_terminal * std::get<0>(target_next.max(1)) * settings.discount;  // r + gamma max_a' Q-(s', a')
  }

  const char* name;
  double epsilon = 0.1;
};

struct DqnImpl final : EpsilonGreedyImpl {
  DqnImpl(const GeneratorSettings& s, double epsilon_) : EpsilonGreedyImpl(s, kKindDqn, epsilon_, "DQN") {}
};

struct DqfdImpl final : EpsilonGreedyImpl {
  DqfdImpl(const GeneratorSettings& s, const DqfdSettings& d)
      : EpsilonGreedyImpl(s, kKindDqfd, (d.validate(), d.exploration_epsilon), "DQfD"), dqfd(d) {}

  void save_extra(torch::serialize::OutputArchive& a) const override {
    write_double(a, "nuno.dqfd.margin", dqfd.margin);
    write_double(a, "nuno.dqfd.supervised_weight", dqfd.supervised_weight);
  }
  void check_extra(torch::serialize::InputArchive& a, const std::string& what) const override {
    check_double(a, "nuno.dqfd.margin", "DQfD margin", dqfd.margin, what);
    check_double(a, "nuno.dqfd.supervised_weight", "DQfD supervised_weight", dqfd.supervised_weight, what);
  }

  DqfdSettings dqfd;
};

struct NacImpl final : Generator::Impl {
  NacImpl(const GeneratorSettings& s, const NacSettings& n) : Impl(s, kKindNac), nac((n.validate(), n)) {}

  double alpha() const { return nac.temperature; }
  /// V(s) = alpha logsumexp(Q(s, .) / alpha), [n].
  torch::Tensor value(const torch::Tensor& q) const { return torch::logsumexp(q / alpha(), 1) * alpha(); }

  torch::Tensor policy_from_values(const torch::Tensor& q) const override { return torch::softmax(q / alpha(), 1); }

  torch::Tensor targets(const torch::Tensor&, const torch::Tensor& target_next, const torch::Tensor&,
                        const torch::Tensor& rewards, const torch::Tensor& not_terminal) const override {
    return rewards + not_terminal * value(target_next) * settings.discount;  // Q^ = r + gamma V-(s')
  }

  std::pair<torch::Tensor, torch::Tensor> update_objective(const torch::Tensor& q, const torch::Tensor& actions,
                                                           const torch::Tensor& q_hat) const override {
    const auto q_sa = q.gather(1, actions.unsqueeze(1)).squeeze(1);
    const auto v = value(q);
    torch::Tensor td, v_hat;
    {
      torch::NoGradGuard no_grad;
      td = q_sa - q_hat;
      const auto log_pi = torch::log_softmax(q / alpha(), 1);
      const auto entropy = -(log_pi.exp() * log_pi).sum(1);
      v_hat = q_hat + entropy * alpha();  // V^(s) = Q^(s, a) + alpha H(pi(.|s))
    }
    // Gradient: (grad Q(s,a) - grad V(s)) (Q(s,a) - Q^) + grad V(s) (V(s) - V^(s)).
    const auto objective = (td * (q_sa - v) + 0.5 * (v - v_hat).pow(2)).mean();
    return {objective, td.pow(2).mean()};
  }

  double cloning_scale() const override { return 1.0 / alpha(); }

  void save_extra(torch::serialize::OutputArchive& a) const override {
    write_double(a, "nuno.nac.temperature", nac.temperature);
  }
  void check_extra(torch::serialize::InputArchive& a, const std::string& what) const override {
    check_double(a, "nuno.nac.temperature", "NAC temperature (alpha)", nac.temperature, what);
  }

  NacSettings nac;
};

}  // namespace

Generator::Generator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Generator::~Generator() = default;
Generator::Generator(Generator&&) noexcept = default;
Generator& Generator::operator=(Generator&&) noexcept = default;

detail::ValueNet detail::NetworkAccess::online(const Generator& generator) { return generator.impl_->online; }

int Generator::action_count() const { return impl_->settings.action_count; }
const GeneratorSettings& Generator::settings() const { return impl_->settings; }

void Generator::values(ObservationRefs states, std::span<float> out) const {
  const std::size_t need = states.size() * static_cast<std::size_t>(action_count());
  if (out.size() != need) {
    throw std::invalid_argument("Generator::values: output has " + std::to_string(out.size()) + " slots, needs " +
                                std::to_string(need));
  }
  if (states.empty()) return;
  const auto v = impl_->infer(states).contiguous();
  std::copy_n(v.data_ptr<float>(), need, out.data());
}

void Generator::policy(ObservationRefs states, std::span<float> out) const {
  const std::size_t need = states.size() * static_cast<std::size_t>(action_count());
  if (out.size() != need) {
    throw std::invalid_argument("Generator::policy: output has " + std::to_string(out.size()) + " slots, needs " +
                                std::to_string(need));
  }
  if (states.empty()) return;
  torch::NoGradGuard no_grad;
  const auto pi = impl_->policy_from_values(impl_->infer(states)).contiguous();
  std::copy_n(pi.data_ptr<float>(), need, out.data());
}

int Generator::sample_action(const Observation& observation, std::mt19937_64& rng) const {
  std::vector<float> pi(static_cast<std::size_t>(action_count()));
  const Observation* one[] = {&observation};
  policy(one, pi);
  // Inverse CDF; the last action takes any rounding remainder.
  double u = uniform01(rng), cumulative = 0.0;
  for (int a = 0; a + 1 < action_count(); ++a) {
    cumulative += pi[static_cast<std::size_t>(a)];
    if (u < cumulative) return a;
  }
  return action_count() - 1;
}

void Generator::teaching_signals(const TransitionBatch& batch, std::span<float> out) const {
  impl_->check(batch);
  if (out.size() != batch.states.size()) throw std::invalid_argument("Generator::teaching_signals: output size differs from the batch");
  const auto y = impl_->batch_targets(batch).first.contiguous();
  std::copy_n(y.data_ptr<float>(), out.size(), out.data());
}

GeneratorStep Generator::update(const TransitionBatch& batch) {
  auto& m = *impl_;
  m.check(batch);
  const auto [y, actions] = m.batch_targets(batch);
  m.optimiser->zero_grad();
  const auto [objective, loss] = m.update_objective(m.online->forward(detail::to_input({batch.states})), actions, y);
  objective.backward();
  m.optimiser->step();
  return {loss.item<double>(), y.mean().item<double>()};
}

GeneratorStep Generator::clone_update(ObservationRefs states, std::span<const int> actions) {
  auto& m = *impl_;
  if (states.empty() || states.size() != actions.size()) {
    throw std::invalid_argument("Generator::clone_update: need as many actions as states (> 0); got " +
                                std::to_string(states.size()) + " states, " + std::to_string(actions.size()) + " actions");
  }
  for (int a : actions) {
    if (a < 0 || a >= m.settings.action_count) {
      throw std::invalid_argument("Generator::clone_update: action " + std::to_string(a) + " is outside 0.." +
                                  std::to_string(m.settings.action_count - 1));
    }
  }
  const auto n = static_cast<int64_t>(states.size());
  const auto a = torch::from_blob(const_cast<int*>(actions.data()), {n}, torch::kInt).to(torch::kLong);
  m.optimiser->zero_grad();
  const auto logits = m.online->forward(detail::to_input({states})) * m.cloning_scale();
  const auto loss = -torch::log_softmax(logits, 1).gather(1, a.unsqueeze(1)).mean();
  loss.backward();
  m.optimiser->step();
  return {loss.item<double>(), 0.0};
}

void Generator::update_target() { detail::copy_weights(*impl_->online, *impl_->target); }

void Generator::save(const std::filesystem::path& path) const {
  const auto& m = *impl_;
  torch::serialize::OutputArchive a;
  detail::write_int(a, "nuno.version", kCheckpointVersion);
  detail::write_int(a, "nuno.kind", m.kind);
  detail::write_int(a, "nuno.action_count", m.settings.action_count);
  m.save_extra(a);
  torch::serialize::OutputArchive online, target;
  m.online->save(online);
  m.target->save(target);
  a.write("online", online);
  a.write("target", target);
  m.optimiser->save(a, "rmsprop");
  detail::save_archive(a, path.string(), "Generator::save");
}

void Generator::load(const std::filesystem::path& path) {
  auto& m = *impl_;
  torch::serialize::InputArchive a;
  detail::load_archive(a, path.string(), "Generator::load");
  const std::string what = "Generator::load(" + path.string() + ")";
  if (detail::read_int(a, "nuno.version", what) != kCheckpointVersion) {
    throw std::runtime_error(what + ": checkpoint version differs from this build's; retrain or use the matching build");
  }
  const int64_t kind = detail::read_int(a, "nuno.kind", what);
  const int64_t actions = detail::read_int(a, "nuno.action_count", what);
  if (kind != m.kind || actions != m.settings.action_count) {
    throw std::runtime_error(what + ": checkpoint is a " + kind_name(kind) + " generator with " + std::to_string(actions) +
                             " actions, this is a " + kind_name(m.kind) + " generator with " +
                             std::to_string(m.settings.action_count) + "; load it into a generator of the same kind and action count");
  }
  m.check_extra(a, what);
  try {
    torch::serialize::InputArchive online, target;
    a.read("online", online);
    a.read("target", target);
    m.online->load(online);
    m.target->load(target);
    m.optimiser->load(a, "rmsprop");
  } catch (const c10::Error& e) {
    throw std::runtime_error(what + ": checkpoint is incomplete or from another network shape (" +
                             e.what_without_backtrace() + ")");
  }
}

EdpnGenerator::EdpnGenerator(const GeneratorSettings& settings, const EdpnTemperature& temperature)
    : Generator(std::make_unique<EdpnImpl>(settings, temperature)) {}

const EdpnTemperature& EdpnGenerator::temperature() const { return static_cast<const EdpnImpl&>(*impl_).temperature; }

DqnGenerator::DqnGenerator(const GeneratorSettings& settings, double exploration_epsilon)
    : Generator(std::make_unique<DqnImpl>(settings, exploration_epsilon)) {}

void DqnGenerator::set_exploration_epsilon(double epsilon) { static_cast<DqnImpl&>(*impl_).set_epsilon(epsilon); }
double DqnGenerator::exploration_epsilon() const { return static_cast<const DqnImpl&>(*impl_).epsilon; }

DqfdGenerator::DqfdGenerator(const GeneratorSettings& settings, const DqfdSettings& dqfd)
    : Generator(std::make_unique<DqfdImpl>(settings, dqfd)) {}

const DqfdSettings& DqfdGenerator::dqfd_settings() const { return static_cast<const DqfdImpl&>(*impl_).dqfd; }

void DqfdGenerator::set_exploration_epsilon(double epsilon) {
  auto& m = static_cast<DqfdImpl&>(*impl_);
  m.set_epsilon(epsilon);
  m.dqfd.exploration_epsilon = epsilon;
}

double DqfdGenerator::exploration_epsilon() const { return static_cast<const DqfdImpl&>(*impl_).epsilon; }

DemonstrationStep DqfdGenerator::demonstration_update(const TransitionBatch& demonstration,
                                                      const TransitionBatch* generated) {
  auto& m = static_cast<DqfdImpl&>(*impl_);
  m.check(demonstration);
  if (generated != nullptr) m.check(*generated);
  const auto n_demo = static_cast<int64_t>(demonstration.states.size());
  auto [y, actions] = m.batch_targets(demonstration);
  const auto demo_actions = actions;
  if (generated != nullptr) {
    const auto [y_gen, a_gen] = m.batch_targets(*generated);
    y = torch::cat({y, y_gen});
    actions = torch::cat({actions, a_gen});
  }
  m.optimiser->zero_grad();
  // Demonstration and generated states through the online network in one pass.
  const auto q = generated != nullptr
                     ? m.online->forward(detail::to_input({demonstration.states, generated->states}))
                     : m.online->forward(detail::to_input({demonstration.states}));
  const auto td_loss = (y - q.gather(1, actions.unsqueeze(1)).squeeze(1)).pow(2).mean();  // J_DQ, 1-step
  // J_E = max_a [Q(s, a) + l(a_E, a)] - Q(s, a_E), l = margin off the demonstrated action.
  const auto q_demo = q.narrow(0, 0, n_demo);
  const auto margins = torch::full_like(q_demo, m.dqfd.margin).scatter_(1, demo_actions.unsqueeze(1), 0.0);
  const auto margin_loss =
      (std::get<0>((q_demo + margins).max(1)) - q_demo.gather(1, demo_actions.unsqueeze(1)).squeeze(1)).mean();
  const auto objective = td_loss + margin_loss * m.dqfd.supervised_weight;
  objective.backward();
  m.optimiser->step();
  return {td_loss.item<double>(), margin_loss.item<double>(), y.mean().item<double>()};
}

NacGenerator::NacGenerator(const GeneratorSettings& settings, const NacSettings& nac)
    : Generator(std::make_unique<NacImpl>(settings, nac)) {}

const NacSettings& NacGenerator::nac_settings() const { return static_cast<const NacImpl&>(*impl_).nac; }

}  // namespace nuno::learner
