// nuno_sim_bench: how fast the simulated NEXTAGE runs.
//   1. real-time factor of the full robot (15 joints + 4 fingers) at the physics rate, fast
//      clock, while both arms move through a long trajectory and both grippers cycle;
//   2. the head camera renderer's time per 640x480 frame;
//   3. the cloth solver's time per step.
// Usage: nuno_sim_bench [URDF] [--rate HZ] [--seconds SIM_S] [--frames N] [--save IMAGE.png] (--help)

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nuno/hal/robot_model.hpp"
#include "nuno/sim/cloth.hpp"
#include "sim_driver_impl.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// CPU seconds this process used (user + system): the wall clock also counts time the
// shared machine gave to others.
double process_cpu_s() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

// A back-and-forth swing for `group`: alternating between the initial pose and an offset
// one, every `leg_s` seconds, `legs` times.
nuno::hal::TrajectoryRequest swing(const nuno::hal::RobotModel& model, const nuno::hal::JointGroup& group,
                                   const std::vector<double>& offset, double leg_s, int legs) {
  nuno::hal::TrajectoryRequest request;
  request.joint_names = group.joint_names;
  for (int leg = 1; leg <= legs; ++leg) {
    nuno::hal::TrajectoryRequest::Point point;
    for (std::size_t k = 0; k < group.joint_indices.size(); ++k) {
      const double initial = model.joints()[group.joint_indices[k]].initial_position_rad;
      point.positions.push_back(initial + (leg % 2 == 1 ? offset[k] : 0.0));
    }
    point.time_from_start_s = leg * leg_s;
    request.points.push_back(point);
  }
  return request;
}

}  // namespace

int main(int argc, char** argv) {
  std::string urdf = NUNO_URDF_PATH;
  double rate_hz = 1000;
  double sim_s = 20;
  int frames = 200;
  std::string save_path;  // the last frame, to look at
  CLI::App app{"nuno_sim_bench: real-time factor of the simulated NEXTAGE (fast clock, both arms and grippers "
               "moving) and the head camera's frame time"};
  app.add_option("urdf", urdf, "robot description")->capture_default_str();
  app.add_option("--rate", rate_hz, "physics rate, Hz")->capture_default_str()->check(CLI::Range(100.0, 10000.0));
  app.add_option("--seconds", sim_s, "simulated seconds to run")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--frames", frames, "frames to render")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--save", save_path, "save the last frame to this PNG");
  CLI11_PARSE(app, argc, argv);

  std::shared_ptr<const nuno::hal::RobotModel> model;
  try {
    model = nuno::hal::RobotModel::from_urdf_file(urdf);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno_sim_bench: %s\n", e.what());
    return 1;
  }
  nuno::sim::SimSettings settings;
  settings.clock = "fast";
  settings.physics_rate_hz = rate_hz;
  nuno::sim::SimDriver driver(model, settings);
  if (!driver.configure().ok || !driver.activate().ok) {
    std::fprintf(stderr, "cannot bring the sim driver up\n");
    return 1;
  }
  std::printf("nuno_sim_bench: %s, %zu model joints, %zu simulated joints, %d bodies, %.0f Hz\n",
              model->name().c_str(), model->joints().size(), driver.multibody().joints().size(),
              driver.multibody().body_count(), rate_hz);

  // 1. Real-time factor while both arms move.
  const int legs = std::max(1, static_cast<int>(sim_s / 2.0));
  const std::vector<double> larm_offset = {0.3, -0.5, 0.5, -0.3, -0.4, 0.5};
  const std::vector<double> rarm_offset = {-0.3, -0.5, 0.5, 0.3, -0.4, -0.5};
  const std::uint64_t steps_before = driver.step_count();
  const double sim_before = driver.now_s();
  const auto wall_before = Clock::now();
  const double cpu_before = process_cpu_s();
  for (const auto& [group, offset] : {std::pair{"larm", larm_offset}, std::pair{"rarm", rarm_offset}}) {
    const auto status = driver.execute_trajectory(group, swing(*model, *model->group(group), offset, 2.0, legs), 1);
    if (!status.ok) {
      std::fprintf(stderr, "trajectory refused: %s\n", status.reason.c_str());
      return 1;
    }
  }
  bool closing = true;
  double next_gripper_s = sim_before;
  for (;;) {
    const auto l = driver.trajectory_progress("larm").phase;
    const auto r = driver.trajectory_progress("rarm").phase;
    if (l != nuno::hal::TrajectoryPhase::Executing && r != nuno::hal::TrajectoryPhase::Executing) break;
    if (driver.now_s() >= next_gripper_s) {
      const auto action = closing ? nuno::hal::GripperAction::Close : nuno::hal::GripperAction::Open;
      driver.command_gripper("lhand", action);
      driver.command_gripper("rhand", action);
      closing = !closing;
      next_gripper_s += 1.0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double wall_s = seconds_since(wall_before);
  const double cpu_s = process_cpu_s() - cpu_before;
  const double moved_s = driver.now_s() - sim_before;
  const std::uint64_t steps = driver.step_count() - steps_before;
  std::printf("physics (fast clock, both arms and grippers moving): %.2f s simulated in %.3f s wall: "
              "real-time factor %.1fx, %.1f us per step (%llu steps)\n",
              moved_s, wall_s, moved_s / wall_s, 1e6 * wall_s / static_cast<double>(steps),
              static_cast<unsigned long long>(steps));
  std::printf("physics CPU time: %.3f s, %.1f us per step: CPU-bound real-time factor %.1fx\n", cpu_s,
              1e6 * cpu_s / static_cast<double>(steps), moved_s / cpu_s);

  // 2. Renderer time per frame (physics resting by now, so it does not share the CPU).
  for (int i = 0; i < 200 && !driver.resting(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  nuno::hal::CameraImage image;
  driver.capture_image("head_camera", image);  // warm-up (sizes the buffers)
  std::vector<double> frame_ms;
  for (int i = 0; i < frames; ++i) {
    const auto start = Clock::now();
    driver.capture_image("head_camera", image);
    frame_ms.push_back(1e3 * seconds_since(start));
  }
  std::sort(frame_ms.begin(), frame_ms.end());
  double sum = 0;
  for (double ms : frame_ms) sum += ms;
  std::printf("renderer (head_camera %dx%d): mean %.2f ms, median %.2f ms, p95 %.2f ms per frame (%d frames)\n",
              image.width_px, image.height_px, sum / frames, frame_ms[frame_ms.size() / 2],
              frame_ms[static_cast<std::size_t>(0.95 * (frame_ms.size() - 1))], frames);
  if (!save_path.empty()) {
    cv::Mat rgb(image.height_px, image.width_px, CV_8UC3, image.rgb.data());
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    std::printf("%s %s\n", cv::imwrite(save_path, bgr) ? "saved" : "could not save", save_path.c_str());
  }
  driver.shutdown();

  // 3. The cloth: a 25x25 handkerchief dropped from 0.3 m onto the table, 1/60 s steps
  //    (20 substeps each), timed after the first second, with and without self-collision.
  for (const bool self_collision : {true, false}) {
    nuno::sim::ClothSettings cloth_settings;
    cloth_settings.self_collision = self_collision;
    nuno::sim::Cloth cloth(cloth_settings);
    cloth.reset_flat({0.5, 0.0}, 0.0, false, 0.3);
    for (int i = 0; i < 60; ++i) cloth.step(1.0 / 60);
    const int steps = 300;
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < steps; ++i) cloth.step(1.0 / 60);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / steps;
    std::printf("cloth (%dx%d particles, %d substeps, self-collision %s): %.0f us per 1/60 s step, %.1f%% of real time\n",
                cloth_settings.particles_per_side, cloth_settings.particles_per_side, cloth_settings.substeps,
                self_collision ? "on" : "off", us, 100 * us / (1e6 / 60));
  }
  return 0;
}
