// The handkerchief task end to end, as a user runs it: nuno-hal (simulation, fast clock),
// nuno-perception and nuno-skills as separate processes on a private DDS domain, driven only
// through the `nuno` CLI — `nuno sim reset --scene flat-green`, then a scripted sequence of
// `nuno skill pick-place` requests chosen from `nuno perception show --json`, until the red
// share of the cloth exceeds 0.8. The images before and after are saved (under the build
// tree's artifacts/handkerchief/) and must show it; perception's red share, measured from
// the image alone, must agree with the simulation's ground truth.

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "child_process.hpp"
#include "simulated_robot_suite.hpp"

namespace nuno {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";
// The farthest drop both arms reach pointing down at the table (nuno-skills refuses x >= 0.58).
constexpr double kFarDropX_m = 0.55;
constexpr double kSuccessRedShare = 0.8;  // the paper's success threshold
constexpr int kMaxActions = 4;

/// Red and green pixels of a saved image (the overlays are white, cyan and yellow).
struct ColourCount {
  int red = 0, green = 0;
  double red_share() const { return red + green == 0 ? 0.0 : static_cast<double>(red) / (red + green); }
};

ColourCount count_cloth_colours(const std::filesystem::path& file) {
  const cv::Mat bgr = cv::imread(file.string());
  ColourCount count;
  for (int v = 0; v < bgr.rows; ++v)
    for (int u = 0; u < bgr.cols; ++u) {
      const auto& p = bgr.at<cv::Vec3b>(v, u);
      const int b = p[0], g = p[1], r = p[2];
      if (r > 60 && r > 2 * g && r > 2 * b) ++count.red;
      if (g > 50 && g > 2 * r && g > 2 * b) ++count.green;
    }
  return count;
}

class HandkerchiefTest : public testing::SimulatedRobotSuite<7> {
 protected:
  static void SetUpTestSuite() {
    SimulatedRobotSuite::SetUpTestSuite();
    std::filesystem::create_directories(kArtifacts);
  }
  static std::string logs() { return robot_->logs(); }

  /// `nuno args...`; a non-zero exit fails the test with the command, its output and every service's log.
  static testing::RunResult nuno(const std::vector<std::string>& args) {
    auto result = testing::run(kNuno, args, robot_->environment(), 180s);
    if (result.exit_code != 0) {
      std::string command = "nuno";
      for (const auto& a : args) command += " " + a;
      ADD_FAILURE() << command << " exited " << result.exit_code << "\n" << result.out << result.err << logs();
    }
    return result;
  }

  /// `nuno perception show --json [--out FILE]`, parsed.
  static json candidates(const std::filesystem::path& out = {}) {
    std::vector<std::string> args{"perception", "show", "--json", "--wait", "30"};
    if (!out.empty()) args.insert(args.end(), {"--out", out.string()});
    const auto result = nuno(args);
    const auto start = result.out.find('{');
    if (start == std::string::npos) return json::object();
    return json::parse(result.out.substr(start, result.out.find('\n', start) - start));
  }

  /// The simulation's red share of the cloth, from `nuno sim state`.
  static double sim_red_share_of_cloth() {
    const auto state = nuno({"sim", "state"});
    const std::string key = "red share of cloth:";
    const auto at = state.out.find(key);
    if (at == std::string::npos) {
      ADD_FAILURE() << state.out;
      return -1;
    }
    return std::stod(state.out.substr(at + key.size()));
  }

  static inline const std::filesystem::path kArtifacts = std::filesystem::path(NUNO_ARTIFACT_DIR) / "handkerchief";
};

TEST_F(HandkerchiefTest, ScriptedPickPlacesTurnTheHandkerchiefOverAndTheImagesShowIt) {
  ASSERT_EQ(nuno({"sim", "reset", "--scene", "flat-green", "--timeout", "60"}).exit_code, 0);

  const auto before_png = kArtifacts / "before.png";
  const json before = candidates(before_png);
  ASSERT_TRUE(before.value("cloth_found", false)) << before.dump();
  EXPECT_LT(before["red_share_of_cloth"].get<double>(), 0.05);
  EXPECT_LT(count_cloth_colours(before_png).red_share(), 0.05);

  // The script a person would type: pick the candidate nearest the robot (the cloth's near
  // edge), drop it as far as the arms reach, beyond the cloth's far edge, at the same y.
  json now = before;
  int actions = 0;
  for (; actions < kMaxActions && now["red_share_of_cloth"].get<double>() <= kSuccessRedShare; ++actions) {
    ASSERT_EQ(now["picks"].size(), 10u) << now.dump();
    const json* nearest = &now["picks"][0];
    for (const auto& p : now["picks"])
      if (p["x_m"].get<double>() < (*nearest)["x_m"].get<double>()) nearest = &p;
    const double y = (*nearest)["y_m"].get<double>();
    const auto done = nuno({"skill", "pick-place", "--pick", std::to_string((*nearest)["x_m"].get<double>()),
                            std::to_string(y), "--drop", std::to_string(kFarDropX_m), std::to_string(y), "--timeout",
                            "120"});
    ASSERT_NE(done.out.find("SUCCEEDED"), std::string::npos) << done.out << done.err << logs();
    now = candidates();
    ASSERT_TRUE(now.value("cloth_found", false)) << now.dump();
  }

  const auto after_png = kArtifacts / "after.png";
  const json after = candidates(after_png);
  const double perceived = after["red_share_of_cloth"].get<double>();
  const double truth = sim_red_share_of_cloth();
  EXPECT_GT(perceived, kSuccessRedShare) << "after " << actions << " pick-places: " << after.dump();
  EXPECT_GT(truth, kSuccessRedShare);
  EXPECT_NEAR(perceived, truth, 0.03) << "perception and the simulation's ground truth disagree";
  const ColourCount shown = count_cloth_colours(after_png);
  EXPECT_GT(shown.red_share(), kSuccessRedShare) << "red " << shown.red << " green " << shown.green << " in "
                                                 << after_png;
  std::cerr << "turned over in " << actions << " pick-places: red share of the cloth " << perceived
            << " (perception), " << truth << " (simulation); images " << before_png << ", " << after_png << "\n";
}

}  // namespace
}  // namespace nuno
