#include "scene.hpp"

#include <urdf_model/model.h>

#include "nuno/hal/driver.hpp"
#include "nuno/hal/kinematics.hpp"
#include "nuno/sim/cloth_view.hpp"

namespace nuno::perception::testing {

HeadCameraScene::HeadCameraScene() : model_(hal::RobotModel::from_urdf_file(NUNO_URDF_PATH)) {
  const std::vector<double> q = model_->initial_positions_rad();
  constexpr double kOpenFinger_m = 0.04;
  std::vector<std::string> links;
  for (const auto& [name, link] : model_->urdf().links_) {
    links.push_back(name);
    link_poses_.push_back(hal::link_pose(*model_, name, q, kOpenFinger_m));
  }
  renderer_.add_urdf_visuals(model_->urdf(), links);

  const hal::CameraSpec& spec = *model_->camera("head_camera");
  const hal::CameraIntrinsics k = hal::intrinsics_of(spec);
  pinhole_ = sim::pinhole_camera(k, hal::link_pose(*model_, spec.optical_frame, q, kOpenFinger_m));
  set_intrinsics(camera_, k.width_px, k.height_px, {k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1});
  camera_.world_from_optical = pinhole_.world_from_optical;
}

void HeadCameraScene::render(const sim::Cloth* cloth, cv::Mat& rgb, std::vector<std::uint8_t>& labels, sim::Rgb front,
                             sim::Rgb back) {
  std::vector<const sim::TriangleMesh*> meshes;
  if (cloth) {
    sim::update_cloth_mesh(*cloth, cloth_mesh_, front, back);
    meshes.push_back(&cloth_mesh_);
  }
  renderer_.render(pinhole_, link_poses_, meshes, rgb_, &labels);
  rgb.create(pinhole_.height_px, pinhole_.width_px, CV_8UC3);
  std::copy(rgb_.begin(), rgb_.end(), rgb.ptr<std::uint8_t>(0));
}

}  // namespace nuno::perception::testing
