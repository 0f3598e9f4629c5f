// The software renderer: placement by the pinhole model, occlusion by the z-buffer,
// culling and two-sided surfaces.

#include <vector>

#include <gtest/gtest.h>

#include "nuno/sim/renderer.hpp"

namespace nuno::sim {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;

PinholeCamera camera_looking_down_x() {
  // Optical frame: z forward along world +x, x right along world -y, y down along world -z.
  PinholeCamera camera;
  camera.world_from_optical.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  camera.world_from_optical.translation() << 0, 0, 1;
  camera.width_px = kWidth;
  camera.height_px = kHeight;
  camera.fx_px = camera.fy_px = 100;
  camera.cx_px = kWidth / 2.0;
  camera.cy_px = kHeight / 2.0;
  return camera;
}

Rgb pixel(const std::vector<std::uint8_t>& rgb, int x, int y) {
  const std::size_t i = (static_cast<std::size_t>(y) * kWidth + static_cast<std::size_t>(x)) * 3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

bool is_red(Rgb c) { return c.r > 60 && c.g < 20 && c.b < 20; }
bool is_green(Rgb c) { return c.g > 60 && c.r < 20 && c.b < 20; }
bool is_background(Rgb c, const RenderOptions& o) {
  return c.r == o.background.r && c.g == o.background.g && c.b == o.background.b;
}

TEST(RendererTest, DrawsABoxWhereThePinholeModelPutsIt) {
  RenderOptions options;
  options.floor = false;
  Renderer renderer(options);
  renderer.add_rigid_mesh(0, make_box_mesh({0.2f, 0.2f, 0.2f}, {255, 0, 0}));
  // Box centre 2 m ahead and 0.5 m to the left (world +y) of the camera: image x = 80 - 25.
  const std::vector<Eigen::Isometry3d> poses = {Eigen::Isometry3d(Eigen::Translation3d(2, 0.5, 1))};
  std::vector<std::uint8_t> rgb;
  renderer.render(camera_looking_down_x(), poses, {}, rgb);
  ASSERT_EQ(rgb.size(), static_cast<std::size_t>(kWidth * kHeight * 3));
  EXPECT_TRUE(is_red(pixel(rgb, 55, 60)));
  EXPECT_TRUE(is_background(pixel(rgb, 80, 60), options));
  EXPECT_TRUE(is_background(pixel(rgb, 55 + 12, 60), options));  // the front face spans x = 48..59
}

TEST(RendererTest, NearerGeometryHidesFartherWhateverTheDrawingOrder) {
  RenderOptions options;
  options.floor = false;
  for (int order = 0; order < 2; ++order) {
    Renderer renderer(options);
    const TriangleMesh near_box = make_box_mesh({0.2f, 0.2f, 0.2f}, {0, 255, 0});
    const TriangleMesh far_box = make_box_mesh({1.0f, 1.0f, 1.0f}, {255, 0, 0});
    if (order == 0) {
      renderer.add_rigid_mesh(0, near_box);
      renderer.add_rigid_mesh(1, far_box);
    } else {
      renderer.add_rigid_mesh(1, far_box);
      renderer.add_rigid_mesh(0, near_box);
    }
    const std::vector<Eigen::Isometry3d> poses = {Eigen::Isometry3d(Eigen::Translation3d(1.5, 0, 1)),
                                                  Eigen::Isometry3d(Eigen::Translation3d(4, 0, 1))};
    std::vector<std::uint8_t> rgb;
    renderer.render(camera_looking_down_x(), poses, {}, rgb);
    EXPECT_TRUE(is_green(pixel(rgb, 80, 60))) << "order " << order;
    EXPECT_TRUE(is_red(pixel(rgb, 80 + 10, 60))) << "order " << order;
  }
}

TEST(RendererTest, OpenSurfacesShowBothFacesClosedOnesOnlyTheirFront) {
  RenderOptions options;
  options.floor = false;
  Renderer renderer(options);
  // A square facing away from the camera (normal +x, camera looks along +x).
  TriangleMesh sheet;
  sheet.vertices = {{2, -0.3f, 0.7f}, {2, 0.3f, 0.7f}, {2, 0.3f, 1.3f}, {2, -0.3f, 1.3f}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  sheet.colors = {{255, 0, 0}, {255, 0, 0}};
  std::vector<std::uint8_t> rgb;
  const TriangleMesh* meshes[] = {&sheet};
  sheet.two_sided = false;
  renderer.render(camera_looking_down_x(), {}, meshes, rgb);
  EXPECT_TRUE(is_background(pixel(rgb, 80, 60), options));
  sheet.two_sided = true;
  renderer.render(camera_looking_down_x(), {}, meshes, rgb);
  EXPECT_TRUE(is_red(pixel(rgb, 80, 60)));
}

TEST(RendererTest, ClipsGeometryBehindTheCamera) {
  RenderOptions options;
  options.floor = false;
  Renderer renderer(options);
  // A long box from behind the camera to 3 m ahead, below the optical axis.
  renderer.add_rigid_mesh(0, make_box_mesh({6.0f, 0.4f, 0.2f}, {0, 255, 0}));
  const std::vector<Eigen::Isometry3d> poses = {Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.7))};
  std::vector<std::uint8_t> rgb;
  renderer.render(camera_looking_down_x(), poses, {}, rgb);
  EXPECT_TRUE(is_green(pixel(rgb, 80, kHeight - 2)));  // the near part fills the bottom
  EXPECT_TRUE(is_background(pixel(rgb, 80, 5), options));
}

TEST(RendererTest, ShapesFromTheirGeneratorsAreClosedAndOutwardWound) {
  for (const TriangleMesh& mesh : {make_box_mesh({1, 2, 3}, {}), make_cylinder_mesh(0.5f, 1.0f, {}),
                                   make_sphere_mesh(0.5f, {})}) {
    ASSERT_EQ(mesh.triangles.size(), mesh.colors.size());
    // Divergence theorem: a closed, outward-wound mesh encloses a positive volume.
    double volume = 0;
    for (const auto& t : mesh.triangles) {
      volume += mesh.vertices[t[0]].cast<double>().dot(
                    mesh.vertices[t[1]].cast<double>().cross(mesh.vertices[t[2]].cast<double>())) / 6.0;
    }
    EXPECT_GT(volume, 0);
  }
  double box_volume = 0;
  const TriangleMesh box = make_box_mesh({1, 2, 3}, {});
  for (const auto& t : box.triangles) {
    box_volume += box.vertices[t[0]].cast<double>().dot(
                      box.vertices[t[1]].cast<double>().cross(box.vertices[t[2]].cast<double>())) / 6.0;
  }
  EXPECT_NEAR(box_volume, 6.0, 1e-6);
}

}  // namespace
}  // namespace nuno::sim
