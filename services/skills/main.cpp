// nuno-skills --config FILE: serve SkillRequests with the robot nuno-hal serves, until SIGINT/SIGTERM.

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "nuno/common/logging.hpp"
#include "nuno/common/service_main.hpp"
#include "skills_service.hpp"

int main(int argc, char** argv) {
  const nuno::common::ServiceMain service{
      .log_component = "svc.skills",
      .description =
          "nuno-skills: turns SkillRequests (pick-and-place, random episode resets) into arm motions\n"
          "executed by nuno-hal. Topics: docs/topics.md. Config keys and the motion: docs/skills.md.",
      .default_config = "config/skills.conf",
      .config_section = "skills"};
  return nuno::common::run_service_main(
      argc, argv, service,
      [](nuno::common::ConfigFile& file, const std::string& config_path, bool check_only,
         nuno::common::ShutdownSignal& shutdown) -> nuno::common::Serving {
        auto log = nuno::common::logger("svc.skills");
        const auto s = nuno::services::parse_skills_settings(file);
        const auto& p = s.planner;
        log->info(
            "config {}: robot={} domain_id={} settle_s={} step_timeout_margin_s={} candidates_timeout_s={} "
            "random_attempts={} max_count={} max_queued={}",
            config_path, s.robot, s.domain_id, s.settle_s, s.step_timeout_margin_s, s.candidates_timeout_s,
            s.random_attempts, s.max_count, s.max_queued);
        log->info(
            "planner: arms {}/{} approach_height_m={} grasp_height_m={} lift_height_m={} release_height_m={} "
            "velocity_scale={} tool_speed_m_s={} min_segment_s={} waypoint_spacing_m={} return_home={} "
            "ik_restarts={} ik_max_iterations={} yaw_samples={} max_tilt_deg={:.1f} tilt_step_deg={:.1f}",
            p.left_group, p.right_group, p.approach_height_m, p.grasp_height_m, p.lift_height_m, p.release_height_m,
            p.velocity_scale, p.tool_speed_m_s, p.min_segment_s, p.waypoint_spacing_m, p.return_home, p.ik.restarts,
            p.ik.max_iterations, p.ik.yaw_samples, p.ik.max_tilt_rad * 180 / M_PI, p.ik.tilt_step_rad * 180 / M_PI);
        if (check_only) return {};

        auto skills = std::make_shared<nuno::services::SkillsService>(s, &shutdown);
        // nuno-hal may start later than us: keep waiting for it, saying so now and then. A
        // description the planner cannot use will not get better by waiting: exit 1 with why.
        using Kind = nuno::services::SkillsService::Connection::Kind;
        for (int attempt = 0;; ++attempt) {
          const auto connection = skills->connect(std::chrono::seconds(5));
          if (connection.kind == Kind::Connected) break;
          if (connection.kind == Kind::Unusable) throw std::runtime_error(config_path + ": " + connection.reason);
          if (shutdown.received() || shutdown.wait(std::chrono::milliseconds(0))) return {};
          if (attempt % 6 == 0) log->warn("waiting for nuno-hal: {}", connection.reason);
        }
        skills->run();
        log->info("ready");
        nuno::common::Serving serving{[skills] { skills->stop(); }, [skills] { return skills->health_problem(); }};
        serving.node = &skills->node();
        serving.robot = s.robot;
        return serving;
      });
}
