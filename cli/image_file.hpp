#pragma once
// Saving camera images the CLI received.

#include <string>

#include "sensor_msgs/msg/Image.h"

namespace nuno::cli {

/// Writes an rgb8 sensor_msgs/Image as PNG (or any format OpenCV infers from the name).
/// Returns an error text, or "" when written.
std::string save_image(const sensor_msgs::msg::Image& image, const std::string& path);

}  // namespace nuno::cli
