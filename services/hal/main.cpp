// nuno-hal --config FILE: serve the configured robot driver on DDS until SIGINT/SIGTERM.

#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "hal_service.hpp"
#include "nuno/common/logging.hpp"
#include "nuno/common/paths.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/hal/registry.hpp"
#include "nuno/sim/sim_driver.hpp"

int main(int argc, char** argv) {
  nuno::common::ShutdownSignal shutdown;  // first: every thread inherits the blocked signals

  CLI::App app{"nuno-hal: serves a NEXTAGE driver (simulation or real robot) on DDS topics.\n"
               "Topics: docs/topics.md. Config keys: docs/configuration.md."};
  std::string config_path = nuno::common::deploy_path("config/hal-sim.conf").string();
  bool print_config = false;
  app.add_option("-c,--config", config_path, "service config file (INI)")->capture_default_str();
  app.add_flag("--check-config", print_config, "check the config and the URDF, print the effective settings, exit");
  CLI11_PARSE(app, argc, argv);

  auto log = nuno::common::logger("svc.hal");
  try {
    auto file = nuno::common::ConfigFile::load(config_path);
    const auto settings = nuno::services::parse_hal_settings(file);
    const auto model = nuno::hal::RobotModel::from_urdf_file(settings.urdf);

    nuno::hal::DriverRegistry registry;
    nuno::sim::register_sim_driver(registry);
    auto driver = registry.create(settings.driver, model, file.section(settings.driver).take_rest_as_driver_config());

    log->info("config {}: robot={} driver={} urdf={} domain_id={} joint_states_rate_hz={} camera_rate_hz={} "
              "gripper_state_rate_hz={} activate_at_start={} realtime_priority={} sim_state_rate_hz={} clock={}",
              config_path, settings.robot, settings.driver, settings.urdf.string(), settings.domain_id,
              settings.joint_states_rate_hz, settings.camera_rate_hz, settings.gripper_state_rate_hz,
              settings.activate_at_start, settings.realtime_priority, settings.sim_state_rate_hz, driver->clock_mode());
    if (print_config) return 0;

    nuno::services::HalService service(settings, std::move(driver));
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
