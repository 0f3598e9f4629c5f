#include "nuno/common/service_main.hpp"

#include <CLI/CLI.hpp>
#include <chrono>

#include "nuno/common/logging.hpp"
#include "nuno/common/paths.hpp"

namespace nuno::common {

int run_service_main(int argc, char** argv, const ServiceMain& service, const StartService& start) {
  ShutdownSignal shutdown;  // first: every thread started later inherits the blocked signals

  CLI::App app{service.description};
  std::string config_path = deploy_path(service.default_config).string();
  bool check_only = false;
  app.add_option("-c,--config", config_path, "service config file (INI)")->capture_default_str();
  app.add_flag("--check-config", check_only, service.check_config_help);
  CLI11_PARSE(app, argc, argv);

  auto log = logger(service.log_component);
  try {
    auto file = ConfigFile::load(config_path);
    const std::function<void()> stop = start(file, config_path, check_only, shutdown);
    if (!stop) return 0;
    while (!shutdown.wait(std::chrono::milliseconds(500))) {
    }
    log->info("shutting down");
    stop();
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}

}  // namespace nuno::common
