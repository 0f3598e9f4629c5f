// nuno-skills --config FILE: serve SkillRequests with the robot nuno-hal serves, until SIGINT/SIGTERM.

#include <chrono>
#include <cstdio>

#include <CLI/CLI.hpp>

#include "nuno/common/logging.hpp"
#include "nuno/common/paths.hpp"
#include "nuno/common/signals.hpp"
#include "skills_service.hpp"

int main(int argc, char** argv) {
  nuno::common::ShutdownSignal shutdown;  // first: every thread inherits the blocked signals

  CLI::App app{"nuno-skills: turns SkillRequests (pick-and-place, random episode resets) into arm motions\n"
               "executed by nuno-hal. Topics: docs/topics.md. Config keys and the motion: docs/skills.md."};
  std::string config_path = nuno::common::deploy_path("config/skills.conf").string();
  bool print_config = false;
  app.add_option("-c,--config", config_path, "service config file (INI)")->capture_default_str();
  app.add_flag("--check-config", print_config, "check the config, print the effective settings, exit");
  CLI11_PARSE(app, argc, argv);

  auto log = nuno::common::logger("svc.skills");
  try {
    auto file = nuno::common::ConfigFile::load(config_path);
    const auto s = nuno::services::parse_skills_settings(file);
    const auto& p = s.planner;
    log->info("config {}: robot={} domain_id={} settle_s={} step_timeout_margin_s={} candidates_timeout_s={} "
              "random_attempts={} max_count={} max_queued={}",
              config_path, s.robot, s.domain_id, s.settle_s, s.step_timeout_margin_s, s.candidates_timeout_s,
              s.random_attempts, s.max_count, s.max_queued);
    log->info("planner: arms {}/{} approach_height_m={} grasp_height_m={} lift_height_m={} release_height_m={} "
              "velocity_scale={} tool_speed_m_s={} min_segment_s={} waypoint_spacing_m={} return_home={} "
              "ik_restarts={} ik_max_iterations={} yaw_samples={} max_tilt_deg={:.1f} tilt_step_deg={:.1f}",
              p.left_group, p.right_group, p.approach_height_m, p.grasp_height_m, p.lift_height_m,
              p.release_height_m, p.velocity_scale, p.tool_speed_m_s, p.min_segment_s, p.waypoint_spacing_m,
              p.return_home, p.ik.restarts, p.ik.max_iterations, p.ik.yaw_samples, p.ik.max_tilt_rad * 180 / M_PI,
              p.ik.tilt_step_rad * 180 / M_PI);
    if (print_config) return 0;

    nuno::services::SkillsService service(s, &shutdown);
    // nuno-hal may start later than us: keep waiting for it, saying so now and then.
    for (int attempt = 0;; ++attempt) {
      const std::string error = service.connect(std::chrono::seconds(5));
      if (error.empty()) break;
      if (shutdown.received() || shutdown.wait(std::chrono::milliseconds(0))) return 0;
      if (attempt % 6 == 0) log->warn("waiting for nuno-hal: {}", error);
    }
    service.run();
    log->info("ready");
    while (!shutdown.wait(std::chrono::milliseconds(500))) {
    }
    log->info("shutting down");
    service.stop();
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
