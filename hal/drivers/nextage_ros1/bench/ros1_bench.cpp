// nuno_ros1_bench: what the ROS 1 path to the robot costs, measured on the driver itself
// against the robot emulator (--robot fake) on a rosmaster started here:
//   (a) joint_states through roscpp: period at the robot's 200 Hz and age on arrival
//       (arrival − the robot's stamp; both on this machine's clock)
//   (b) execute_trajectory → the first joint state showing the motion, beside the same
//       trajectory on the fake driver in this process (no ROS: the floor of the HAL's checks)
// Prints a Markdown section for docs/benchmarks.md. Wall-clock figures: run on an idle machine.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/nextage_ros1/driver.hpp"

namespace {

using namespace nuno;
using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(p / 100 * v.size())))];
}

double wall_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// execute_trajectory on head → the first read showing HEAD_JOINT0 moving, `n` times.
std::vector<double> motion_latency_ms(hal::Driver& driver, const hal::RobotModel& model, int n) {
  const std::size_t head0 = *model.joint_index("HEAD_JOINT0");
  hal::JointStateSample s;
  std::vector<double> out;
  for (int i = 0; i < n; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));  // at rest again
    (void)driver.read_joint_states(s);
    const double from = s.position_rad[head0];
    hal::TrajectoryRequest r;
    r.joint_names = {"HEAD_JOINT0"};
    r.points.push_back({{i % 2 ? 0.0 : 0.2}, {}, {}, {}, 0.3});
    const auto t0 = Clock::now();
    if (!driver.execute_trajectory("head", r, static_cast<std::uint64_t>(i + 1)).ok) continue;
    while (Clock::now() - t0 < std::chrono::seconds(2)) {
      if (driver.read_joint_states(s).ok && std::abs(s.position_rad[head0] - from) > 1e-6) {
        out.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }
  return out;
}

void row(const char* what, const std::vector<double>& v) {
  std::printf("| %s | %zu | %.3f | %.3f | %.3f |\n", what, v.size(), percentile(v, 50), percentile(v, 99),
              v.empty() ? NAN : *std::max_element(v.begin(), v.end()));
}

}  // namespace

int main() {
  const std::string port = std::to_string(testing::free_loopback_port());
  const std::string uri = "http://127.0.0.1:" + port;
  const std::map<std::string, std::string> env = {
      {"ROS_LOG_DIR", (std::filesystem::temp_directory_path() / "nuno-ros1-bench").string()}};
  testing::ChildProcess master("/usr/bin/rosmaster", {"--core", "-p", port}, env);
  testing::ChildProcess robot(std::string(NUNO_BIN_DIR) + "/nuno-nextage-emulator",
                              {"--robot", "fake", "--master-uri", uri, "--camera-rate-hz", "0", "--urdf", NUNO_URDF_PATH},
                              env);
  const auto model = hal::RobotModel::from_urdf_file(NUNO_URDF_PATH);
  hal::DriverRegistry registry;
  nextage_ros1::register_nextage_ros1_driver(registry);
  hal::DriverConfig config;
  config.entries = {{"master_uri", {uri, "bench"}}, {"head_camera_image_topic", {"", "bench"}}};
  auto ros1 = registry.create("nextage-ros1", model, config);
  if (auto s = ros1->configure(); !s.ok) {
    std::fprintf(stderr, "%s\n", s.reason.c_str());
    return 1;
  }
  (void)ros1->activate();
  std::printf("Measuring (about 60 s)...\n");
  std::fflush(stdout);

  // (a) joint_states: each new state as the HAL's joint_states loop waits for it.
  std::vector<double> period_ms, age_ms;
  hal::JointStateSample s;
  double last_stamp = 0;
  const auto until = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < until) {
    if (!ros1->wait_for_state_after(last_stamp, 0.1) || !ros1->read_joint_states(s).ok) continue;
    const double arrived = wall_s();
    if (last_stamp > 0) period_ms.push_back(1000 * (s.stamp_s - last_stamp));
    age_ms.push_back(1000 * (arrived - s.stamp_s));
    last_stamp = s.stamp_s;
  }
  const auto ros1_motion = motion_latency_ms(*ros1, *model, 40);
  ros1->shutdown();
  auto fake = registry.create("fake", model, {});
  (void)fake->configure();
  (void)fake->activate();
  const auto fake_motion = motion_latency_ms(*fake, *model, 40);

  std::printf("\n#### (a) joint_states from the robot's bridge at 200 Hz, through roscpp\n\n");
  std::printf("| what | samples | p50 ms | p99 ms | max ms |\n|---|---|---|---|---|\n");
  row("period between consecutive states (robot stamps)", period_ms);
  row("age on arrival in the driver (arrival − stamp)", age_ms);
  std::printf("\n#### (b) execute_trajectory → first joint state showing the motion\n\n");
  std::printf("| what | samples | p50 ms | p99 ms | max ms |\n|---|---|---|---|---|\n");
  row("nextage-ros1 → FollowJointTrajectory goal → emulator (fake) → /joint_states", ros1_motion);
  row("fake driver in this process (no ROS)", fake_motion);
  std::printf("\nratio p50: %.0f× the in-process driver; %.1f robot state periods (5 ms)\n",
              percentile(ros1_motion, 50) / percentile(fake_motion, 50), percentile(ros1_motion, 50) / 5.0);
  return 0;
}
