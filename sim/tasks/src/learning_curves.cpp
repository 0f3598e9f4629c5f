// plot_learning_curves(): the paper's simulation figures, normalised score against
// iteration per method, drawn by learner::plot_curves.

#include "nuno/learner/curve_plot.hpp"
#include "nuno/sim/tasks/experiment.hpp"

namespace nuno::sim::tasks {

void plot_learning_curves(const std::vector<RunCurve>& curves, const std::vector<learner::Method>& methods,
                          const std::string& title, const std::filesystem::path& png) {
  std::vector<learner::CurveSeries> series;
  for (const auto method : methods) {
    learner::CurveSeries one{.label = learner::method_name(method), .runs = {}};
    for (const auto& c : curves) {
      if (c.method != method || c.scores.empty()) continue;
      auto& run = one.runs.emplace_back();
      for (std::size_t i = 0; i < c.scores.size(); ++i) run.emplace_back(c.iterations[i], c.scores[i]);
    }
    series.push_back(std::move(one));
  }
  learner::plot_curves(series,
                       {.title = title,
                        .x_label = "iteration",
                        .y_label = "normalised score",
                        .reference_lines = {{"random", 0.0}, {"demonstrations", 1.0}}},
                       png);
}

}  // namespace nuno::sim::tasks
