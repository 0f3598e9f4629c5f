#pragma once
// Learning curves as a PNG in the paper's figure style (OpenCV drawing, no torch): per
// series the mean over its runs at each x and a band of +- one standard deviation, dashed
// named reference lines, a legend with the run counts. nuno-experiment draws normalised
// scores against iterations with it, nuno train success rates against samples.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace nuno::learner {

/// One line of the plot: its runs' points (x, y); the mean and band at an x are over the
/// runs that have a finite y at exactly that x.
struct CurveSeries {
  std::string label;  // the legend shows it with the number of runs
  std::vector<std::vector<std::pair<double, double>>> runs;
};

struct CurvePlot {
  std::string title, x_label, y_label;
  std::vector<std::pair<std::string, double>> reference_lines;  // dashed, named at their left end, under the curves
  double y_min = 0, y_max = 1;  // always in view, however the curves lie
};

/// Draws `series` (one colour each, in order) into `png`, replacing it whole
/// (write_file_whole). Throws std::runtime_error naming the file it cannot write.
void plot_curves(const std::vector<CurveSeries>& series, const CurvePlot& plot, const std::filesystem::path& png);

}  // namespace nuno::learner
