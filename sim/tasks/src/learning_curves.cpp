// plot_learning_curves() and plot_goal_episodes(): the paper's simulation figures,
// normalised score against iteration per method, and how many of the generated episodes
// reach a goal state, drawn by learner::plot_curves.

#include <algorithm>
#include <cmath>
#include <functional>

#include "nuno/learner/curve_plot.hpp"
#include "nuno/sim/tasks/experiment.hpp"

namespace nuno::sim::tasks {
namespace {

// One series per method over its runs, y = value(run, row); a NaN y leaves the point out.
std::vector<learner::CurveSeries> series_of(const std::vector<RunCurve>& curves,
                                            const std::vector<learner::Method>& methods,
                                            const std::function<double(const RunCurve&, std::size_t)>& value) {
  std::vector<learner::CurveSeries> series;
  for (const auto method : methods) {
    learner::CurveSeries one{.label = learner::method_name(method), .runs = {}};
    for (const auto& c : curves) {
      if (c.method != method || c.scores.empty()) continue;
      auto& run = one.runs.emplace_back();
      for (std::size_t i = 0; i < c.scores.size(); ++i) run.emplace_back(c.iterations[i], value(c, i));
      // A run without a single value (goal columns from before they existed) is not one of the legend's runs.
      if (std::all_of(run.begin(), run.end(), [](const auto& point) { return std::isnan(point.second); }))
        one.runs.pop_back();
    }
    series.push_back(std::move(one));
  }
  return series;
}

}  // namespace

void plot_learning_curves(const std::vector<RunCurve>& curves, const std::vector<learner::Method>& methods,
                          const std::string& title, const std::filesystem::path& png) {
  learner::plot_curves(series_of(curves, methods, [](const RunCurve& c, std::size_t i) { return c.scores[i]; }),
                       {.title = title,
                        .x_label = "iteration",
                        .y_label = "normalised score",
                        .reference_lines = {{"random", 0.0}, {"demonstrations", 1.0}}},
                       png);
}

void plot_goal_episodes(const std::vector<RunCurve>& curves, const std::vector<learner::Method>& methods,
                        int episodes_per_iteration, const std::string& title, const std::filesystem::path& png) {
  const auto share = [episodes_per_iteration](const RunCurve& c, std::size_t i) {
    const bool known = i < c.goal_episodes.size() && c.goal_episodes[i] >= 0;
    return known ? c.goal_episodes[i] / static_cast<double>(episodes_per_iteration) : std::nan("");
  };
  learner::plot_curves(series_of(curves, methods, share),
                       {.title = title,
                        .x_label = "iteration",
                        .y_label = "share of episodes reaching a goal state",
                        .reference_lines = {}},
                       png);
}

}  // namespace nuno::sim::tasks
