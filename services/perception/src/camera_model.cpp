#include "nuno/perception/camera_model.hpp"

#include <cmath>

namespace nuno::perception {

void set_intrinsics(CameraModel& camera, int width_px, int height_px, const std::array<double, 9>& k) {
  camera.width_px = width_px;
  camera.height_px = height_px;
  camera.fx_px = k[0];
  camera.cx_px = k[2];
  camera.fy_px = k[4];
  camera.cy_px = k[5];
}

std::optional<Eigen::Vector3d> pixel_to_plane(const CameraModel& camera, double u_px, double v_px,
                                              double plane_z_m) {
  const Eigen::Vector3d ray_optical((u_px - camera.cx_px) / camera.fx_px, (v_px - camera.cy_px) / camera.fy_px, 1.0);
  const Eigen::Vector3d ray_world = camera.world_from_optical.linear() * ray_optical;
  const Eigen::Vector3d& origin = camera.world_from_optical.translation();
  if (std::abs(ray_world.z()) < 1e-12) return std::nullopt;
  const double s = (plane_z_m - origin.z()) / ray_world.z();  // ray parameter: optical depth, metres
  if (!(s > 0) || !std::isfinite(s)) return std::nullopt;
  return origin + s * ray_world;
}

std::optional<Eigen::Vector2d> world_to_pixel(const CameraModel& camera, const Eigen::Vector3d& point_m) {
  const Eigen::Vector3d p = camera.world_from_optical.inverse() * point_m;
  if (!(p.z() > 1e-3)) return std::nullopt;
  return Eigen::Vector2d(camera.fx_px * p.x() / p.z() + camera.cx_px, camera.fy_px * p.y() / p.z() + camera.cy_px);
}

}  // namespace nuno::perception
