// The software renderer: placement by the pinhole model, occlusion by the z-buffer,
// culling, two-sided surfaces and their labels; and the cloth's view: how much of its red
// front the head camera sees, against the share of its faces that look up.

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <urdf_model/model.h>

#include "nuno/hal/driver.hpp"
#include "nuno/hal/kinematics.hpp"
#include "nuno/hal/robot_model.hpp"
#include "nuno/sim/cloth.hpp"
#include "nuno/sim/cloth_view.hpp"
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

// A square sheet in the plane x = x_m, 0.6 m wide around (y, z) = (0, 1), front (+x
// normal) away from camera_looking_down_x(); red front, green back.
TriangleMesh sheet_at(float x_m) {
  TriangleMesh sheet;
  sheet.vertices = {{x_m, -0.3f, 0.7f}, {x_m, 0.3f, 0.7f}, {x_m, 0.3f, 1.3f}, {x_m, -0.3f, 1.3f}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  sheet.colors = {{255, 0, 0}, {255, 0, 0}};
  sheet.back_colors = {{0, 255, 0}, {0, 255, 0}};
  sheet.two_sided = true;
  return sheet;
}

TEST(RendererTest, TwoSidedMeshesShowTheirBackColoursFromBehind) {
  RenderOptions options;
  options.floor = false;
  Renderer renderer(options);
  TriangleMesh sheet = sheet_at(2);  // its front faces away: the camera sees the back
  const TriangleMesh* meshes[] = {&sheet};
  std::vector<std::uint8_t> rgb;
  renderer.render(camera_looking_down_x(), {}, meshes, rgb);
  EXPECT_TRUE(is_green(pixel(rgb, 80, 60)));
  for (auto& t : sheet.triangles) std::swap(t[1], t[2]);  // now the front faces the camera
  renderer.render(camera_looking_down_x(), {}, meshes, rgb);
  EXPECT_TRUE(is_red(pixel(rgb, 80, 60)));
  sheet.back_colors.clear();  // no back colours: both sides in the front colour
  for (auto& t : sheet.triangles) std::swap(t[1], t[2]);
  renderer.render(camera_looking_down_x(), {}, meshes, rgb);
  EXPECT_TRUE(is_red(pixel(rgb, 80, 60)));
}

TEST(RendererTest, LabelsNameTheNearestWorldMeshAndItsSideBehindRigidOccluders) {
  RenderOptions options;
  options.floor = false;
  Renderer renderer(options);
  // A rigid box (an arm) in front of the left part of the image, at 1.5 m.
  renderer.add_rigid_mesh(0, make_box_mesh({0.1f, 0.2f, 0.2f}, {200, 200, 200}));
  const std::vector<Eigen::Isometry3d> poses = {Eigen::Isometry3d(Eigen::Translation3d(1.5, 0.3, 1))};
  // Mesh 0 at 2 m shows its back; mesh 1, turned to show its front, at 3 m, larger, behind it.
  TriangleMesh back = sheet_at(2);
  TriangleMesh front = sheet_at(3);
  for (auto& v : front.vertices) v.y() *= 3;  // 1.8 m wide: it sticks out on both sides
  for (auto& t : front.triangles) std::swap(t[1], t[2]);
  const TriangleMesh* meshes[] = {&back, &front};
  std::vector<std::uint8_t> rgb, labels;
  renderer.render(camera_looking_down_x(), poses, meshes, rgb, &labels);
  ASSERT_EQ(labels.size(), static_cast<std::size_t>(kWidth * kHeight));
  auto label = [&](int x, int y) { return labels[static_cast<std::size_t>(y) * kWidth + x]; };
  EXPECT_EQ(label(80, 60), world_mesh_label(0, false));  // mesh 0, back: 2
  EXPECT_EQ(label(80, 60), 2);
  EXPECT_EQ(label(105, 60), world_mesh_label(1, true));  // mesh 1 beside mesh 0, front: 3
  EXPECT_EQ(label(105, 60), 3);
  EXPECT_EQ(label(60, 60), 0);  // the box, 0.3 m left at 1.5 m (x = 80 - 20), hides mesh 1
  EXPECT_EQ(label(52, 60), 3);  // just left of the box: mesh 1 again
  EXPECT_EQ(label(80, 2), 0);   // above both sheets: background
  EXPECT_TRUE(is_green(pixel(rgb, 80, 60)));
  EXPECT_TRUE(is_red(pixel(rgb, 105, 60)));
  // Labels only where asked: the same image without them.
  std::vector<std::uint8_t> rgb_without;
  renderer.render(camera_looking_down_x(), poses, meshes, rgb_without);
  EXPECT_EQ(rgb, rgb_without);
}

TEST(RendererTest, RedShareCountsFrontAndBackPixelsOfOneMesh) {
  const std::vector<std::uint8_t> labels = {0, 1, 1, 1, 2, 3, 4, 4};
  const RedShare share = red_share(labels, 0);
  EXPECT_EQ(share.front_px, 3u);
  EXPECT_EQ(share.back_px, 1u);
  EXPECT_EQ(share.image_px, 8u);
  EXPECT_DOUBLE_EQ(share.of_cloth(), 0.75);
  EXPECT_DOUBLE_EQ(share.of_image(), 3.0 / 8);
  EXPECT_DOUBLE_EQ(red_share(labels, 1).of_cloth(), 1.0 / 3);
  EXPECT_EQ(red_share(labels, 5).of_cloth(), 0.0);  // nothing of mesh 5 in view
  EXPECT_EQ(red_share({}, 0).of_image(), 0.0);
}

// The robot in its initial pose, its table, and the cloth, seen by the URDF's head camera.
class HeadCameraScene {
 public:
  HeadCameraScene() : model_(hal::RobotModel::from_urdf_file(NUNO_URDF_PATH)) {
    const hal::CameraSpec* spec = model_->camera("head_camera");
    if (!spec) throw std::runtime_error("no head_camera in " NUNO_URDF_PATH);
    const std::vector<double> q = model_->initial_positions_rad();
    std::vector<std::string> links;
    for (const auto& [name, link] : model_->urdf().links_) {
      links.push_back(name);
      poses_.push_back(hal::link_pose(*model_, name, q));
    }
    renderer_.add_urdf_visuals(model_->urdf(), links);
    const hal::CameraIntrinsics k = hal::intrinsics_of(*spec);
    camera_ = pinhole_camera(k, hal::link_pose(*model_, spec->optical_frame, q));
  }

  /// The red share of the cloth in the head camera's image.
  RedShare red_share_of(const Cloth& cloth) {
    update_cloth_mesh(cloth, mesh_);
    const TriangleMesh* meshes[] = {&mesh_};
    renderer_.render(camera_, poses_, meshes, rgb_, &labels_);
    return red_share(labels_, 0);
  }
  const std::vector<std::uint8_t>& rgb() const { return rgb_; }
  const std::vector<std::uint8_t>& labels() const { return labels_; }

 private:
  std::shared_ptr<const hal::RobotModel> model_;
  Renderer renderer_;
  std::vector<Eigen::Isometry3d> poses_;
  PinholeCamera camera_;
  TriangleMesh mesh_;
  std::vector<std::uint8_t> rgb_, labels_;
};

TEST(ClothViewTest, RedShareSeenByTheHeadCameraMatchesTheFacesForAFlatCloth) {
  HeadCameraScene scene;
  Cloth cloth;
  const Eigen::Vector2d center(0.45, 0.0);
  for (const bool front_up : {true, false}) {
    cloth.reset_flat(center, 0.3, front_up);
    const RedShare seen = scene.red_share_of(cloth);
    EXPECT_GT(seen.front_px + seen.back_px, 10000u) << "the cloth is out of view";
    EXPECT_NEAR(seen.of_cloth(), front_up ? 1.0 : 0.0, 1e-9) << "front_up " << front_up;
    EXPECT_NEAR(front_up_share(cloth), front_up ? 1.0 : 0.0, 1e-9) << "front_up " << front_up;
    EXPECT_NEAR(seen.of_image(), front_up ? static_cast<double>(seen.front_px) / seen.image_px : 0.0, 1e-12);
  }
}

// HSV as OpenCV's full-range conversion: hue in degrees, saturation and value in [0, 1].
struct Hsv {
  double h_deg, s, v;
};
Hsv hsv_of(Rgb c) {
  const double r = c.r / 255.0, g = c.g / 255.0, b = c.b / 255.0;
  const double v = std::max({r, g, b}), lo = std::min({r, g, b}), d = v - lo;
  double h = 0;
  if (d > 0) {
    if (v == r) h = 60 * (g - b) / d;
    else if (v == g) h = 120 + 60 * (b - r) / d;
    else h = 240 + 60 * (r - g) / d;
  }
  if (h < 0) h += 360;
  return {h, v > 0 ? d / v : 0.0, v};
}

// Every cloth pixel (label 1 front, 2 back) clearly red or green, every other pixel neither.
void expect_segmentable_colours(const std::vector<std::uint8_t>& rgb, const std::vector<std::uint8_t>& labels) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const Hsv c = hsv_of({rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]});
    const bool red = (c.h_deg < 15 || c.h_deg > 345) && c.s > 0.6 && c.v > 0.25;
    const bool green = c.h_deg > 100 && c.h_deg < 150 && c.s > 0.6 && c.v > 0.2;
    const bool ok = labels[i] == 1 ? red : labels[i] == 2 ? green : (c.s < 0.45 && !red && !green);
    if (!ok && bad++ < 5) {
      ADD_FAILURE() << "pixel " << i % 640 << "," << i / 640 << " label " << int(labels[i]) << ": rgb " << int(rgb[3 * i])
                    << " " << int(rgb[3 * i + 1]) << " " << int(rgb[3 * i + 2]) << " hsv " << c.h_deg << " " << c.s << " "
                    << c.v;
    }
  }
  EXPECT_EQ(bad, 0u);
}

TEST(ClothViewTest, ClothColoursStayRedAndGreenUnderTheLightAndApartFromTheScene) {
  // A perception service segments by colour from the image alone: every cloth pixel must be
  // clearly red or green, every other pixel (table, robot, floor, background) neither.
  HeadCameraScene scene;
  for (const bool front_up : {true, false}) {
    Cloth cloth;
    cloth.reset_flat({0.45, 0.05}, 0.2, front_up);
    const std::uint32_t corner = 0;  // a corner lifted, so the faces take many angles to the light
    Eigen::Vector3d target = cloth.positions()[corner];
    ASSERT_TRUE(cloth.grasp({&corner, 1}, {&target, 1}));
    for (int k = 1; k <= 60; ++k) {
      target += Eigen::Vector3d(0.001, 0.001, 0.004);
      cloth.move_grasped({&target, 1});
      cloth.step(1.0 / 60);
    }
    const RedShare share = scene.red_share_of(cloth);
    ASSERT_GT(front_up ? share.front_px : share.back_px, 5000u) << "front_up " << front_up;
    expect_segmentable_colours(scene.rgb(), scene.labels());
  }
}

// Moves the grasped particles by `offset` (world, metres) in `seconds`, at constant speed,
// in 1/60 s steps; `arc_m` raises the path by that much at its middle.
void carry(Cloth& cloth, std::vector<Eigen::Vector3d>& target, const Eigen::Vector3d& offset, double seconds,
           double arc_m = 0.0) {
  const std::vector<Eigen::Vector3d> from = target;
  const int steps = static_cast<int>(std::lround(seconds * 60));
  for (int k = 1; k <= steps; ++k) {
    const double u = static_cast<double>(k) / steps;
    for (std::size_t g = 0; g < target.size(); ++g)
      target[g] = from[g] + offset * u + Eigen::Vector3d(0, 0, arc_m * std::sin(M_PI * u));
    ASSERT_TRUE(cloth.move_grasped(target));
    ASSERT_TRUE(cloth.step(1.0 / 60));
  }
}

void settle(Cloth& cloth, double seconds) {
  for (int k = 0, steps = static_cast<int>(std::lround(seconds * 60)); k < steps; ++k) ASSERT_TRUE(cloth.step(1.0 / 60));
}

// Grasps every particle of the cloth's column-0 edge; `target` gets their positions.
void grasp_edge(Cloth& cloth, std::vector<Eigen::Vector3d>& target) {
  const int n = cloth.particles_per_side();
  std::vector<std::uint32_t> edge;
  for (int j = 0; j < n; ++j) edge.push_back(static_cast<std::uint32_t>(j * n));
  target.clear();
  for (const std::uint32_t p : edge) target.push_back(cloth.positions()[p]);
  ASSERT_TRUE(cloth.grasp(edge, target));
}

// The red share a camera above a cloth folded once should see, from the share f of its
// faces that look up: the folded part (f) lies on the rest and hides as much of it, so
// f / (1 - f) of what shows is red, all of it once the fold covers the rest (f >= 1/2).
double seen_from_above_for_one_fold(double f) { return f >= 0.5 ? 1.0 : f / (1.0 - f); }

TEST(ClothViewTest, FoldingAnEdgeAThirdOverShowsAboutHalfItsRedFront) {
  HeadCameraScene scene;
  // Four times softer in bending than the default (0.05 m/N), at which a fold of a third
  // springs partly open after the release (a fold in half stays, see cloth_test).
  ClothSettings settings;
  settings.bend_compliance = 0.2;
  Cloth cloth(settings);
  cloth.reset_flat({0.45, 0.0}, 0.0, /*front_up=*/false);  // green up
  EXPECT_LT(scene.red_share_of(cloth).of_cloth(), 0.01);
  std::vector<Eigen::Vector3d> target;
  grasp_edge(cloth, target);
  // Over an arc to two thirds of the way across, just above the cloth: a fold at one third.
  carry(cloth, target, Eigen::Vector3d(2.0 / 3.0 * cloth.settings().side_m, 0, 0.006), 2.0, 0.16);
  settle(cloth, 0.5);
  cloth.release();
  settle(cloth, 3.0);
  const double seen = scene.red_share_of(cloth).of_cloth();
  const double faces_up = front_up_share(cloth);
  EXPECT_GT(seen, 0.3);
  EXPECT_LT(seen, 0.7);
  EXPECT_NEAR(faces_up, 1.0 / 3.0, 0.05);
  EXPECT_NEAR(seen, seen_from_above_for_one_fold(faces_up), 0.1) << "faces up " << faces_up;
}

// Issue 3 item 8's motion, with the grasp API alone: one edge picked, lifted 0.18 m,
// carried just past the opposite edge, lowered, released. The lifted edge drags the rest
// after it and most of the cloth lands turned over: measured 0.75 seen red with 0.75 of
// the faces up (bend_compliance 0.05; the stiffer 2e-2 landed 1.00 red, 0.87 up). Not a
// single fold (a quarter of what shows stays green), so the one-fold model does not apply.
TEST(ClothViewTest, LiftingAnEdgePastTheOppositeEdgeTurnsTheClothOver) {
  HeadCameraScene scene;
  Cloth cloth;
  cloth.reset_flat({0.45, 0.0}, 0.0, /*front_up=*/false);
  EXPECT_LT(scene.red_share_of(cloth).of_cloth(), 0.01);
  std::vector<Eigen::Vector3d> target;
  grasp_edge(cloth, target);
  constexpr double kLift = 0.18;
  carry(cloth, target, {0, 0, kLift}, 0.5);
  carry(cloth, target, {cloth.settings().side_m + 0.02, 0, 0}, 1.0);
  carry(cloth, target, {0, 0, -(kLift - 0.01)}, 0.5);
  cloth.release();
  settle(cloth, 3.0);
  const double seen = scene.red_share_of(cloth).of_cloth();
  const double faces_up = front_up_share(cloth);
  EXPECT_GT(seen, 0.6);
  EXPECT_GT(faces_up, 0.6);
  for (const auto& p : cloth.positions()) {
    ASSERT_TRUE(p.allFinite());
    ASSERT_GT(p.z(), cloth.settings().table_height_m);
  }
}

}  // namespace
}  // namespace nuno::sim
