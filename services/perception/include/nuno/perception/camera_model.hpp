#pragma once
// The pinhole camera as sensor_msgs/CameraInfo describes it, placed in the world by the
// camera's pose, and the two maps between image pixels and points on the table-top plane.
// Pixel coordinates follow CameraInfo (ROS): the centre of pixel (column i, row j) is at
// (u, v) = (i, j), so the image spans -0.5 .. width - 0.5.

#include <array>
#include <optional>

#include <cmath>

#include <Eigen/Geometry>

namespace nuno::perception {

/// Intrinsics (from CameraInfo's K) and the optical frame's pose in the world (metres).
/// The optical frame looks along +z, +x right, +y down, as in ROS.
struct CameraModel {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  Eigen::Isometry3d world_from_optical = Eigen::Isometry3d::Identity();

  /// True when the intrinsics can project: a positive size, positive finite focal lengths
  /// and a finite principal point.
  bool valid() const {
    return width_px > 0 && height_px > 0 && fx_px > 0 && fy_px > 0 && std::isfinite(fx_px) && std::isfinite(fy_px) &&
           std::isfinite(cx_px) && std::isfinite(cy_px);
  }
};

/// Fills the intrinsics of `camera` from CameraInfo's row-major 3x3 K and the image size.
void set_intrinsics(CameraModel& camera, int width_px, int height_px, const std::array<double, 9>& k);

/// Where the ray through pixel (u_px, v_px) meets the horizontal plane z = plane_z_m (world,
/// metres). nullopt when the ray runs parallel to the plane or meets it behind the camera.
/// Precondition: camera.valid().
std::optional<Eigen::Vector3d> pixel_to_plane(const CameraModel& camera, double u_px, double v_px,
                                              double plane_z_m);

/// The pixel (u, v) at which `point_m` (world, metres) appears; nullopt when the point is
/// not in front of the camera (optical z <= 1 mm). The pixel may lie outside the image.
/// Precondition: camera.valid().
std::optional<Eigen::Vector2d> world_to_pixel(const CameraModel& camera, const Eigen::Vector3d& point_m);

}  // namespace nuno::perception
