// nuno_perception_bench: wall time of the perception pipeline per 640x480 head-camera frame,
// on frames the simulator's renderer draws (flat and crumpled cloth). Prints figures; not a test.
//
//   nuno_perception_bench [--frames N] [--save DIR]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "nuno/perception/grasp_detector.hpp"
#include "nuno/sim/cloth.hpp"
#include "scene.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using nuno::perception::ChannelOrder;

struct Figures {
  double median_ms, p90_ms, max_ms, mean_ms;
};

template <typename F>
Figures time_it(int frames, F&& f) {
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(frames));
  for (int i = 0; i < 5; ++i) f();  // warm-up: buffers sized, caches filled
  for (int i = 0; i < frames; ++i) {
    const auto start = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  double sum = 0;
  for (double m : ms) sum += m;
  return {ms[ms.size() / 2], ms[ms.size() * 9 / 10], ms.back(), sum / static_cast<double>(ms.size())};
}

void print(const char* what, const Figures& f) {
  std::printf("%-34s median %6.3f ms  p90 %6.3f ms  max %6.3f ms  mean %6.3f ms\n", what, f.median_ms, f.p90_ms,
              f.max_ms, f.mean_ms);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nuno_perception_bench: perception per 640x480 frame (target <= 2 ms)"};
  int frames = 500;
  app.add_option("--frames", frames, "timed frames per case")->capture_default_str()->check(CLI::Range(1, 100000));
  CLI11_PARSE(app, argc, argv);

  nuno::perception::testing::HeadCameraScene scene;
  nuno::perception::GraspDetector detector;
  cv::Mat rgb;
  std::vector<std::uint8_t> labels;

  struct Case {
    const char* name;
    nuno::sim::Cloth cloth;
  };
  std::vector<Case> cases;
  cases.push_back({"flat cloth, red up", nuno::sim::Cloth()});
  cases.back().cloth.reset_flat({0.45, 0.0}, 0.3, true);
  cases.push_back({"crumpled cloth (seed 3, 3 actions)", nuno::sim::Cloth()});
  cases.back().cloth.reset_flat({0.45, 0.0}, 0.0, true);
  cases.back().cloth.crumple(3, 3);

  std::printf("%d timed frames per case, %dx%d\n", frames, scene.camera().width_px, scene.camera().height_px);
  print("no cloth (empty table)", [&] {
    scene.render(nullptr, rgb, labels);
    return time_it(frames, [&] { detector.detect(rgb, ChannelOrder::kRgb, scene.camera()); });
  }());
  for (auto& c : cases) {
    scene.render(&c.cloth, rgb, labels);
    const auto& d = detector.detect(rgb, ChannelOrder::kRgb, scene.camera());
    std::printf("  %s: %zu cloth px, red share of cloth %.3f, square side %.0f px\n", c.name,
                d.extent.red_px + d.extent.green_px, d.red_share_of_cloth(), d.square.side_px);
    print(c.name, time_it(frames, [&] { detector.detect(rgb, ChannelOrder::kRgb, scene.camera()); }));
  }
  // The segmentation pass alone (what dominates).
  {
    nuno::perception::ColorClassifier classifier;
    cv::Mat out;
    std::vector<int> columns;
    print("  of which segment_cloth()", time_it(frames, [&] {
            nuno::perception::segment_cloth(rgb, ChannelOrder::kRgb, classifier, 2, out, columns);
          }));
  }
  return 0;
}
