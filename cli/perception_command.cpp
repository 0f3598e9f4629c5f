// nuno perception show: the current head-camera image with what nuno-perception made of it
// (the enclosing square, the 10 pick candidates and the 6 drop points, numbered as the
// learner's actions; on a garment its 6 fold lines with their grasps), saved as an image,
// and the candidates (or fold lines) printed as a table or JSON.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/time.hpp"
#include "nuno/perception/scene_watch.hpp"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"

namespace nuno::cli {
namespace {

using Candidates = nuno_msgs::msg::GraspCandidates;

struct ShowOptions {
  std::string camera = "head_camera";
  std::string out;
  double wait_s = 5.0;
  bool json = false;
};

/// Text with a dark outline, readable on any background.
void label(cv::Mat& image, const std::string& text, cv::Point at, const cv::Scalar& colour, double scale = 0.45) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

bool finite_pixel(const nuno_msgs::msg::GraspPoint& p) { return std::isfinite(p.u_px()) && std::isfinite(p.v_px()); }

/// The image (BGR) with the square, picks and drops drawn; an error text when it cannot be read.
std::string draw(const sensor_msgs::msg::Image& image, const Candidates& c, cv::Mat& bgr) {
  const bool rgb = image.encoding() == "rgb8";
  if (!rgb && image.encoding() != "bgr8") return "the image is " + image.encoding() + ", not rgb8 or bgr8";
  if (image.step() < 3 * image.width() || image.data().size() != std::size_t(image.step()) * image.height())
    return "the image's data (" + std::to_string(image.data().size()) + " bytes) does not match step x height";
  const cv::Mat view(static_cast<int>(image.height()), static_cast<int>(image.width()), CV_8UC3,
                     const_cast<std::uint8_t*>(image.data().data()), image.step());
  if (rgb) cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
  else bgr = view.clone();

  const cv::Scalar yellow(0, 230, 255), white(255, 255, 255), cyan(255, 230, 0);
  if (c.cloth_found()) {
    cv::rectangle(bgr, cv::Rect2d(c.square_u_px(), c.square_v_px(), c.square_side_px(), c.square_side_px()), yellow, 1,
                  cv::LINE_AA);
  }
  for (std::size_t k = 0; k < c.drops().size(); ++k) {
    const auto& d = c.drops()[k];
    if (!finite_pixel(d)) continue;
    const cv::Point p(static_cast<int>(std::lround(d.u_px())), static_cast<int>(std::lround(d.v_px())));
    cv::drawMarker(bgr, p, cyan, cv::MARKER_TILTED_CROSS, 10, 2, cv::LINE_AA);
    label(bgr, std::to_string(k), p + cv::Point(6, 14), cyan);
  }
  for (std::size_t k = 0; k < c.picks().size(); ++k) {
    const auto& g = c.picks()[k];
    if (!finite_pixel(g)) continue;
    const cv::Point p(static_cast<int>(std::lround(g.u_px())), static_cast<int>(std::lround(g.v_px())));
    cv::circle(bgr, p, 4, white, 2, cv::LINE_AA);
    // Numbers outside the square, away from the cloth.
    const double cu = c.square_u_px() + 0.5 * c.square_side_px(), cv_ = c.square_v_px() + 0.5 * c.square_side_px();
    const cv::Point outward(g.u_px() < cu - 1 ? -16 : (g.u_px() > cu + 1 ? 8 : -4),
                            g.v_px() < cv_ - 1 ? -8 : (g.v_px() > cv_ + 1 ? 16 : 4));
    label(bgr, std::to_string(k), p + outward, white);
  }
  char legend[160];
  std::snprintf(legend, sizeof legend, "t=%d.%03u  picks 0-9 (white)  drops 0-5 (cyan)  red/cloth %.3f  red/image %.3f",
                c.header().stamp().sec(), c.header().stamp().nanosec() / 1000000, c.red_share_of_cloth(),
                c.red_share_of_image());
  label(bgr, c.cloth_found() ? legend : "no cloth in view", {6, 16}, yellow, 0.42);
  return "";
}

/// A garment's fold lines drawn over `bgr`: each line numbered as the folding task's action,
/// its grasps (circles) joined to their put-downs (arrows) for the valid ones.
void draw_fold_lines(const nuno_msgs::msg::FoldLines& f, cv::Mat& bgr) {
  const cv::Scalar colours[] = {{60, 220, 255}, {255, 255, 255}, {255, 200, 60}, {120, 255, 120}, {0, 160, 255}, {255, 120, 255}};
  const auto pixel = [](const nuno_msgs::msg::GraspPoint& p) {
    return cv::Point(static_cast<int>(std::lround(p.u_px())), static_cast<int>(std::lround(p.v_px())));
  };
  for (std::size_t k = 0; k < f.lines().size(); ++k) {
    const auto& line = f.lines()[k];
    const cv::Scalar& colour = colours[k % 6];
    if (!line.valid()) continue;
    cv::line(bgr, pixel(line.start()), pixel(line.end()), colour, 1, cv::LINE_AA);
    label(bgr, std::to_string(k), pixel(line.end()) + cv::Point(4, -4), colour);
    for (std::size_t g = 0; g < line.picks().size() && g < line.drops().size(); ++g) {
      cv::circle(bgr, pixel(line.picks()[g]), 3, colour, 2, cv::LINE_AA);
      cv::arrowedLine(bgr, pixel(line.picks()[g]), pixel(line.drops()[g]), colour, 1, cv::LINE_AA, 0, 0.15);
    }
  }
  char legend[160];
  std::snprintf(legend, sizeof legend, "t=%d.%03u  fold lines 0-5: ", f.header().stamp().sec(),
                f.header().stamp().nanosec() / 1000000);
  std::string names = legend;
  for (std::size_t k = 0; k < f.lines().size(); ++k) names += (k ? ", " : "") + std::to_string(k) + " " + f.lines()[k].name();
  label(bgr, names, {6, 34}, {255, 255, 255}, 0.38);
}

void print_fold_table(const nuno_msgs::msg::FoldLines& f) {
  std::printf("garment_found %s  garment_pixels %u  length %.3f m  width %.3f m  yaw %.3f rad\n",
              f.garment_found() ? "true" : "false", f.garment_pixels(), f.length_m(), f.width_m(), f.yaw_rad());
  std::printf("%-3s %-15s %-5s %23s %23s\n", "#", "fold line", "valid", "grasp 0 -> drop (x, y m)", "grasp 1 -> drop (x, y m)");
  for (std::size_t k = 0; k < f.lines().size(); ++k) {
    const auto& line = f.lines()[k];
    std::printf("%-3zu %-15s %-5s", k, line.name().c_str(), line.valid() ? "yes" : "no");
    for (std::size_t g = 0; g < line.picks().size() && g < line.drops().size(); ++g)
      std::printf("  (%.3f, %.3f)->(%.3f, %.3f)", line.picks()[g].position().x(), line.picks()[g].position().y(),
                  line.drops()[g].position().x(), line.drops()[g].position().y());
    std::printf("\n");
  }
}

void print_table(const Candidates& c) {
  std::printf("stamp %d.%09u  frame %s  cloth_found %s  cloth_pixels %u  red_share_of_cloth %.4f  red_share_of_image %.4f\n",
              c.header().stamp().sec(), c.header().stamp().nanosec(), c.header().frame_id().c_str(),
              c.cloth_found() ? "true" : "false", c.cloth_pixels(), c.red_share_of_cloth(), c.red_share_of_image());
  if (c.cloth_found())
    std::printf("square  u %.1f  v %.1f  side %.1f px\n", c.square_u_px(), c.square_v_px(), c.square_side_px());
  std::printf("%-6s %3s %8s %8s %9s %9s %9s\n", "kind", "#", "u_px", "v_px", "x_m", "y_m", "z_m");
  auto row = [](const char* kind, std::size_t k, const nuno_msgs::msg::GraspPoint& p) {
    std::printf("%-6s %3zu %8.1f %8.1f %9.4f %9.4f %9.4f\n", kind, k, p.u_px(), p.v_px(), p.position().x(),
                p.position().y(), p.position().z());
  };
  for (std::size_t k = 0; k < c.picks().size(); ++k) row("pick", k, c.picks()[k]);
  for (std::size_t k = 0; k < c.drops().size(); ++k) row("drop", k, c.drops()[k]);
}

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}

void print_json(const Candidates& c) {
  auto points = [](const std::vector<nuno_msgs::msg::GraspPoint>& list) {
    std::string text = "[";
    for (std::size_t k = 0; k < list.size(); ++k) {
      const auto& p = list[k];
      text += (k ? ", " : "") + std::string("{\"u_px\": ") + json_number(p.u_px()) + ", \"v_px\": " + json_number(p.v_px()) +
              ", \"x_m\": " + json_number(p.position().x()) + ", \"y_m\": " + json_number(p.position().y()) +
              ", \"z_m\": " + json_number(p.position().z()) + "}";
    }
    return text + "]";
  };
  std::printf("{\"stamp\": {\"sec\": %d, \"nanosec\": %u}, \"frame_id\": \"%s\", \"cloth_found\": %s, \"cloth_pixels\": %u, "
              "\"red_share_of_cloth\": %s, \"red_share_of_image\": %s, "
              "\"square\": {\"u_px\": %s, \"v_px\": %s, \"side_px\": %s}, \"picks\": %s, \"drops\": %s}\n",
              c.header().stamp().sec(), c.header().stamp().nanosec(), c.header().frame_id().c_str(),
              c.cloth_found() ? "true" : "false", c.cloth_pixels(), json_number(c.red_share_of_cloth()).c_str(),
              json_number(c.red_share_of_image()).c_str(), json_number(c.square_u_px()).c_str(),
              json_number(c.square_v_px()).c_str(), json_number(c.square_side_px()).c_str(), points(c.picks()).c_str(),
              points(c.drops()).c_str());
}

void run_show(Context& context, const ShowOptions& options) {
  common::DdsNode node("nuno-cli", context.domain_id);
  perception::SceneWatch watch(node, context.robot, options.camera, context.shutdown, /*fold_lines=*/true);
  const auto pair = watch.wait_for_scene(std::numeric_limits<std::int64_t>::min(),
                                         std::chrono::milliseconds(static_cast<long>(options.wait_s * 1000)));
  if (!pair) {
    if (context.shutdown && context.shutdown->received()) {
      context.exit_code = 130;
      return;
    }
    if (watch.candidates_seen() == 0)
      std::fprintf(stderr, "nuno perception show: no GraspCandidates on %s within %.1f s (fix: start nuno-perception)\n",
                   watch.candidates_topic().c_str(), options.wait_s);
    else if (watch.fold_lines_seen() == 0)
      std::fprintf(stderr,
                   "nuno perception show: no FoldLines on %s within %.1f s (fix: nuno-perception is older than this "
                   "nuno: update and restart it)\n",
                   watch.fold_lines_topic().c_str(), options.wait_s);
    else
      std::fprintf(stderr,
                   "nuno perception show: %llu GraspCandidates but no image of the same stamp on %s within %.1f s "
                   "(fix: check that nuno-hal's camera is on, camera_rate_hz > 0)\n",
                   static_cast<unsigned long long>(watch.candidates_seen()), watch.image_topic().c_str(),
                   options.wait_s);
    context.exit_code = 1;
    return;
  }
  const auto& image = pair->image;
  const auto& found = pair->candidates;
  const bool garment = pair->fold_lines && pair->fold_lines->garment_found() && !found.cloth_found();
  if (options.json) print_json(found);
  else if (garment) print_fold_table(*pair->fold_lines);
  else print_table(found);
  if (options.out.empty()) return;
  cv::Mat bgr;
  if (const std::string error = draw(image, found, bgr); !error.empty()) {
    std::fprintf(stderr, "nuno perception show: %s\n", error.c_str());
    context.exit_code = 1;
    return;
  }
  if (garment) draw_fold_lines(*pair->fold_lines, bgr);
  try {
    if (!cv::imwrite(options.out, bgr)) {
      std::fprintf(stderr, "nuno perception show: cannot write %s\n", options.out.c_str());
      context.exit_code = 1;
      return;
    }
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "nuno perception show: cannot write %s: %s\n", options.out.c_str(), e.what());
    context.exit_code = 1;
    return;
  }
  if (!options.json) std::printf("saved %s\n", options.out.c_str());
}

}  // namespace

void add_perception_commands(CLI::App& app, Context& context) {
  auto* perception =
      app.add_subcommand("perception", "what nuno-perception sees: grasp candidates and drop points, a garment's fold lines");
  perception->require_subcommand(1);
  auto options = std::make_shared<ShowOptions>();
  auto* show = perception->add_subcommand(
      "show", "print the current GraspCandidates and save the matching camera image with the square, the picks (0-9) "
              "and the drop points (0-5) drawn; on a garment (shirt, shorts) its fold lines (0-5) and their grasps instead");
  show->add_option("-o,--out", options->out, "image file to write (PNG, JPEG, ...); none: only print");
  show->add_option("--wait", options->wait_s, "seconds to wait for candidates and their image")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  show->add_option("--camera", options->camera, "camera whose image_raw to pair")->capture_default_str();
  show->add_flag("--json", options->json, "print the candidates as one JSON object instead of a table");
  show->callback([&context, options] { run_show(context, *options); });
}

}  // namespace nuno::cli
