#include "nuno/common/service_main.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>

#include <systemd/sd-daemon.h>

#include "nuno/common/diagnostics.hpp"
#include "nuno/common/logging.hpp"
#include "nuno/common/paths.hpp"
#include "nuno/common/rejections.hpp"

namespace nuno::common {

namespace {

// A unit's instance is its robot: nuno-hal@sim1 serves rt/sim1/..., whatever a copied config
// says, or it refuses to start.
void set_instance_robot(ConfigSection& section, const std::string& robot) {
  const auto& entries = section.entries();
  const auto it = std::find_if(entries.begin(), entries.end(), [](const auto& e) { return e.key == "robot"; });
  if (it == entries.end()) {
    section.add({"robot", robot, "--robot"});
  } else if (it->value != robot) {
    throw ConfigError(it->source + ": key 'robot': '" + it->value + "', but this service runs for robot '" + robot +
                      "' (--robot, the unit's instance): the two must be the same (fix: robot = " + robot +
                      ", or leave the key out)");
  }
}

}  // namespace

int run_service_main(int argc, char** argv, const ServiceMain& service, const StartService& start) {
  ShutdownSignal shutdown;  // first: every thread started later inherits the blocked signals

  CLI::App app{service.description};
  std::string config_path = deploy_path(service.default_config).string();
  bool check_only = false;
  app.add_option("-c,--config", config_path, "service config file (INI)")->capture_default_str();
  app.add_flag("--check-config", check_only, service.check_config_help);
  std::string robot;
  app.add_option("--robot", robot,
                 "the robot instance (a unit's %i): the config's [" + service.config_section +
                     "] robot = defaults to it and, if given, must be the same");
  CLI11_PARSE(app, argc, argv);

  auto log = logger(service.log_component);
  try {
    auto file = ConfigFile::load(config_path);
    if (!robot.empty()) set_instance_robot(file.section(service.config_section), robot);
    const Serving serving = start(file, config_path, check_only, shutdown);
    if (!serving.stop) return 0;
    // Readiness and liveness for systemd (Type=notify, WatchdogSec=) and for `nuno up`, which
    // speaks the same protocol; without $NOTIFY_SOCKET these calls do nothing.
    sd_notify(0, "READY=1\nSTATUS=serving");
    std::uint64_t watchdog_us = 0;
    const bool watchdog = sd_watchdog_enabled(0, &watchdog_us) > 0;
    // Ping at a third of the watchdog interval (at least every 500 ms): a late ping is a kill.
    const auto wake = watchdog ? std::min(std::chrono::milliseconds(500),
                                          std::chrono::milliseconds(std::max<std::uint64_t>(watchdog_us / 3000, 1)))
                               : std::chrono::milliseconds(500);
    std::optional<DiagnosticsPublisher> diagnostics;  // after `serving`: gone before its node
    if (serving.node) diagnostics.emplace(*serving.node, std::filesystem::path(argv[0]).filename().string(), serving.robot);
    std::uint64_t refused = 0;
    std::string problem;  // the last one said, "" while healthy
    // Said in the log when it starts and every 5 s while it lasts (its text counts seconds);
    // STATUS= follows every change.
    auto problem_logged = std::chrono::steady_clock::time_point{};
    while (!shutdown.wait(wake)) {
      const std::string now_problem = serving.problem ? serving.problem() : std::string();
      if (now_problem != problem) {
        const auto now = std::chrono::steady_clock::now();
        if (now_problem.empty()) {
          log->info("healthy again");
          sd_notify(0, "STATUS=serving");
        } else {
          if (problem.empty() || now - problem_logged >= std::chrono::seconds(5)) {
            log->error("unhealthy: {} (no watchdog ping while it lasts: a unit with WatchdogSec= is restarted)",
                       now_problem);
            problem_logged = now;
          }
          sd_notifyf(0, "STATUS=unhealthy: %s", now_problem.c_str());
        }
        problem = now_problem;
      }
      if (diagnostics) diagnostics->update(problem);
      if (!problem.empty()) continue;
      if (watchdog) sd_notify(0, "WATCHDOG=1");
      if (const auto now_refused = Rejections::of_process().total(); now_refused != refused) {
        refused = now_refused;
        sd_notifyf(0, "STATUS=serving; %s", Rejections::of_process().summary().c_str());
      }
    }
    sd_notify(0, "STOPPING=1");
    log->info("shutting down");
    serving.stop();
    return 0;
  } catch (const std::exception& e) {
    sd_notifyf(0, "STATUS=failed: %s", e.what());
    log->error("{}", e.what());
    return 1;
  }
}

}  // namespace nuno::common
