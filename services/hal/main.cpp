// nuno-hal --config FILE: serve the configured robot driver on DDS until SIGINT/SIGTERM.

#include <algorithm>
#include <memory>

#include "hal_service.hpp"
#include "nuno/common/logging.hpp"
#include "nuno/common/service_main.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/sim/sim_driver.hpp"
#ifdef NUNO_HAVE_NEXTAGE_ROS1
#include "nuno/nextage_ros1/driver.hpp"
#endif

int main(int argc, char** argv) {
  const nuno::common::ServiceMain service{
      .log_component = "svc.hal",
      .description =
          "nuno-hal: serves a NEXTAGE driver (simulation or real robot) on DDS topics.\n"
          "Topics: docs/topics.md. Config keys: docs/configuration.md.",
      .default_config = "config/hal-sim.conf",
      .check_config_help = "check the config and the URDF, print the effective settings, exit",
      .config_section = "hal"};
  return nuno::common::run_service_main(
      argc, argv, service,
      [](nuno::common::ConfigFile& file, const std::string& config_path, bool check_only,
         nuno::common::ShutdownSignal&) -> nuno::common::Serving {
        nuno::hal::DriverRegistry registry;
        nuno::sim::register_sim_driver(registry);
#ifdef NUNO_HAVE_NEXTAGE_ROS1
        nuno::nextage_ros1::register_nextage_ros1_driver(registry);
#endif
        // nextage-ros1 is known even in a build without it (-DNUNO_NEXTAGE_ROS1=OFF), so that
        // a config keeps its [nextage-ros1] section while it runs the simulation.
        auto known_drivers = registry.names();
        if (std::find(known_drivers.begin(), known_drivers.end(), "nextage-ros1") == known_drivers.end())
          known_drivers.push_back("nextage-ros1");
        const auto settings = nuno::services::parse_hal_settings(file, known_drivers);
        const auto model = nuno::hal::RobotModel::from_urdf_file(settings.urdf);
        auto driver =
            registry.create(settings.driver, model, file.section(settings.driver).take_rest_as_driver_config());

        nuno::common::logger("svc.hal")->info(
            "config {}: robot={} driver={} urdf={} domain_id={} joint_states_rate_hz={} camera_rate_hz={} "
            "gripper_state_rate_hz={} activate_at_start={} realtime_priority={} sim_state_rate_hz={} clock={}",
            config_path, settings.robot, settings.driver, settings.urdf.string(), settings.domain_id,
            settings.joint_states_rate_hz, settings.camera_rate_hz, settings.gripper_state_rate_hz,
            settings.activate_at_start, settings.realtime_priority, settings.sim_state_rate_hz, driver->clock_mode());
        if (check_only) return {};

        auto hal = std::make_shared<nuno::services::HalService>(settings, std::move(driver));
        hal->run();
        nuno::common::logger("svc.hal")->info("ready");
        nuno::common::Serving serving{[hal] { hal->stop(); }, [hal] { return hal->health_problem(); }};
        serving.node = &hal->node();
        serving.robot = settings.robot;
        return serving;
      });
}
