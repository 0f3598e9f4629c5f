#include "image_file.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nuno/perception/scene_watch.hpp"

namespace nuno::cli {

std::string save_image(const sensor_msgs::msg::Image& image, const std::string& path) {
  if (const std::string problem = perception::rgb8_problem(image); !problem.empty()) return problem;
  cv::Mat bgr;
  cv::cvtColor(perception::rgb8_view(image), bgr, cv::COLOR_RGB2BGR);
  try {
    if (!cv::imwrite(path, bgr)) return "cannot write " + path;
  } catch (const cv::Exception& e) {
    return "cannot write " + path + ": " + e.what();
  }
  return "";
}

}  // namespace nuno::cli
