#pragma once
// The head camera's view of the simulated robot and cloth, drawn by the simulator's own
// renderer: the test images of nuno_perception and its benchmark. The robot stands in its
// initial pose; the label image says which pixels show the cloth's front and back.

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "nuno/hal/robot_model.hpp"
#include "nuno/perception/camera_model.hpp"
#include "nuno/sim/cloth.hpp"
#include "nuno/sim/cloth_view.hpp"
#include "nuno/sim/renderer.hpp"

namespace nuno::perception::testing {

class HeadCameraScene {
 public:
  /// Loads NUNO_URDF_PATH, places every link at the initial joint positions (grippers open).
  HeadCameraScene();

  /// The head camera as the perception service learns it from camera_info and the pose topic.
  const CameraModel& camera() const { return camera_; }

  /// Renders the robot, table and `cloth` (nullptr: no cloth): `rgb` becomes CV_8UC3 in rgb
  /// order; `labels` (width*height) is 1 where the cloth shows its front (red), 2 where it
  /// shows its back (green), 0 elsewhere: sim::Renderer's label image of world mesh 0.
  /// `front` and `back` colour the cloth (a garment's: sim::garment_front_color).
  void render(const sim::Cloth* cloth, cv::Mat& rgb, std::vector<std::uint8_t>& labels,
              sim::Rgb front = sim::kClothFrontColor, sim::Rgb back = sim::kClothBackColor);

 private:
  std::shared_ptr<const hal::RobotModel> model_;
  sim::Renderer renderer_;
  std::vector<Eigen::Isometry3d> link_poses_;
  sim::PinholeCamera pinhole_;
  CameraModel camera_;
  sim::TriangleMesh cloth_mesh_;
  std::vector<std::uint8_t> rgb_;
};

}  // namespace nuno::perception::testing
