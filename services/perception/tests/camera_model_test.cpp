// Pixels to table points and back with the head camera of deploy/urdf/nextage.urdf.

#include <cmath>

#include <gtest/gtest.h>

#include "nuno/perception/camera_model.hpp"
#include "scene.hpp"

namespace nuno::perception {
namespace {

constexpr double kTableZ_m = 0.80;

TEST(CameraModelTest, PixelToTableToPixelReturnsThePixel) {
  const testing::HeadCameraScene scene;
  const CameraModel& camera = scene.camera();
  for (double v = 0; v < camera.height_px; v += 37.5) {
    for (double u = 0; u < camera.width_px; u += 41.3) {
      const auto point = pixel_to_plane(camera, u, v, kTableZ_m);
      ASSERT_TRUE(point) << u << " " << v;
      EXPECT_NEAR(point->z(), kTableZ_m, 1e-9);
      const auto pixel = world_to_pixel(camera, *point);
      ASSERT_TRUE(pixel);
      EXPECT_NEAR(pixel->x(), u, 1e-6);
      EXPECT_NEAR(pixel->y(), v, 1e-6);
    }
  }
}

TEST(CameraModelTest, TableToPixelToTableReturnsThePoint) {
  const testing::HeadCameraScene scene;
  for (double x = 0.30; x <= 0.50; x += 0.05) {
    for (double y = -0.30; y <= 0.30; y += 0.1) {
      const Eigen::Vector3d p(x, y, kTableZ_m);
      const auto pixel = world_to_pixel(scene.camera(), p);
      ASSERT_TRUE(pixel);
      const auto back = pixel_to_plane(scene.camera(), pixel->x(), pixel->y(), kTableZ_m);
      ASSERT_TRUE(back);
      EXPECT_LT((*back - p).norm(), 1e-9);
    }
  }
}

TEST(CameraModelTest, OpticalAxisMeetsTheTableWhereTheUrdfSays) {
  // deploy/urdf/nextage.urdf: at HEAD_JOINT1 = 0 the optical axis meets the table near x = 0.49 m.
  const testing::HeadCameraScene scene;
  const CameraModel& camera = scene.camera();
  const auto centre = pixel_to_plane(camera, camera.cx_px, camera.cy_px, kTableZ_m);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 0.49, 0.02);
  EXPECT_NEAR(centre->y(), 0.0, 1e-6);
  // The image's left is the robot's left (world +y), its bottom nearer the robot.
  EXPECT_GT(pixel_to_plane(camera, 0, camera.cy_px, kTableZ_m)->y(), 0.1);
  EXPECT_LT(pixel_to_plane(camera, camera.cx_px, camera.height_px - 1, kTableZ_m)->x(), centre->x() - 0.1);
}

TEST(CameraModelTest, RaysAwayFromThePlaneAndPointsBehindTheCameraHaveNoImage) {
  CameraModel camera;
  set_intrinsics(camera, 640, 480, {500, 0, 319.5, 0, 500, 239.5, 0, 0, 1});
  camera.world_from_optical = Eigen::Translation3d(0, 0, 1.0) * Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitX());
  // Looking along world +z (up) from z = 1: the plane z = 0.8 is behind.
  EXPECT_FALSE(pixel_to_plane(camera, 319.5, 239.5, 0.8));
  EXPECT_TRUE(pixel_to_plane(camera, 319.5, 239.5, 1.5));
  EXPECT_FALSE(world_to_pixel(camera, {0, 0, 0.5}));
  EXPECT_TRUE(world_to_pixel(camera, {0, 0, 1.5}));
}

}  // namespace
}  // namespace nuno::perception
