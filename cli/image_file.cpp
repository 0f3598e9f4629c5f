#include "image_file.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace nuno::cli {

std::string save_image(const sensor_msgs::msg::Image& image, const std::string& path) {
  if (image.encoding() != "rgb8")
    return "the image is " + image.encoding() + ", not rgb8";
  if (image.step() < 3 * image.width() || image.data().size() != std::size_t(image.step()) * image.height())
    return "the image's data (" + std::to_string(image.data().size()) + " bytes) does not match step x height";
  const cv::Mat rgb(static_cast<int>(image.height()), static_cast<int>(image.width()), CV_8UC3,
                    const_cast<std::uint8_t*>(image.data().data()), image.step());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  try {
    if (!cv::imwrite(path, bgr)) return "cannot write " + path;
  } catch (const cv::Exception& e) {
    return "cannot write " + path + ": " + e.what();
  }
  return "";
}

}  // namespace nuno::cli
