// nuno-perception --config FILE: grasp candidates from the head camera on DDS until SIGINT/SIGTERM.

#include <CLI/CLI.hpp>

#include "nuno/common/logging.hpp"
#include "nuno/common/paths.hpp"
#include "nuno/common/signals.hpp"
#include "nuno/common/topics.hpp"
#include "perception_service.hpp"

namespace {

std::string join(const auto& values) {
  std::string text;
  for (const double v : values) text += (text.empty() ? "" : ",") + fmt::format("{}", v);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  nuno::common::ShutdownSignal shutdown;  // first: every thread inherits the blocked signals

  CLI::App app{"nuno-perception: the paper's 10 pick candidates on the cloth's edge and the 2x3 drop points,\n"
               "from the head camera's image_raw, camera_info and pose, published as GraspCandidates.\n"
               "Algorithm and config keys: docs/perception.md."};
  std::string config_path = nuno::common::deploy_path("config/perception.conf").string();
  bool print_config = false;
  app.add_option("-c,--config", config_path, "service config file (INI)")->capture_default_str();
  app.add_flag("--check-config", print_config, "check the config, print the effective settings, exit");
  CLI11_PARSE(app, argc, argv);

  auto log = nuno::common::logger("svc.perception");
  try {
    auto file = nuno::common::ConfigFile::load(config_path);
    const auto settings = nuno::services::parse_perception_settings(file);
    const auto& d = settings.detector;
    const auto& c = d.colors;
    log->info("config {}: robot={} camera={} domain_id={} max_rate_hz={} min_saturation={} min_value={} "
              "red_hue_half_width_deg={} green_hue_min_deg={} green_hue_max_deg={} min_cloth_pixels={} "
              "min_line_pixels={} table_z_m={} drop_row_x_m={} drop_column_y_m={}",
              config_path, settings.robot, settings.camera, settings.domain_id, settings.max_rate_hz, c.min_saturation,
              c.min_value, c.red_hue_half_width_deg, c.green_hue_min_deg, c.green_hue_max_deg, d.min_cloth_pixels,
              d.min_line_pixels, d.table_z_m, join(d.drop_row_x_m), join(d.drop_column_y_m));
    if (print_config) return 0;

    nuno::services::PerceptionService service(settings);
    service.run();
    log->info("ready: publishing {}", nuno::common::topics::grasp_candidates(settings.robot));
    while (!shutdown.wait(std::chrono::milliseconds(500))) {
    }
    log->info("shutting down");
    service.stop();
    const auto stats = service.stats();
    log->info("images received {} processed {} dropped {} malformed {} without camera {}", stats.received,
              stats.processed, stats.dropped, stats.malformed, stats.no_camera);
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
