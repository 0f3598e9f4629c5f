// nuno_sim_bench: how fast the simulated NEXTAGE runs.
//   1. real-time factor of the full robot (15 joints + 4 fingers) at the physics rate, fast
//      clock, while both arms move through a long trajectory and both grippers cycle;
//   2. the head camera renderer's time per 640x480 frame;
//   3. the cloth solver's cost per simulated second, carried, falling and at rest, and the
//      head camera's frame time with the cloth in view (with and without labels);
//   4. one pick-and-drop of the cloth through the Driver API with the fast clock.
// Usage: nuno_sim_bench [URDF] [--rate HZ] [--seconds SIM_S] [--frames N] [--save IMAGE.png]
//        [--cloth-rounds N] [--pick-drops N] (--help)

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <urdf_model/model.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>

#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/robot_model.hpp"
#include "nuno/sim/cloth.hpp"
#include "nuno/sim/cloth_view.hpp"
#include "nuno/sim/renderer.hpp"
#include "sim_driver_impl.hpp"
#include "tool_pose_search.hpp"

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

// CPU seconds the calling thread used: unlike the wall clock, not inflated by others' load.
double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The cloth's cost per simulated second in the regimes of a pick-and-drop, 1/60 s steps
// (the driver's cloth rate), ClothSettings' defaults: "carried" = one particle grasped,
// lifted 0.2 m in 0.5 s, carried 0.2 m in 0.5 s, held 0.3 s; "falling" = released, until
// the cloth sleeps (every particle below 1 mm/s for 0.25 s) or 5 s; "at rest" = 10 s more.
// Best of `rounds` (the thread's CPU time, and the wall time of that round).
void bench_cloth(bool self_collision, int rounds) {
  constexpr double kDt = 1.0 / 60;
  const char* names[3] = {"carried", "falling and settling", "at rest"};
  double best_cpu[3] = {1e9, 1e9, 1e9}, best_wall[3] = {0, 0, 0}, sim_s[3] = {0, 0, 0};
  for (int round = 0; round < rounds; ++round) {
    nuno::sim::ClothSettings settings;
    settings.self_collision = self_collision;
    nuno::sim::Cloth cloth(settings);
    const auto particle = static_cast<std::uint32_t>(7 * settings.particles_per_side + 3);
    const Eigen::Vector3d start = cloth.positions()[particle];
    Eigen::Vector3d target = start;
    double cpu[3], wall[3];
    int steps[3] = {0, 0, 0};
    auto cpu0 = thread_cpu_s();
    auto wall0 = Clock::now();
    cloth.grasp({&particle, 1}, {&target, 1});
    for (; steps[0] < 78; ++steps[0]) {
      const int k = steps[0];
      if (k < 30) target = start + Eigen::Vector3d(0, 0, 0.2 * (k + 1) / 30.0);
      else if (k < 60) target = start + Eigen::Vector3d(0.2 * (k - 29) / 30.0, 0, 0.2);
      cloth.move_grasped({&target, 1});
      cloth.step(kDt);
    }
    cpu[0] = thread_cpu_s() - cpu0, wall[0] = seconds_since(wall0);
    cloth.release();
    cpu0 = thread_cpu_s(), wall0 = Clock::now();
    for (; steps[1] < 300 && !cloth.asleep(); ++steps[1]) cloth.step(kDt);
    cpu[1] = thread_cpu_s() - cpu0, wall[1] = seconds_since(wall0);
    cpu0 = thread_cpu_s(), wall0 = Clock::now();
    for (; steps[2] < 600; ++steps[2]) cloth.step(kDt);
    cpu[2] = thread_cpu_s() - cpu0, wall[2] = seconds_since(wall0);
    for (int r = 0; r < 3; ++r) {
      sim_s[r] = steps[r] * kDt;
      if (cpu[r] < best_cpu[r]) best_cpu[r] = cpu[r], best_wall[r] = wall[r];
    }
  }
  for (int r = 0; r < 3; ++r)
    std::printf("cloth (%dx%d, %d substeps, self-collision %s), %s: %.1f ms CPU per simulated second "
                "(%.2f s simulated in %.1f ms CPU, %.1f ms wall; best of %d)\n",
                nuno::sim::ClothSettings{}.particles_per_side, nuno::sim::ClothSettings{}.particles_per_side,
                nuno::sim::ClothSettings{}.substeps, self_collision ? "on" : "off", names[r],
                1e3 * best_cpu[r] / sim_s[r], sim_s[r], 1e3 * best_cpu[r], 1e3 * best_wall[r], rounds);
}

// The head camera's frame with the robot in its initial pose, the table and a cloth with a
// lifted corner in view, with and without the label image.
void bench_render_with_cloth(const nuno::hal::RobotModel& model, int frames) {
  const nuno::hal::CameraSpec* spec = model.camera("head_camera");
  if (!spec) {
    std::printf("render with cloth: no head_camera in the model, skipped\n");
    return;
  }
  const std::vector<double> q = model.initial_positions_rad();
  std::vector<std::string> links;
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& [name, link] : model.urdf().links_) {
    links.push_back(name);
    poses.push_back(nuno::hal::link_pose(model, name, q));
  }
  nuno::sim::Renderer renderer;
  renderer.add_urdf_visuals(model.urdf(), links);
  const nuno::hal::CameraIntrinsics k = nuno::hal::intrinsics_of(*spec);
  nuno::sim::PinholeCamera camera;
  camera.world_from_optical = nuno::hal::link_pose(model, spec->optical_frame, q);
  camera.width_px = k.width_px, camera.height_px = k.height_px;
  camera.fx_px = k.fx_px, camera.fy_px = k.fy_px, camera.cx_px = k.cx_px, camera.cy_px = k.cy_px;
  nuno::sim::Cloth cloth;
  cloth.reset_flat({0.45, 0.0}, 0.3, false);
  const std::uint32_t corner = 0;
  Eigen::Vector3d target = cloth.positions()[corner];
  cloth.grasp({&corner, 1}, {&target, 1});
  for (int i = 0; i < 30; ++i) {
    target.z() += 0.005;
    cloth.move_grasped({&target, 1});
    cloth.step(1.0 / 60);
  }
  nuno::sim::TriangleMesh mesh;
  nuno::sim::update_cloth_mesh(cloth, mesh);
  const nuno::sim::TriangleMesh* meshes[] = {&mesh};
  std::vector<std::uint8_t> rgb, labels;
  for (const bool with_labels : {false, true}) {
    renderer.render(camera, poses, meshes, rgb, with_labels ? &labels : nullptr);  // sizes the buffers
    std::vector<double> ms;
    for (int i = 0; i < frames; ++i) {
      const double cpu0 = thread_cpu_s();
      nuno::sim::update_cloth_mesh(cloth, mesh);
      renderer.render(camera, poses, meshes, rgb, with_labels ? &labels : nullptr);
      ms.push_back(1e3 * (thread_cpu_s() - cpu0));
    }
    std::sort(ms.begin(), ms.end());
    std::printf("renderer (head_camera %dx%d, robot + table + cloth, %zu + %zu triangles%s): median %.2f ms, "
                "p95 %.2f ms CPU per frame (%d frames)\n",
                camera.width_px, camera.height_px, renderer.rigid_triangle_count(), mesh.triangles.size(),
                with_labels ? ", with labels" : "", ms[ms.size() / 2],
                ms[static_cast<std::size_t>(0.95 * (ms.size() - 1))], frames);
  }
  const nuno::sim::RedShare share = nuno::sim::red_share(labels);
  std::printf("  red share of the cloth %.3f, of the image %.4f (%zu front, %zu back px)\n", share.of_cloth(),
              share.of_image(), share.front_px, share.back_px);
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

// --- 4. one pick-and-drop of the cloth through the Driver API, fast clock ---------------------

// Picks the flat green-up cloth by its left edge with the left hand, carries it over past its
// right edge and lets go (approach, descend, close, lift, carry, open, retreat: 4.5 s of
// motion), then waits until the cloth has settled and the fast clock rests. Prints the wall
// time of each and the red share of the cloth after, `repeats` times.
int bench_pick_and_drop(const std::shared_ptr<const nuno::hal::RobotModel>& model, int repeats) {
  using nuno::hal::GripperAction;
  nuno::sim::SimSettings settings;
  settings.clock = "fast";
  nuno::sim::SimDriver driver(model, settings);
  if (!driver.configure().ok || !driver.activate().ok) return 1;
  const nuno::hal::JointGroup& larm = *model->group("larm");
  const double top = driver.cloth_settings().table_height_m;
  // The tool pointing down, as in the URDF's reach example.
  std::vector<double> q = model->initial_positions_rad();
  const std::vector<double> example = {0.02, -0.56, -0.82, -0.27, -0.18, -0.06};
  for (std::size_t k = 0; k < larm.joint_indices.size(); ++k) q[larm.joint_indices[k]] = example[k];
  const Eigen::Matrix3d down = nuno::hal::link_pose(*model, "LHAND_TOOL_FRAME", q, 0.04).linear();
  auto at = [&](double x, double y, double z) {
    // In small steps from where the tool is, so that the solution stays on one branch.
    const Eigen::Vector3d from = nuno::hal::link_pose(*model, "LHAND_TOOL_FRAME", q, 0.04).translation();
    for (int k = 1; k <= 20; ++k)
      q = nuno::sim::testing::solve_tool_pose(*model, larm, "LHAND_TOOL_FRAME", from + (Eigen::Vector3d(x, y, z) - from) * (k / 20.0), down, q);
    const Eigen::Vector3d reached = nuno::hal::link_pose(*model, "LHAND_TOOL_FRAME", q, 0.04).translation();
    if ((reached - Eigen::Vector3d(x, y, z)).norm() > 1e-3)
      std::printf("pick-and-drop: the left tool cannot reach %.3f %.3f %.3f pointing down (%.3f m off)\n", x, y, z,
                  (reached - Eigen::Vector3d(x, y, z)).norm());
    std::vector<double> values;
    for (std::size_t index : larm.joint_indices) values.push_back(q[index]);
    return values;
  };
  // With the tool pointing down the left hand reaches y >= -0.18 m at 15 cm over the table.
  const double pick_x = 0.45, pick_y = 0.165, drop_y = -0.17;
  const std::vector<double> above_pick = at(pick_x, pick_y, top + 0.08), pick = at(pick_x, pick_y, top + 0.005),
                            lifted = at(pick_x, pick_y, top + 0.15), over_drop = at(pick_x, drop_y, top + 0.15),
                            retreat = at(pick_x, 0.0, top + 0.20);
  std::uint64_t id = 0;
  auto move = [&](const std::vector<double>& goal, double duration_s) {
    nuno::hal::TrajectoryRequest request;
    request.joint_names = larm.joint_names;
    nuno::hal::TrajectoryRequest::Point point;
    point.positions = goal;
    point.time_from_start_s = duration_s;
    request.points.push_back(point);
    if (const auto status = driver.execute_trajectory("larm", request, ++id); !status.ok) {
      std::printf("pick-and-drop: motion %llu refused: %s\n", static_cast<unsigned long long>(id), status.reason.c_str());
      return false;
    }
    for (;;) {
      const auto phase = driver.trajectory_progress("larm").phase;
      if (phase == nuno::hal::TrajectoryPhase::Succeeded) return true;
      if (phase != nuno::hal::TrajectoryPhase::Executing && phase != nuno::hal::TrajectoryPhase::Idle) {
        std::printf("pick-and-drop: motion %llu ended %s: %s\n", static_cast<unsigned long long>(id),
                    nuno::hal::to_string(phase), driver.trajectory_progress("larm").reason.c_str());
        return false;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  };
  auto grip = [&](GripperAction action) {
    driver.command_gripper("lhand", action);
    const auto final_phase =
        action == GripperAction::Open ? nuno::hal::GripperPhase::Open : nuno::hal::GripperPhase::Closed;
    nuno::hal::GripperStateSample sample;
    do {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      driver.read_gripper("lhand", sample);
    } while (sample.phase != final_phase);
  };
  std::vector<double> totals_ms, cpu_totals_ms;
  for (int r = 0; r < repeats; ++r) {
    driver.reset_scene({nuno::hal::SceneKind::FlatGreen, 0, 0});
    while (!driver.resting()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const std::uint64_t cloth_steps_before = driver.cloth_step_count(), steps_before = driver.step_count();
    const double sim_before = driver.now_s();
    const auto start = Clock::now();
    const double cpu_start = process_cpu_s();
    bool ok = move(above_pick, 1.0) && move(pick, 0.5);
    grip(GripperAction::Close);
    const bool grasped = !driver.grasped_particles("lhand").empty();
    ok = ok && move(lifted, 0.5) && move(over_drop, 1.5);
    grip(GripperAction::Open);
    ok = ok && move(retreat, 0.5);
    const double motion_ms = 1e3 * seconds_since(start);
    while (!driver.resting()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    const double total_ms = 1e3 * seconds_since(start);
    const double cpu_ms = 1e3 * (process_cpu_s() - cpu_start);
    totals_ms.push_back(total_ms);
    cpu_totals_ms.push_back(cpu_ms);
    nuno::hal::ClothStateSample cloth;
    driver.read_cloth_state(cloth);
    std::printf("pick-and-drop %d (fast clock, %s, %s): %.0f ms wall (%.0f ms CPU) for %.2f s simulated (motion %.0f ms, "
                "then settling %.0f ms); %llu physics steps, %llu cloth steps; after: red share of cloth %.2f, front up %.2f\n",
                r + 1, ok ? "motions ok" : "a motion FAILED", grasped ? "grasped" : "NOT grasped", total_ms, cpu_ms,
                driver.now_s() - sim_before, motion_ms, total_ms - motion_ms,
                static_cast<unsigned long long>(driver.step_count() - steps_before),
                static_cast<unsigned long long>(driver.cloth_step_count() - cloth_steps_before),
                cloth.red_share_of_cloth, cloth.front_up_share);
  }
  std::sort(totals_ms.begin(), totals_ms.end());
  std::sort(cpu_totals_ms.begin(), cpu_totals_ms.end());
  std::printf("pick-and-drop: median %.0f ms wall, %.0f ms CPU (target <= 150 ms wall), %d runs\n",
              totals_ms[totals_ms.size() / 2], cpu_totals_ms[cpu_totals_ms.size() / 2], repeats);
  driver.shutdown();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string urdf = NUNO_URDF_PATH;
  double rate_hz = 1000;
  double sim_s = 20;
  int frames = 200;
  std::string save_path;  // the last frame, to look at
  int cloth_rounds = 3;
  CLI::App app{"nuno_sim_bench: real-time factor of the simulated NEXTAGE (fast clock, both arms and grippers "
               "moving) and the head camera's frame time"};
  app.add_option("urdf", urdf, "robot description")->capture_default_str();
  app.add_option("--rate", rate_hz, "physics rate, Hz")->capture_default_str()->check(CLI::Range(100.0, 10000.0));
  app.add_option("--seconds", sim_s, "simulated seconds to run")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--frames", frames, "frames to render")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--save", save_path, "save the last frame to this PNG");
  app.add_option("--cloth-rounds", cloth_rounds, "cloth benchmark rounds (best reported)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  int pick_drops = 3;
  app.add_option("--pick-drops", pick_drops, "simulated pick-and-drops of the cloth to time (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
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

  // 3. The cloth and the camera with the cloth in view.
  for (const bool self_collision : {true, false}) bench_cloth(self_collision, cloth_rounds);
  bench_render_with_cloth(*model, frames);

  // 4. One pick-and-drop through the Driver API.
  if (pick_drops > 0 && bench_pick_and_drop(model, pick_drops) != 0) {
    std::fprintf(stderr, "pick-and-drop: cannot bring the sim driver up\n");
    return 1;
  }
  return 0;
}
