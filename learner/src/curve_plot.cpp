// plot_curves(): the paper's figure style with OpenCV drawing.

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string_view>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nuno/learner/curve_plot.hpp"
#include "nuno/learner/files.hpp"

namespace nuno::learner {
namespace {

constexpr int kWidth = 1200, kHeight = 640;
constexpr int kLeft = 90, kRight = 390, kTop = 50, kBottom = 70;  // margins around the plot area
const cv::Scalar kBlack(0, 0, 0), kGrey(160, 160, 160), kLight(225, 225, 225);

// Distinct colours (BGR), one per series in order.
const cv::Scalar kPalette[] = {{40, 40, 214},  {180, 119, 31}, {44, 160, 44},   {14, 127, 255},
                               {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {34, 189, 188}};

// A tick step of 1, 2 or 5 times a power of ten giving about `count` ticks over `span`.
double tick_step(double span, int count) {
  const double raw = span / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * power >= raw) return m * power;
  return 10 * power;
}

std::string tick_label(double v, double step) {
  char text[32];
  if (step >= 1) std::snprintf(text, sizeof text, "%.0f", v);
  else if (step >= 0.1) std::snprintf(text, sizeof text, "%.1f", v);
  else std::snprintf(text, sizeof text, "%.2f", v);
  return text;
}

struct Band {
  std::vector<double> x;
  std::vector<double> mean, std;
};

// Per x the mean and sample standard deviation over the series' runs that have a point there.
Band band_of(const CurveSeries& series) {
  std::map<double, std::vector<double>> by_x;
  for (const auto& run : series.runs)
    for (const auto& [x, y] : run)
      if (std::isfinite(x) && std::isfinite(y)) by_x[x].push_back(y);
  Band band;
  for (const auto& [x, v] : by_x) {
    double mean = 0;
    for (double s : v) mean += s;
    mean /= static_cast<double>(v.size());
    double ss = 0;
    for (double s : v) ss += (s - mean) * (s - mean);
    band.x.push_back(x);
    band.mean.push_back(mean);
    band.std.push_back(v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0);
  }
  return band;
}

void dashed_line(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& colour) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  for (double t = 0; t < length; t += 12) {
    const double t2 = std::min(length, t + 6);
    cv::line(img, a + (b - a) * (t / length), a + (b - a) * (t2 / length), colour, 1, cv::LINE_AA);
  }
}

}  // namespace

void plot_curves(const std::vector<CurveSeries>& series, const CurvePlot& plot, const std::filesystem::path& png) {
  std::vector<Band> bands;
  double x_min = 0, x_max = 0;
  bool any = false;
  double y_min = plot.y_min, y_max = plot.y_max;
  for (const auto& one : series) {
    bands.push_back(band_of(one));
    const Band& b = bands.back();
    for (std::size_t i = 0; i < b.x.size(); ++i) {
      x_min = any ? std::min(x_min, b.x[i]) : b.x[i];
      x_max = any ? std::max(x_max, b.x[i]) : b.x[i];
      any = true;
      y_min = std::min(y_min, b.mean[i] - b.std[i]);
      y_max = std::max(y_max, b.mean[i] + b.std[i]);
    }
  }
  if (!any) x_min = 1;
  if (x_max <= x_min) x_max = x_min + 1;
  const double pad = 0.05 * (y_max - y_min);
  y_min -= pad;
  y_max += pad;

  cv::Mat img(kHeight, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  const int plot_w = kWidth - kLeft - kRight, plot_h = kHeight - kTop - kBottom;
  const auto px = [&](double x) {
    return kLeft + static_cast<int>(std::lround((x - x_min) / (x_max - x_min) * plot_w));
  };
  const auto py = [&](double y) {
    return kTop + static_cast<int>(std::lround((y_max - y) / (y_max - y_min) * plot_h));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;

  // Grid, ticks and tick labels.
  const double ys = tick_step(y_max - y_min, 8);
  for (double y = std::ceil(y_min / ys) * ys; y <= y_max; y += ys) {
    cv::line(img, {kLeft, py(y)}, {kLeft + plot_w, py(y)}, kLight, 1);
    const std::string label = tick_label(std::fabs(y) < ys / 1e6 ? 0.0 : y, ys);
    int base = 0;
    const cv::Size size = cv::getTextSize(label, font, 0.45, 1, &base);
    cv::putText(img, label, {kLeft - 8 - size.width, py(y) + size.height / 2}, font, 0.45, kBlack, 1, cv::LINE_AA);
  }
  // Ticks at x_min and the multiples of the step after it (iterations: 1, 10, 20, ...).
  const double xs = std::max(1.0, tick_step(x_max - x_min, 10));
  std::vector<double> x_ticks{x_min};
  for (double x = (std::floor(x_min / xs) + 1) * xs; x <= x_max + 1e-9; x += xs)
    if (x - x_min >= 0.5 * xs) x_ticks.push_back(x);
  for (double xv : x_ticks) {
    cv::line(img, {px(xv), kTop + plot_h}, {px(xv), kTop + plot_h + 5}, kBlack, 1);
    const std::string label = tick_label(xv, 1);
    int base = 0;
    const cv::Size size = cv::getTextSize(label, font, 0.45, 1, &base);
    cv::putText(img, label, {px(xv) - size.width / 2, kTop + plot_h + 22}, font, 0.45, kBlack, 1, cv::LINE_AA);
  }
  // The reference lines and their names under the curves: a curve near 0 or 1 stays visible.
  for (const auto& [name, value] : plot.reference_lines) {
    dashed_line(img, {kLeft, py(value)}, {kLeft + plot_w, py(value)}, kGrey);
    cv::putText(img, name, {kLeft + 6, py(value) - 5}, font, 0.4, kGrey, 1, cv::LINE_AA);
  }

  // Bands first (translucent), then the mean lines over them.
  for (std::size_t m = 0; m < series.size(); ++m) {
    const Band& b = bands[m];
    if (b.x.size() < 2) continue;
    std::vector<cv::Point> polygon;
    for (std::size_t i = 0; i < b.x.size(); ++i) polygon.emplace_back(px(b.x[i]), py(b.mean[i] + b.std[i]));
    for (std::size_t i = b.x.size(); i-- > 0;) polygon.emplace_back(px(b.x[i]), py(b.mean[i] - b.std[i]));
    cv::Mat overlay = img.clone();
    cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{polygon}, kPalette[m % 8], cv::LINE_AA);
    cv::addWeighted(overlay, 0.2, img, 0.8, 0, img);
  }
  for (std::size_t m = 0; m < series.size(); ++m) {
    const Band& b = bands[m];
    std::vector<cv::Point> line;
    for (std::size_t i = 0; i < b.x.size(); ++i) line.emplace_back(px(b.x[i]), py(b.mean[i]));
    if (line.size() == 1) cv::circle(img, line[0], 3, kPalette[m % 8], cv::FILLED, cv::LINE_AA);
    if (line.size() > 1) cv::polylines(img, line, false, kPalette[m % 8], 2, cv::LINE_AA);
  }
  cv::rectangle(img, {kLeft, kTop}, {kLeft + plot_w, kTop + plot_h}, kBlack, 1);

  // Labels, title and legend.
  {
    int base = 0;
    const cv::Size size = cv::getTextSize(plot.x_label, font, 0.55, 1, &base);
    cv::putText(img, plot.x_label, {kLeft + plot_w / 2 - size.width / 2, kHeight - 20}, font, 0.55, kBlack, 1,
                cv::LINE_AA);
  }
  {
    const std::string& label = plot.y_label;
    int base = 0;
    const cv::Size size = cv::getTextSize(label, font, 0.55, 1, &base);
    cv::Mat text(size.height + base + 4, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(text, label, {2, size.height + 2}, font, 0.55, kBlack, 1, cv::LINE_AA);
    cv::Mat turned;
    cv::rotate(text, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y0 = std::max(0, kTop + plot_h / 2 - turned.rows / 2);
    turned.copyTo(img(cv::Rect(8, y0, turned.cols, std::min(turned.rows, kHeight - y0))));
  }
  cv::putText(img, plot.title, {kLeft, kTop - 18}, font, 0.55, kBlack, 1, cv::LINE_AA);
  int ly = kTop + 10;
  for (std::size_t m = 0; m < series.size(); ++m) {
    const int lx = kLeft + plot_w + 20;
    cv::rectangle(img, {lx, ly}, {lx + 24, ly + 14}, kPalette[m % 8] * 0.2 + cv::Scalar(255, 255, 255) * 0.8,
                  cv::FILLED);
    cv::line(img, {lx, ly + 7}, {lx + 24, ly + 7}, kPalette[m % 8], 2, cv::LINE_AA);
    int runs = 0;
    for (const auto& run : series[m].runs) runs += !run.empty();
    const std::string label = series[m].label + " (" + std::to_string(runs) + (runs == 1 ? " run)" : " runs)");
    cv::putText(img, label, {lx + 32, ly + 12}, font, 0.45, kBlack, 1, cv::LINE_AA);
    ly += 24;
  }

  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw std::runtime_error("cannot encode " + png.string());
  // Processes sharing an experiment's out folder each draw it.
  write_file_whole(png, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace nuno::learner
