#include "nuno/learner/discriminators.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <torch/autograd.h>
#include <torch/nn/functional/activation.h>
#include <torch/nn/functional/padding.h>

#include "nuno/learner/runtime.hpp"
#include "nuno/learner/number_text.hpp"
#include "torch_nets.hpp"

namespace nuno::learner {
namespace {

constexpr int64_t kCheckpointVersion = 1;
constexpr std::size_t kInferenceChunk = 256;  // states per forward pass in logits()/rewards()

double share(const torch::Tensor& condition) { return condition.to(torch::kFloat).mean().item<double>(); }

// D_D(s,a) inputs: `actions` one per state, each in [0, count); names the span in the error.
void check_actions(const std::string& where, const char* actions_name, std::span<const int> actions,
                   const char* states_name, std::size_t states, int count) {
  if (actions.size() != states) {
    throw std::invalid_argument(where + ": " + actions_name + " has " + std::to_string(actions.size()) +
                                " actions for " + std::to_string(states) + " " + states_name +
                                "; D_D(s,a) needs one action per state");
  }
  for (std::size_t i = 0; i < actions.size(); ++i) {
    if (actions[i] < 0 || actions[i] >= count) {
      throw std::invalid_argument(where + ": " + actions_name + "[" + std::to_string(i) + "] = " +
                                  std::to_string(actions[i]) + " is outside [0, " + std::to_string(count) +
                                  ") (DiscriminatorSettings::demonstration_action_count)");
    }
  }
}

// Appends `actions` to `out` as gather indices.
void append_indices(std::span<const int> actions, std::vector<int64_t>& out) {
  out.insert(out.end(), actions.begin(), actions.end());
}

std::string describe_demonstration(int action_count) {
  return action_count > 0 ? "D_D(s,a) over " + std::to_string(action_count) + " actions" : std::string("D_D(s)");
}

// splitmix64's finaliser: a well-mixed 64-bit value of `x`.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// DiscriminatorSettings::input_shift_px: each image of `images` [n, 3, h, w] moved by up to
// `px` pixels in x and y, the border repeated; the offsets of image i follow from `key` and i.
torch::Tensor shifted(const torch::Tensor& images, int px, std::uint64_t key) {
  namespace F = torch::nn::functional;
  const auto padded = F::pad(images, F::PadFuncOptions({px, px, px, px}).mode(torch::kReplicate));
  const int64_t h = images.size(2), w = images.size(3);
  const auto span = static_cast<std::uint64_t>(2 * px + 1);
  std::vector<torch::Tensor> out;
  out.reserve(static_cast<std::size_t>(images.size(0)));
  for (int64_t i = 0; i < images.size(0); ++i) {
    const std::uint64_t r = mix(key ^ mix(static_cast<std::uint64_t>(i)));
    out.push_back(padded[i]
                      .narrow(1, static_cast<int64_t>(r % span), h)
                      .narrow(2, static_cast<int64_t>((r >> 32) % span), w));
  }
  return torch::stack(out);
}

// Metadata added after version 1 checkpoints existed: absent means `absent`.
int64_t read_int_or(torch::serialize::InputArchive& archive, const std::string& key, int64_t absent) {
  torch::Tensor t;
  if (!archive.try_read(key, t, /*is_buffer=*/true)) return absent;
  return t.item<int64_t>();
}

}  // namespace

const char* penalised_discriminators_name(PenalisedDiscriminators on) {
  switch (on) {
    case PenalisedDiscriminators::kBoth: return "both";
    case PenalisedDiscriminators::kDemonstration: return "demonstration";
    case PenalisedDiscriminators::kGoal: return "goal";
  }
  return "?";
}

PenalisedDiscriminators parse_penalised_discriminators(const std::string& name) {
  for (auto on : {PenalisedDiscriminators::kBoth, PenalisedDiscriminators::kDemonstration, PenalisedDiscriminators::kGoal}) {
    if (name == penalised_discriminators_name(on)) return on;
  }
  throw std::invalid_argument("penalised discriminators '" + name + "' are unknown; use both, demonstration or goal");
}

struct Discriminators::Impl {
  explicit Impl(const DiscriminatorSettings& s) : settings(s) {
    if (!s.demonstration && !s.goal) throw std::invalid_argument("Discriminators: enable D_D, D_G or both");
    if (s.demonstration_action_count < 0) {
      throw std::invalid_argument("Discriminators: DiscriminatorSettings::demonstration_action_count is " +
                                  std::to_string(s.demonstration_action_count) +
                                  "; use 0 for D_D(s) or the generator's action count for D_D(s,a)");
    }
    if (s.demonstration_action_count > 0 && !s.demonstration) {
      throw std::invalid_argument("Discriminators: DiscriminatorSettings::demonstration_action_count is " +
                                  std::to_string(s.demonstration_action_count) +
                                  " but demonstration is false; D_D(s,a) needs D_D: set demonstration = true or "
                                  "demonstration_action_count = 0");
    }
    if (s.input_shift_px < 0 || s.input_shift_px > DiscriminatorSettings::kMaxInputShift_px) {
      throw std::invalid_argument("Discriminators: DiscriminatorSettings::input_shift_px is " +
                                  std::to_string(s.input_shift_px) + "; use 0 (the paper: no shift) to " +
                                  std::to_string(DiscriminatorSettings::kMaxInputShift_px) + " pixels");
    }
    if (!(s.gradient_penalty >= 0.0 && s.gradient_penalty <= DiscriminatorSettings::kMaxGradientPenalty)) {
      throw std::invalid_argument("Discriminators: DiscriminatorSettings::gradient_penalty is " +
                                  number_text(s.gradient_penalty) + "; use 0 (the paper: none) or a weight up to " +
                                  number_text(DiscriminatorSettings::kMaxGradientPenalty));
    }
    s.optimiser.validate();
    seed_torch(s.random_seed);
    // Shared trunk only matters when both exist; a lone discriminator has its own.
    const bool shared = s.shared_conv && s.demonstration && s.goal;
    if (s.demonstration) {
      conv_d = detail::ConvTrunk();
      head_d = detail::Head(s.demonstration_action_count > 0 ? s.demonstration_action_count : 1);
    }
    if (s.goal) {
      conv_g = shared ? conv_d : detail::ConvTrunk();
      head_g = detail::Head(1);
    }
    std::vector<torch::Tensor> params;
    auto add = [&](const torch::nn::Module& m) {
      for (const auto& p : m.parameters()) params.push_back(p);
    };
    if (conv_d) add(*conv_d);
    if (conv_g && !shared) add(*conv_g);
    if (head_d) add(*head_d);
    if (head_g) add(*head_g);
    optimiser = std::make_unique<detail::GravesRmsProp>(params, s.optimiser);
  }

  bool shared() const { return conv_d && conv_g && conv_d.ptr() == conv_g.ptr(); }
  int action_count() const { return settings.demonstration_action_count; }  // > 0: D_D(s,a)

  // D_D's logits of trunk `features`: the single output for D_D(s), the output at
  // `actions` (one per row) for D_D(s,a).
  torch::Tensor demonstration_logits(const torch::Tensor& features, const torch::Tensor& actions) {
    const auto out = head_d->forward(features);
    if (action_count() == 0) return out.squeeze(1);
    return out.gather(1, actions.unsqueeze(1)).squeeze(1);
  }

  void archive_modules(torch::serialize::OutputArchive& a) const {
    auto put = [&](const char* key, const auto& module) {
      if (!module) return;
      torch::serialize::OutputArchive sub;
      module->save(sub);
      a.write(key, sub);
    };
    put("conv_d", conv_d);
    if (!shared()) put("conv_g", conv_g);
    put("head_d", head_d);
    put("head_g", head_g);
  }

  void restore_modules(torch::serialize::InputArchive& a) {
    auto get = [&](const char* key, auto& module) {
      if (!module) return;
      torch::serialize::InputArchive sub;
      a.read(key, sub);
      module->load(sub);
    };
    get("conv_d", conv_d);
    if (!shared()) get("conv_g", conv_g);
    get("head_d", head_d);
    get("head_g", head_g);
  }

  DiscriminatorSettings settings;
  detail::ConvTrunk conv_d{nullptr}, conv_g{nullptr};  // the same module when shared
  detail::Head head_d{nullptr}, head_g{nullptr};
  std::unique_ptr<detail::GravesRmsProp> optimiser;
  std::vector<int64_t> action_staging;  // gather indices for D_D(s,a)
  int64_t updates = 0;  // update() calls so far (checkpointed): the input shifts' and the penalty's counter
};

Discriminators::Discriminators(const DiscriminatorSettings& settings) : impl_(std::make_unique<Impl>(settings)) {}
Discriminators::~Discriminators() = default;
Discriminators::Discriminators(Discriminators&&) noexcept = default;
Discriminators& Discriminators::operator=(Discriminators&&) noexcept = default;

const DiscriminatorSettings& Discriminators::settings() const { return impl_->settings; }

std::pair<detail::ConvTrunk, detail::Head> detail::NetworkAccess::discriminator(const Discriminators& discriminators,
                                                                                bool goal) {
  const auto& m = *discriminators.impl_;
  return goal ? std::pair{m.conv_g, m.head_g} : std::pair{m.conv_d, m.head_d};
}

DiscriminatorStep Discriminators::update(ObservationRefs generated, ObservationRefs demonstration, ObservationRefs goal) {
  if (impl_->head_d && impl_->action_count() > 0) {
    throw std::invalid_argument(
        "Discriminators::update: D_D(s,a) needs the generated and demonstration actions; call "
        "update(DiscriminatorBatch) with generated_states, generated_actions, demonstration_actions");
  }
  return update(DiscriminatorBatch{
      .generated_next_states = generated, .demonstration_states = demonstration, .goal_states = goal});
}

DiscriminatorStep Discriminators::update(const DiscriminatorBatch& batch) {
  auto& m = *impl_;
  const bool use_d = static_cast<bool>(m.head_d), use_g = static_cast<bool>(m.head_g);
  const bool pairs = use_d && m.action_count() > 0;  // D_D(s,a)
  const std::string where = "Discriminators::update";
  // D_D(s) and D_G both see s'; D_D(s,a) sees (s, a).
  ObservationRefs generated = batch.generated_next_states;
  ObservationRefs generated_d = pairs ? batch.generated_states : generated;
  ObservationRefs demonstration = batch.demonstration_states;
  ObservationRefs goal = batch.goal_states;
  if (pairs) {
    if (generated_d.empty()) {
      throw std::invalid_argument(where + ": generated_states is empty; D_D(s,a) needs the generated pairs (s, a)");
    }
    check_actions(where, "generated_actions", batch.generated_actions, "generated_states", generated_d.size(),
                  m.action_count());
  }
  if ((!pairs || use_g) && generated.empty()) {
    throw std::invalid_argument(where + ": the generated minibatch (generated_next_states) is empty");
  }
  if (use_d && demonstration.empty()) throw std::invalid_argument(where + ": the demonstration minibatch is empty");
  if (pairs) {
    check_actions(where, "demonstration_actions", batch.demonstration_actions, "demonstration_states",
                  demonstration.size(), m.action_count());
  }
  if (use_g && goal.empty()) throw std::invalid_argument(where + ": the goal minibatch is empty");
  if (!use_d) demonstration = {};
  if (!use_g) goal = {};

  torch::Tensor actions;  // D_D(s,a): [generated | demonstration] actions as gather indices
  if (pairs) {
    m.action_staging.clear();
    append_indices(batch.generated_actions, m.action_staging);
    append_indices(batch.demonstration_actions, m.action_staging);
    actions = torch::from_blob(m.action_staging.data(), {static_cast<int64_t>(m.action_staging.size())}, torch::kInt64);
  }

  const auto n_gen = static_cast<int64_t>(generated.size());
  const auto n_gen_d = static_cast<int64_t>(generated_d.size());
  const auto n_demo = static_cast<int64_t>(demonstration.size());
  const auto n_goal = static_cast<int64_t>(goal.size());
  // The minibatches as network input, shifted when the settings ask for it (a key per call).
  std::uint64_t inputs = 0;
  const auto input = [&](std::initializer_list<ObservationRefs> groups) {
    auto x = detail::to_input(groups);
    if (m.settings.input_shift_px == 0) return x;
    const std::uint64_t key = mix(m.settings.random_seed) ^ mix(static_cast<std::uint64_t>(m.updates) * 4 + inputs++);
    return shifted(x, m.settings.input_shift_px, key);
  };
  ++m.updates;
  m.optimiser->zero_grad();
  torch::Tensor gen_d, demo_d, gen_g, goal_g;  // logits
  if (m.shared() && pairs) {
    // One pass of the shared conv layers over [generated s | demonstration | generated s' | goal].
    const auto features = m.conv_d->forward(input({generated_d, demonstration, generated, goal}));
    const auto logit_d = m.demonstration_logits(features.narrow(0, 0, n_gen_d + n_demo), actions);
    gen_d = logit_d.narrow(0, 0, n_gen_d);
    demo_d = logit_d.narrow(0, n_gen_d, n_demo);
    const auto logit_g = m.head_g->forward(features.narrow(0, n_gen_d + n_demo, n_gen + n_goal)).squeeze(1);
    gen_g = logit_g.narrow(0, 0, n_gen);
    goal_g = logit_g.narrow(0, n_gen, n_goal);
  } else if (m.shared()) {
    // One pass of the shared conv layers over [generated | demonstration | goal].
    const auto features = m.conv_d->forward(input({generated, demonstration, goal}));
    const auto f_gen = features.narrow(0, 0, n_gen);
    const auto logit_d = m.head_d->forward(features.narrow(0, 0, n_gen + n_demo)).squeeze(1);
    gen_d = logit_d.narrow(0, 0, n_gen);
    demo_d = logit_d.narrow(0, n_gen, n_demo);
    const auto logit_g = m.head_g->forward(torch::cat({f_gen, features.narrow(0, n_gen + n_demo, n_goal)})).squeeze(1);
    gen_g = logit_g.narrow(0, 0, n_gen);
    goal_g = logit_g.narrow(0, n_gen, n_goal);
  } else {
    if (use_d) {
      const auto logit = m.demonstration_logits(m.conv_d->forward(input({generated_d, demonstration})), actions);
      gen_d = logit.narrow(0, 0, n_gen_d);
      demo_d = logit.narrow(0, n_gen_d, n_demo);
    }
    if (use_g) {
      const auto logit = m.head_g->forward(m.conv_g->forward(input({generated, goal}))).squeeze(1);
      gen_g = logit.narrow(0, 0, n_gen);
      goal_g = logit.narrow(0, n_gen, n_goal);
    }
  }

  // -log(1 - D) = softplus(x) on generated states (label 0), -log D = softplus(-x) on
  // demonstration / goal states (label 1); each expectation of Eqs. 16-17 is a batch mean.
  namespace F = torch::nn::functional;
  DiscriminatorStep step;
  torch::Tensor loss = torch::zeros({}, torch::kFloat);
  if (use_d) {
    const auto j_d = F::softplus(gen_d).mean() + F::softplus(-demo_d).mean();  // Eq. 16
    loss = loss + j_d;
    step.demonstration_loss = j_d.item<double>();
    step.demonstration_accuracy = share(demo_d.detach() > 0);
    step.demonstration_generated_accuracy = share(gen_d.detach() < 0);
  }
  if (use_g) {
    const auto j_g = F::softplus(gen_g).mean() + F::softplus(-goal_g).mean();  // Eq. 17
    loss = loss + j_g;
    step.goal_loss = j_g.item<double>();
    step.goal_accuracy = share(goal_g.detach() > 0);
    step.goal_generated_accuracy = share(gen_g.detach() < 0);
  }
  // D_D(s, a) takes no penalty (its input is a pair, not an image between two images).
  const auto on = m.settings.gradient_penalty_on;
  const bool penalise_d = use_d && !pairs && on != PenalisedDiscriminators::kGoal;
  const bool penalise_g = use_g && on != PenalisedDiscriminators::kDemonstration;
  if (m.settings.gradient_penalty > 0 && (penalise_d || penalise_g)) {
    // Points between generated (label 0) and labelled (label 1) states, the same weights for
    // both discriminators; the image's gradient kept in the graph (create_graph) so that the
    // penalty's own gradient reaches the weights. With input shifts on, input() shifts these
    // images afresh, not as the loss above saw them: the segments are as random either way.
    const std::uint64_t key = mix(m.settings.random_seed ^ 0x6770ULL) ^ mix(static_cast<std::uint64_t>(m.updates));
    const auto squared_slope = [&](const torch::Tensor& fake, const torch::Tensor& real, detail::ConvTrunk& conv,
                                   detail::Head& head) {
      const int64_t n = std::min(fake.size(0), real.size(0));
      std::vector<float> weights(static_cast<std::size_t>(n));
      for (int64_t i = 0; i < n; ++i)
        weights[static_cast<std::size_t>(i)] =
            static_cast<float>(mix(key ^ mix(static_cast<std::uint64_t>(i))) >> 40) * 0x1.0p-24f;
      const auto t = torch::from_blob(weights.data(), {n, 1, 1, 1}, torch::kFloat);
      const auto x = (t * real.narrow(0, 0, n) + (1 - t) * fake.narrow(0, 0, n)).detach().requires_grad_(true);
      const auto logit = head->forward(conv->forward(x)).squeeze(1);
      const auto slope = torch::autograd::grad({logit.sum()}, {x}, {}, /*retain_graph=*/true, /*create_graph=*/true)[0];
      return slope.flatten(1).pow(2).sum(1).mean();
    };
    const auto fake = input({generated});
    if (penalise_d) loss = loss + m.settings.gradient_penalty * squared_slope(fake, input({demonstration}), m.conv_d, m.head_d);
    if (penalise_g) loss = loss + m.settings.gradient_penalty * squared_slope(fake, input({goal}), m.conv_g, m.head_g);
  }
  loss.backward();  // Algorithm 1: one gradient step on J_D + J_G (and the penalty, when set)
  m.optimiser->step();
  return step;
}

void Discriminators::logits(ObservationRefs states, std::span<float> demonstration_logits,
                            std::span<float> goal_logits) const {
  logits(states, {}, demonstration_logits, goal_logits);
}

void Discriminators::logits(ObservationRefs states, std::span<const int> actions, std::span<float> demonstration_logits,
                            std::span<float> goal_logits) const {
  auto& m = *impl_;
  auto check = [&](std::span<float> out, bool exists, const char* name) {
    if (out.empty()) return false;
    if (!exists) throw std::logic_error(std::string("Discriminators::logits: ") + name + " is not enabled");
    if (out.size() != states.size()) {
      throw std::invalid_argument(std::string("Discriminators::logits: ") + name + " output has " +
                                  std::to_string(out.size()) + " slots for " + std::to_string(states.size()) + " states");
    }
    return true;
  };
  const bool want_d = check(demonstration_logits, static_cast<bool>(m.head_d), "D_D");
  const bool want_g = check(goal_logits, static_cast<bool>(m.head_g), "D_G");
  const bool pairs = want_d && m.action_count() > 0;
  if (pairs) check_actions("Discriminators::logits", "actions", actions, "states", states.size(), m.action_count());
  torch::NoGradGuard no_grad;
  for (std::size_t first = 0; first < states.size(); first += kInferenceChunk) {
    const auto chunk = states.subspan(first, std::min(kInferenceChunk, states.size() - first));
    const auto input = detail::to_input({chunk});
    torch::Tensor features_d, features_g;
    if (want_d) features_d = m.conv_d->forward(input);
    if (want_g) features_g = (m.shared() && want_d) ? features_d : m.conv_g->forward(input);
    if (want_d) {
      torch::Tensor chunk_actions;
      if (pairs) {
        m.action_staging.assign(actions.begin() + first, actions.begin() + first + chunk.size());
        chunk_actions = torch::from_blob(m.action_staging.data(), {static_cast<int64_t>(chunk.size())}, torch::kInt64);
      }
      const auto x = m.demonstration_logits(features_d, chunk_actions).contiguous();
      std::copy_n(x.data_ptr<float>(), chunk.size(), demonstration_logits.data() + first);
    }
    if (want_g) {
      const auto x = m.head_g->forward(features_g).squeeze(1).contiguous();
      std::copy_n(x.data_ptr<float>(), chunk.size(), goal_logits.data() + first);
    }
  }
}

void Discriminators::rewards(ObservationRefs next_states, std::span<float> rewards) const {
  if (impl_->head_d && impl_->action_count() > 0) {
    throw std::invalid_argument(
        "Discriminators::rewards: D_D(s,a) scores the pair (s, a) that led to each next state; call "
        "rewards(states, actions, next_states, rewards)");
  }
  this->rewards({}, {}, next_states, rewards);
}

void Discriminators::rewards(ObservationRefs states, std::span<const int> actions, ObservationRefs next_states,
                             std::span<float> rewards) const {
  if (rewards.size() != next_states.size()) {
    throw std::invalid_argument("Discriminators::rewards: " + std::to_string(rewards.size()) + " slots for " +
                                std::to_string(next_states.size()) + " states");
  }
  const bool pairs = impl_->head_d && impl_->action_count() > 0;
  if (pairs && states.size() != next_states.size()) {
    throw std::invalid_argument("Discriminators::rewards: " + std::to_string(states.size()) + " states for " +
                                std::to_string(next_states.size()) +
                                " next states; D_D(s,a) needs the state s of every transition (s, a, s')");
  }
  if (pairs) {
    check_actions("Discriminators::rewards", "actions", actions, "states", states.size(), impl_->action_count());
  }
  std::vector<float> d(impl_->head_d ? next_states.size() : 0), g(impl_->head_g ? next_states.size() : 0);
  if (pairs) {
    logits(states, actions, d, {});  // x_D(s, a)
    if (!g.empty()) logits(next_states, {}, g);  // x_G(s')
  } else {
    logits(next_states, d, g);
  }
  rewards_from_logits(d, g, rewards);  // Eq. 19
}

void Discriminators::save(const std::filesystem::path& path) const {
  const auto& m = *impl_;
  torch::serialize::OutputArchive a;
  detail::write_int(a, "nuno.version", kCheckpointVersion);
  detail::write_int(a, "nuno.demonstration", m.settings.demonstration);
  detail::write_int(a, "nuno.goal", m.settings.goal);
  detail::write_int(a, "nuno.shared_conv", m.shared());
  detail::write_int(a, "nuno.demonstration_actions", m.action_count());
  detail::write_int(a, "nuno.updates", m.updates);
  m.archive_modules(a);
  m.optimiser->save(a, "rmsprop");
  detail::save_archive(a, path.string(), "Discriminators::save");
}

void Discriminators::load(const std::filesystem::path& path) {
  auto& m = *impl_;
  torch::serialize::InputArchive a;
  detail::load_archive(a, path.string(), "Discriminators::load");
  const std::string what = "Discriminators::load(" + path.string() + ")";
  if (detail::read_int(a, "nuno.version", what) != kCheckpointVersion) {
    throw std::runtime_error(what + ": checkpoint version differs from this build's; retrain or use the matching build");
  }
  const bool d = detail::read_int(a, "nuno.demonstration", what), g = detail::read_int(a, "nuno.goal", what);
  const bool shared = detail::read_int(a, "nuno.shared_conv", what);
  if (d != m.settings.demonstration || g != m.settings.goal || shared != m.shared()) {
    auto describe = [](bool d, bool g, bool s) {
      return std::string(d ? "D_D" : "") + (d && g ? (s ? "+D_G (shared conv)" : "+D_G") : (g ? "D_G" : ""));
    };
    throw std::runtime_error(what + ": checkpoint holds " + describe(d, g, shared) + " but these discriminators are " +
                             describe(m.settings.demonstration, m.settings.goal, m.shared()) +
                             "; construct them with the settings the checkpoint was saved with");
  }
  const auto actions = read_int_or(a, "nuno.demonstration_actions", 0);
  if (d && actions != m.action_count()) {
    throw std::runtime_error(what + ": checkpoint's D_D is " + describe_demonstration(static_cast<int>(actions)) +
                             " but these discriminators' is " + describe_demonstration(m.action_count()) +
                             "; construct them with demonstration_action_count = " + std::to_string(actions));
  }
  try {
    m.restore_modules(a);
    m.optimiser->load(a, "rmsprop");
    m.updates = read_int_or(a, "nuno.updates", 0);  // checkpoints from before it: 0
  } catch (const c10::Error& e) {
    throw std::runtime_error(what + ": checkpoint is incomplete or from another network shape (" +
                             e.what_without_backtrace() + ")");
  }
}

void rewards_from_logits(std::span<const float> demonstration_logits, std::span<const float> goal_logits,
                         std::span<float> rewards) {
  if ((!demonstration_logits.empty() && demonstration_logits.size() != rewards.size()) ||
      (!goal_logits.empty() && goal_logits.size() != rewards.size())) {
    throw std::invalid_argument("rewards_from_logits: logit and reward spans differ in length");
  }
  torch::NoGradGuard no_grad;
  const auto n = static_cast<int64_t>(rewards.size());
  auto out = torch::from_blob(rewards.data(), {n}, torch::kFloat);
  out.zero_();
  // softplus(x) = -log(1 - sigmoid(x)); torch's softplus returns x itself above x = 20,
  // where log1p(exp(-x)) < 2.1e-9, below float resolution for such x.
  namespace F = torch::nn::functional;
  for (auto logits : {demonstration_logits, goal_logits}) {
    if (logits.empty()) continue;
    const auto x = torch::from_blob(const_cast<float*>(logits.data()), {n}, torch::kFloat);
    out.add_(F::softplus(x));
  }
}

}  // namespace nuno::learner
