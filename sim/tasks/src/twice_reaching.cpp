#include "nuno/sim/tasks/twice_reaching.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "raster.hpp"
#include "scripted_demonstrator.hpp"

namespace nuno::sim::tasks {
namespace {

// The image shows the square [-kHalfView, kHalfView]^2 of the base frame, x to the right,
// y up, the base in the centre.
constexpr double kHalfView = 1.1;
constexpr double kPixelsPerUnit = learner::kObservationWidth_px / (2.0 * kHalfView);

double to_row(double y) { return (kHalfView - y) * kPixelsPerUnit; }
double to_col(double x) { return (x + kHalfView) * kPixelsPerUnit; }

constexpr raster::Rgb kDark{25, 25, 30};         // background before the switch
constexpr raster::Rgb kLit{150, 150, 170};       // after it: the light is on
constexpr raster::Rgb kSwitchColour{230, 200, 0};
constexpr raster::Rgb kTargetColour{220, 30, 30};
constexpr raster::Rgb kBaseColour{120, 120, 120};
constexpr raster::Rgb kLink1Colour{40, 120, 230};
constexpr raster::Rgb kLink2Colour{40, 200, 230};
constexpr raster::Rgb kTipColour{20, 230, 60};
constexpr raster::Rgb kStepCountColour{255, 255, 255};
// The step count's digits: 6 x 10 px each (the 3 x 5 font at 2 px), 2 px from the corner.
constexpr int kStepCountScale_px = 2, kStepCountMargin_px = 2;

double distance(double x0, double y0, double x1, double y1) { return std::hypot(x1 - x0, y1 - y0); }

}  // namespace

void TwiceReachingSettings::validate() const {
  auto positive = [](const char* field, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("TwiceReaching setting ") + field + " = " + std::to_string(v) +
                                  ": must be a finite number > 0");
    }
  };
  positive("link1_length", link1_length);
  positive("link2_length", link2_length);
  positive("switch_radius", switch_radius);
  positive("goal_radius", goal_radius);
  positive("joint_limit_rad", joint_limit_rad);
  const double reach = link1_length + link2_length, inner = std::fabs(link1_length - link2_length);
  for (auto [name, x, y] : {std::tuple{"target", target_x, target_y}, std::tuple{"switch", switch_x, switch_y}}) {
    const double r = std::hypot(x, y);
    if (r > reach || r < inner) {
      throw std::invalid_argument(std::string("TwiceReaching ") + name + " at distance " + std::to_string(r) +
                                  " from the base is outside the arm's reach [" + std::to_string(inner) + ", " +
                                  std::to_string(reach) + "]; move it or change the link lengths");
    }
  }
  if (reach > kHalfView) {
    throw std::invalid_argument("TwiceReaching: links of total length " + std::to_string(reach) +
                                " do not fit the image (at most " + std::to_string(kHalfView) + ")");
  }
}

TwiceReaching::TwiceReaching(TwiceReachingSettings settings) : settings_(settings) {
  settings_.validate();
  const double base_radius = 2.0, target_radius = settings_.goal_radius * kPixelsPerUnit * 0.5;
  raster::fill(background_off_, kDark);
  raster::disc(background_off_, to_row(settings_.switch_y), to_col(settings_.switch_x), target_radius, kSwitchColour);
  raster::disc(background_off_, to_row(0), to_col(0), base_radius, kBaseColour);
  raster::fill(background_on_, kLit);
  raster::disc(background_on_, to_row(settings_.target_y), to_col(settings_.target_x), target_radius, kTargetColour);
  raster::disc(background_on_, to_row(0), to_col(0), base_radius, kBaseColour);
  render();
}

double TwiceReaching::tip_x() const {
  return settings_.link1_length * std::cos(q_[0]) + settings_.link2_length * std::cos(q_[0] + q_[1]);
}
double TwiceReaching::tip_y() const {
  return settings_.link1_length * std::sin(q_[0]) + settings_.link2_length * std::sin(q_[0] + q_[1]);
}

void TwiceReaching::do_reset(std::uint64_t) {
  q_ = {0.0, 0.0};  // the table: all angles 0 at the start; no randomness
  switched_ = false;
  step_count_ = 0;
  render();
}

learner::StepResult TwiceReaching::do_step(int action) {
  const auto joint = static_cast<std::size_t>(action / static_cast<int>(kIncrements.size()));
  const double increment = kIncrements[static_cast<std::size_t>(action) % kIncrements.size()];
  q_[joint] = std::clamp(q_[joint] + increment, -settings_.joint_limit_rad, settings_.joint_limit_rad);
  ++step_count_;
  if (!switched_ && distance(tip_x(), tip_y(), settings_.switch_x, settings_.switch_y) < settings_.switch_radius) {
    switched_ = true;
  }
  render();
  return {};
}

bool TwiceReaching::do_is_goal() const {
  return switched_ && distance(tip_x(), tip_y(), settings_.target_x, settings_.target_y) < settings_.goal_radius;
}

double TwiceReaching::do_evaluation_reward() const {
  const double x = tip_x(), y = tip_y();
  const double tx = switched_ ? settings_.target_x : settings_.switch_x;
  const double ty = switched_ ? settings_.target_y : settings_.switch_y;
  return -(std::fabs(tx - x) + std::fabs(ty - y)) + (do_is_goal() ? settings_.goal_bonus : 0.0);
}

void TwiceReaching::render() {
  image_ = switched_ ? background_on_ : background_off_;
  if (settings_.draw_step_count) {  // under the arm, which can sweep over the corner
    raster::number(image_, kStepCountMargin_px, kStepCountMargin_px, step_count_, kStepCountScale_px, kStepCountColour);
  }
  const double ex = settings_.link1_length * std::cos(q_[0]), ey = settings_.link1_length * std::sin(q_[0]);
  const double tx = tip_x(), ty = tip_y();
  raster::thick_line(image_, to_row(0), to_col(0), to_row(ey), to_col(ex), 1.6, kLink1Colour);
  raster::thick_line(image_, to_row(ey), to_col(ex), to_row(ty), to_col(tx), 1.6, kLink2Colour);
  raster::disc(image_, to_row(ty), to_col(tx), 2.2, kTipColour);
}

std::uint64_t TwiceReaching::state_key() const {
  // Joint angles as signed multiples of 0.0175 rad, offset to be non-negative (|q| <= pi
  // gives at most +-180), 10 bits each, and the switch bit.
  const auto lattice = [&](double q) { return static_cast<std::uint64_t>(std::lround(q / kIncrements[3]) + 512); };
  return lattice(q_[0]) | lattice(q_[1]) << 10 | static_cast<std::uint64_t>(switched_) << 20;
}

int TwiceReaching::scripted_action() const {
  // Inverse kinematics of the current target with the elbow bent positive.
  const double tx = switched_ ? settings_.target_x : settings_.switch_x;
  const double ty = switched_ ? settings_.target_y : settings_.switch_y;
  const double l1 = settings_.link1_length, l2 = settings_.link2_length;
  const double c2 = std::clamp((tx * tx + ty * ty - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0);
  const double q2 = std::acos(c2);
  const double q1 = std::atan2(ty, tx) - std::atan2(l2 * std::sin(q2), l1 + l2 * c2);
  const std::array<double, kJoints> error = {std::remainder(q1 - q_[0], 2 * M_PI), q2 - q_[1]};
  const int joint = std::fabs(error[0]) > std::fabs(error[1]) ? 0 : 1;
  std::size_t best = 2;
  for (std::size_t i = 0; i < kIncrements.size(); ++i) {
    if (std::fabs(error[static_cast<std::size_t>(joint)] - kIncrements[i]) <
        std::fabs(error[static_cast<std::size_t>(joint)] - kIncrements[best])) {
      best = i;
    }
  }
  return joint * static_cast<int>(kIncrements.size()) + static_cast<int>(best);
}

learner::Demonstrations twice_reaching_demonstrations(double mistake_probability, int count, int steps,
                                                      std::uint64_t seed, TwiceReachingSettings settings) {
  TwiceReaching env(settings);
  return record_scripted_demonstrations(env, mistake_probability, count, steps, seed, "twice_reaching_demonstrations");
}

}  // namespace nuno::sim::tasks
