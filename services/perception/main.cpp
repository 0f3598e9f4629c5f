// nuno-perception --config FILE: grasp candidates from the head camera on DDS until SIGINT/SIGTERM.

#include <memory>

#include "nuno/common/logging.hpp"
#include "nuno/common/service_main.hpp"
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
  const nuno::common::ServiceMain service{
      .log_component = "svc.perception",
      .description =
          "nuno-perception: the paper's 10 pick candidates on the cloth's edge and the 2x3 drop points\n"
          "(GraspCandidates), and a garment's 6 fold lines with their grasps (FoldLines), from the head\n"
          "camera's image_raw, camera_info and pose.\n"
          "Algorithm and config keys: docs/perception.md.",
      .default_config = "config/perception.conf",
      .config_section = "perception"};
  return nuno::common::run_service_main(
      argc, argv, service,
      [](nuno::common::ConfigFile& file, const std::string& config_path, bool check_only,
         nuno::common::ShutdownSignal&) -> nuno::common::Serving {
        auto log = nuno::common::logger("svc.perception");
        const auto settings = nuno::services::parse_perception_settings(file);
        const auto& d = settings.detector;
        const auto& c = d.colors;
        log->info(
            "config {}: robot={} camera={} domain_id={} max_rate_hz={} min_saturation={} min_value={} "
            "red_hue_half_width_deg={} green_hue_min_deg={} green_hue_max_deg={} min_cloth_pixels={} "
            "min_line_pixels={} table_z_m={} drop_row_x_m={} drop_column_y_m={}",
            config_path, settings.robot, settings.camera, settings.domain_id, settings.max_rate_hz, c.min_saturation,
            c.min_value, c.red_hue_half_width_deg, c.green_hue_min_deg, c.green_hue_max_deg, d.min_cloth_pixels,
            d.min_line_pixels, d.table_z_m, join(d.drop_row_x_m), join(d.drop_column_y_m));
        if (check_only) return {};

        auto perception = std::make_shared<nuno::services::PerceptionService>(settings);
        perception->run();
        log->info("ready: publishing {} and {}", nuno::common::topics::grasp_candidates(settings.robot),
                  nuno::common::topics::fold_lines(settings.robot));
        nuno::common::Serving serving{[perception, log] {
          perception->stop();
          const auto stats = perception->stats();
          log->info("images received {} processed {} dropped {} malformed {} without camera {} with the newest pose {}",
                    stats.received, stats.processed, stats.dropped, stats.malformed, stats.no_camera,
                    stats.pose_fallbacks);
        }, [perception] { return perception->health_problem(); }};
        serving.node = &perception->node();
        serving.robot = settings.robot;
        return serving;
      });
}
