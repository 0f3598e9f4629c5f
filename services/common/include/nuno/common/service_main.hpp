#pragma once
// What every nuno service's main() shares: the command line (-c/--config FILE,
// --check-config, --robot NAME), loading the config, serving until SIGINT/SIGTERM, and the exit codes
// (0 clean, 1 a bad config or a failure to start, with the reason logged). Once started it
// tells systemd (or `nuno up`) READY=1, then WATCHDOG=1 while its main loop runs and the
// service says it is healthy, as a Type=notify unit with WatchdogSec= expects
// (deploy/systemd/): a service whose own threads stopped turning is killed and restarted.
// The same health, and the messages refused, go out on rt/diagnostics once a second.
// A service supplies only what it does between loading its config and being told to stop.

#include <functional>
#include <string>
#include <utility>

#include "nuno/common/config.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"

namespace nuno::common {

struct ServiceMain {
  std::string log_component;   // "svc.hal"
  std::string description;     // the --help text
  std::string default_config;  // under the deploy folder, e.g. "config/hal-sim.conf"
  std::string check_config_help = "check the config, print the effective settings, exit";
  // The config section whose `robot =` --robot NAME (the unit's %i) sets, or must equal.
  std::string config_section;  // "hal"
};

/// A started service: what stops it, and optionally what says it is unwell.
struct Serving {
  Serving() = default;
  Serving(std::function<void()> stop_service, std::function<std::string()> health_problem = {})
      : stop(std::move(stop_service)), problem(std::move(health_problem)) {}
  std::function<void()> stop;  // empty: exit at once
  // Called from the main loop (every ≤ 500 ms): "" while healthy, else what is wrong. While
  // it is not "", no WATCHDOG=1 is sent and STATUS= says why.
  std::function<std::string()> problem;
  // The service's participant and robot: its health and refused-message counts go out on
  // rt/diagnostics from it (diagnostics.hpp). nullptr: not published.
  DdsNode* node = nullptr;
  std::string robot;
};

/// Called once the config file is loaded: parses and checks it (throwing with the fix),
/// logs the effective settings, then, unless `check_only`, starts serving and returns what
/// stops it. Returns an empty Serving to exit at once (check_only, or a shutdown signal
/// while still starting).
using StartService =
    std::function<Serving(ConfigFile& file, const std::string& config_path, bool check_only, ShutdownSignal& shutdown)>;

/// The whole main(): `return nuno::common::run_service_main(argc, argv, {...}, start);`
int run_service_main(int argc, char** argv, const ServiceMain& service, const StartService& start);

}  // namespace nuno::common
