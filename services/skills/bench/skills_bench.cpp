// nuno_skills_bench: figures for docs/skills.md and docs/benchmarks.md.
//   --reach-map        the table region each arm reaches, and at which tool tilt
//   --plan N           planning time of N seeded random pick-places on the reachable table
//   --dds N            N pick-place requests over DDS to a nuno-hal (sim, fast clock) and a
//                      nuno-skills started here on a private domain: request -> result wall time
// Benchmarks measure; nothing here asserts.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "nuno/hal/robot_model.hpp"
#include "nuno/skills/pick_place_planner.hpp"

#ifdef NUNO_SKILLS_BENCH_DDS
int run_dds_bench(int requests, double settle_s, bool keep_logs);
#endif

namespace {

using namespace nuno;
using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::clamp(p * (v.size() - 1), 0.0, double(v.size() - 1)))];
}

void reach_map(const skills::PickPlacePlanner& planner, double z_m) {
  const auto q0 = planner.model().initial_positions_rad();
  std::printf("Reach at z = %.3f m (table top %.2f + grasp height): rows x (m), columns y (m) from +0.60 (left) "
              "to -0.60 (right)\n", z_m, 0.80);
  std::printf("each cell: left arm / right arm; 0 = tool straight down, 1/2/3 = tilted 15/30/45 deg, . = unreachable\n");
  std::printf("  x \\ y ");
  for (double y = 0.60; y >= -0.601; y -= 0.05) std::printf("%6.2f", y);
  std::printf("\n");
  const auto t0 = Clock::now();
  int solves = 0;
  for (double x = 0.20; x <= 0.851; x += 0.025) {
    std::printf("  %5.3f ", x);
    for (double y = 0.60; y >= -0.601; y -= 0.05) {
      char cell[3] = {'.', '.', 0};
      int a = 0;
      for (auto arm : {skills::ArmChoice::Left, skills::ArmChoice::Right}) {
        const auto s = planner.arm(arm).solve_grasp(Eigen::Vector3d(x, y, z_m), q0);
        ++solves;
        if (s.ok) cell[a] = static_cast<char>('0' + static_cast<int>(std::lround(std::abs(s.tilt_rad) / 0.2618)));
        ++a;
      }
      std::printf("   %s", cell);
    }
    std::printf("\n");
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("%d grasp IK searches in %.2f s (%.2f ms each)\n", solves, s, 1e3 * s / solves);
}

void plan_bench(const skills::PickPlacePlanner& planner, int n) {
  const auto q0 = planner.model().initial_positions_rad();
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> x(0.32, 0.48), y(-0.25, 0.25);
  std::vector<double> ms, motion;
  int failed = 0;
  for (int i = 0; i < n; ++i) {
    skills::PickPlaceRequest r;
    r.pick = {x(random), y(random), 0.80};
    r.drop = {x(random), y(random), 0.80};
    const auto t0 = Clock::now();
    const auto plan = planner.plan(r, q0);
    ms.push_back(1e3 * std::chrono::duration<double>(Clock::now() - t0).count());
    if (plan.ok) motion.push_back(plan.motion_s()); else ++failed;
  }
  std::printf("planning (arm auto, both arms tried) over %d random pick-places on x 0.32..0.48, |y| <= 0.25: "
              "p50 %.1f ms, p95 %.1f ms, max %.1f ms; %d failed\n", n, percentile(ms, 0.5), percentile(ms, 0.95),
              percentile(ms, 1.0), failed);
  std::printf("planned motion (robot time incl. gripper motions): p50 %.2f s, min %.2f s, max %.2f s\n",
              percentile(motion, 0.5), percentile(motion, 0.0), percentile(motion, 1.0));
  // the cost of a refusal
  skills::PickPlaceRequest far;
  far.pick = {0.70, 0.0, 0.80};
  far.drop = {0.40, 0.0, 0.80};
  const auto t0 = Clock::now();
  const auto plan = planner.plan(far, q0);
  std::printf("refusing an unreachable pick (0.70, 0, 0.80): %.1f ms (%s)\n",
              1e3 * std::chrono::duration<double>(Clock::now() - t0).count(), plan.reason.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nuno_skills_bench: reach map, planning time, and skill request -> result over DDS"};
  bool map = false;
  int plans = 0, dds = 0;
  double z = 0.81, settle_s = 1.0;
  bool keep_logs = false;
  std::string urdf = NUNO_URDF_PATH;
  app.add_flag("--reach-map", map, "print the reachable table region of each arm");
  app.add_option("--z", z, "tool height of the reach map, m")->capture_default_str();
  app.add_option("--plan", plans, "time N seeded random plans");
  app.add_option("--dds", dds, "send N pick-places over DDS to nuno-hal (fast) + nuno-skills started here");
  app.add_option("--settle", settle_s, "--dds: nuno-skills settle_s (robot time)")->capture_default_str();
  app.add_flag("--keep-logs", keep_logs, "--dds: print the services' logs");
  app.add_option("--urdf", urdf, "robot description")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!map && plans == 0 && dds == 0) map = true, plans = 50;
  const auto model = hal::RobotModel::from_urdf_file(urdf);
  const skills::PickPlacePlanner planner(model);
  if (map) reach_map(planner, z);
  if (plans > 0) plan_bench(planner, plans);
#ifdef NUNO_SKILLS_BENCH_DDS
  if (dds > 0) return run_dds_bench(dds, settle_s, keep_logs);
#endif
  return 0;
}
