#include "nuno/sim/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>
#include <urdf_model/model.h>

namespace nuno::sim {
namespace {

// Winds every triangle of a convex mesh centred on its origin counter-clockwise seen from
// outside, whatever order the generator produced.
void wind_outward(TriangleMesh& mesh) {
  for (auto& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    const Eigen::Vector3f& b = mesh.vertices[t[1]];
    const Eigen::Vector3f& c = mesh.vertices[t[2]];
    if ((b - a).cross(c - a).dot(a + b + c) < 0) std::swap(t[1], t[2]);
  }
}

void add_triangle(TriangleMesh& mesh, std::uint32_t a, std::uint32_t b, std::uint32_t c, Rgb color) {
  mesh.triangles.push_back({a, b, c});
  mesh.colors.push_back(color);
}

Rgb rgb_of(const urdf::Visual& visual) {
  if (!visual.material) return {180, 180, 180};
  const urdf::Color& c = visual.material->color;
  auto byte = [](float v) { return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); };
  return {byte(c.r), byte(c.g), byte(c.b)};
}

}  // namespace

TriangleMesh make_box_mesh(const Eigen::Vector3f& size_m, Rgb color) {
  TriangleMesh mesh;
  const Eigen::Vector3f h = size_m / 2;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  }
  // Two triangles per face; corner indices by bit pattern (x=1, y=2, z=4).
  const std::uint32_t faces[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                     {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  for (const auto& f : faces) {
    add_triangle(mesh, f[0], f[1], f[2], color);
    add_triangle(mesh, f[0], f[2], f[3], color);
  }
  wind_outward(mesh);
  return mesh;
}

TriangleMesh make_cylinder_mesh(float radius_m, float length_m, Rgb color, int segments) {
  TriangleMesh mesh;
  const float hz = length_m / 2;
  const auto n = static_cast<std::uint32_t>(std::max(segments, 3));
  for (std::uint32_t i = 0; i < n; ++i) {
    const float a = 2.0f * std::numbers::pi_v<float> * static_cast<float>(i) / static_cast<float>(n);
    mesh.vertices.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a), -hz);
    mesh.vertices.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a), hz);
  }
  const std::uint32_t bottom = 2 * n, top = 2 * n + 1;
  mesh.vertices.emplace_back(0.0f, 0.0f, -hz);
  mesh.vertices.emplace_back(0.0f, 0.0f, hz);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    add_triangle(mesh, 2 * i, 2 * j, 2 * j + 1, color);
    add_triangle(mesh, 2 * i, 2 * j + 1, 2 * i + 1, color);
    add_triangle(mesh, bottom, 2 * i, 2 * j, color);
    add_triangle(mesh, top, 2 * i + 1, 2 * j + 1, color);
  }
  wind_outward(mesh);
  return mesh;
}

TriangleMesh make_sphere_mesh(float radius_m, Rgb color, int segments) {
  TriangleMesh mesh;
  const auto around = static_cast<std::uint32_t>(std::max(segments, 4));
  const std::uint32_t rings = std::max<std::uint32_t>(around / 2, 2);
  const float pi = std::numbers::pi_v<float>;
  for (std::uint32_t r = 0; r <= rings; ++r) {
    const float polar = pi * static_cast<float>(r) / static_cast<float>(rings);
    for (std::uint32_t i = 0; i < around; ++i) {
      const float azimuth = 2.0f * pi * static_cast<float>(i) / static_cast<float>(around);
      mesh.vertices.emplace_back(radius_m * std::sin(polar) * std::cos(azimuth),
                                 radius_m * std::sin(polar) * std::sin(azimuth), radius_m * std::cos(polar));
    }
  }
  for (std::uint32_t r = 0; r < rings; ++r) {
    for (std::uint32_t i = 0; i < around; ++i) {
      const std::uint32_t j = (i + 1) % around;
      const std::uint32_t a = r * around + i, b = r * around + j;
      const std::uint32_t c = (r + 1) * around + i, d = (r + 1) * around + j;
      if (r != 0) add_triangle(mesh, a, b, d, color);          // the poles' rings collapse
      if (r + 1 != rings) add_triangle(mesh, a, d, c, color);
    }
  }
  wind_outward(mesh);
  return mesh;
}

Renderer::Renderer(RenderOptions options) : options_(options) {
  const float s = static_cast<float>(options_.floor_half_size_m);
  floor_.vertices = {{-s, -s, 0}, {s, -s, 0}, {s, s, 0}, {-s, s, 0}};
  floor_.triangles = {{0, 1, 2}, {0, 2, 3}};
  floor_.colors = {options_.floor_color, options_.floor_color};
  floor_.two_sided = false;  // seen from above only; from below it is culled
  light_world_ = options_.light_towards_world.normalized().cast<float>();
}

void Renderer::add_rigid_mesh(int frame, TriangleMesh mesh) { rigid_.push_back({frame, std::move(mesh)}); }

int Renderer::add_urdf_visuals(const urdf::ModelInterface& urdf, const std::vector<std::string>& frame_links) {
  int added = 0;
  for (std::size_t frame = 0; frame < frame_links.size(); ++frame) {
    const urdf::LinkConstSharedPtr link = urdf.getLink(frame_links[frame]);
    if (!link) continue;
    for (const urdf::VisualSharedPtr& visual : link->visual_array) {
      if (!visual || !visual->geometry) continue;
      const Rgb color = rgb_of(*visual);
      TriangleMesh mesh;
      switch (visual->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(*visual->geometry);
          mesh = make_box_mesh(Eigen::Vector3f(box.dim.x, box.dim.y, box.dim.z), color);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cyl = static_cast<const urdf::Cylinder&>(*visual->geometry);
          mesh = make_cylinder_mesh(static_cast<float>(cyl.radius), static_cast<float>(cyl.length), color);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& sphere = static_cast<const urdf::Sphere&>(*visual->geometry);
          mesh = make_sphere_mesh(static_cast<float>(sphere.radius), color);
          break;
        }
        default:
          continue;  // meshes need files and a loader; the nuno URDF uses primitives only
      }
      const urdf::Pose& o = visual->origin;
      const Eigen::Quaternionf q(static_cast<float>(o.rotation.w), static_cast<float>(o.rotation.x),
                                 static_cast<float>(o.rotation.y), static_cast<float>(o.rotation.z));
      const Eigen::Vector3f p(static_cast<float>(o.position.x), static_cast<float>(o.position.y),
                              static_cast<float>(o.position.z));
      const Eigen::Matrix3f R = q.normalized().toRotationMatrix();
      for (Eigen::Vector3f& v : mesh.vertices) v = R * v + p;  // into the link frame
      add_rigid_mesh(static_cast<int>(frame), std::move(mesh));
      ++added;
    }
  }
  return added;
}

std::size_t Renderer::rigid_triangle_count() const {
  std::size_t n = 0;
  for (const RigidMesh& m : rigid_) n += m.mesh.triangles.size();
  return n;
}

void Renderer::render(const PinholeCamera& camera, std::span<const Eigen::Isometry3d> frame_poses,
                      std::span<const TriangleMesh* const> world_meshes, std::vector<std::uint8_t>& rgb,
                      std::vector<std::uint8_t>* labels) {
  camera_ = camera;
  const auto pixels = static_cast<std::size_t>(camera.width_px) * static_cast<std::size_t>(camera.height_px);
  rgb.resize(pixels * 3);
  inv_depth_.assign(pixels, 0.0f);
  cv::Mat image(camera.height_px, camera.width_px, CV_8UC3, rgb.data());
  image.setTo(cv::Scalar(options_.background.r, options_.background.g, options_.background.b));
  rgb_ = rgb.data();
  labels_ = nullptr;
  if (labels) {
    labels->assign(pixels, 0);
    labels_ = labels->data();
  }

  const Eigen::Isometry3d optical_from_world = camera.world_from_optical.inverse();
  const Eigen::Isometry3f optical_from_world_f = optical_from_world.cast<float>();
  if (options_.floor) draw_mesh(floor_, optical_from_world_f, Eigen::Matrix3f::Identity(), 0);
  for (const RigidMesh& m : rigid_) {
    if (m.frame < 0 || static_cast<std::size_t>(m.frame) >= frame_poses.size()) continue;
    const Eigen::Isometry3d& world_from_frame = frame_poses[static_cast<std::size_t>(m.frame)];
    draw_mesh(m.mesh, (optical_from_world * world_from_frame).cast<float>(),
              world_from_frame.linear().cast<float>(), 0);
  }
  for (std::size_t k = 0; k < world_meshes.size(); ++k) {
    const TriangleMesh* mesh = world_meshes[k];
    // Labels are bytes: meshes past the 126th are drawn unlabelled.
    const std::uint8_t label = k < 127 ? world_mesh_label(static_cast<int>(k), true) : 0;
    if (mesh) draw_mesh(*mesh, optical_from_world_f, Eigen::Matrix3f::Identity(), label);
  }
  rgb_ = nullptr;
  labels_ = nullptr;
}

void Renderer::draw_mesh(const TriangleMesh& mesh, const Eigen::Isometry3f& optical_from_mesh,
                         const Eigen::Matrix3f& world_from_mesh_rotation, std::uint8_t label_base) {
  const float ambient = static_cast<float>(options_.ambient);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3f optical[3] = {optical_from_mesh * mesh.vertices[tri[0]],
                                        optical_from_mesh * mesh.vertices[tri[1]],
                                        optical_from_mesh * mesh.vertices[tri[2]]};
    const Eigen::Vector3f normal_optical = (optical[1] - optical[0]).cross(optical[2] - optical[0]);
    const bool facing_away = normal_optical.dot(optical[0]) >= 0;
    if (facing_away && !mesh.two_sided) continue;
    const Eigen::Vector3f edge1 = mesh.vertices[tri[1]] - mesh.vertices[tri[0]];
    const Eigen::Vector3f edge2 = mesh.vertices[tri[2]] - mesh.vertices[tri[0]];
    Eigen::Vector3f normal_world = (world_from_mesh_rotation * edge1.cross(edge2)).normalized();
    if (facing_away) normal_world = -normal_world;  // the back of an open surface
    const float lambert = std::max(0.0f, normal_world.dot(light_world_));
    const float shade = ambient + (1.0f - ambient) * lambert;
    const std::vector<Rgb>& palette = facing_away && !mesh.back_colors.empty() ? mesh.back_colors : mesh.colors;
    const Rgb base = palette.empty() ? Rgb{180, 180, 180} : palette[std::min(t, palette.size() - 1)];
    auto scale = [shade](std::uint8_t c) {
      return static_cast<std::uint8_t>(std::min(255.0f, static_cast<float>(c) * shade + 0.5f));
    };
    const std::uint8_t label = label_base == 0 ? 0 : static_cast<std::uint8_t>(label_base + (facing_away ? 1 : 0));
    draw_triangle(optical, {scale(base.r), scale(base.g), scale(base.b)}, label);
  }
}

void Renderer::draw_triangle(const Eigen::Vector3f* optical, Rgb shaded, std::uint8_t label) {
  // Clip against the near plane (Sutherland–Hodgman on one plane: at most 4 vertices).
  const float near = static_cast<float>(camera_.near_m);
  Eigen::Vector3f poly[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3f& a = optical[i];
    const Eigen::Vector3f& b = optical[(i + 1) % 3];
    const bool a_in = a.z() >= near, b_in = b.z() >= near;
    if (a_in) poly[n++] = a;
    if (a_in != b_in) poly[n++] = a + (b - a) * ((near - a.z()) / (b.z() - a.z()));
  }
  if (n < 3) return;
  const float fx = static_cast<float>(camera_.fx_px), fy = static_cast<float>(camera_.fy_px);
  // CameraInfo (ROS) puts pixel centres at integer coordinates; the rasterizer samples pixel
  // centres at x + 0.5: shift by half a pixel so the image matches the published K and P.
  const float cx = static_cast<float>(camera_.cx_px) + 0.5f, cy = static_cast<float>(camera_.cy_px) + 0.5f;
  ScreenVertex s[4];
  for (int i = 0; i < n; ++i) {
    const float inv_z = 1.0f / poly[i].z();
    s[i] = {fx * poly[i].x() * inv_z + cx, fy * poly[i].y() * inv_z + cy, inv_z};
  }
  fill(s[0], s[1], s[2], shaded, label);
  if (n == 4) fill(s[0], s[2], s[3], shaded, label);
}

void Renderer::fill(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c, Rgb color,
                    std::uint8_t label) {
  // Edge functions in double: near-clipped triangles project to coordinates far outside
  // the image, where float steps would open cracks along shared edges.
  const double ax = a.x, ay = a.y, bx = b.x, by = b.y, cx = c.x, cy = c.y;
  const double area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  if (std::abs(area) < 1e-12) return;
  const int w = camera_.width_px, h = camera_.height_px;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min({ax, bx, cx}))));
  const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({ax, bx, cx}))));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min({ay, by, cy}))));
  const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({ay, by, cy}))));
  if (x0 > x1 || y0 > y1) return;
  const double inv_area = 1.0 / area;
  // Barycentric weights of a and b at pixel centres, and their steps per pixel.
  const double w0_dx = -(cy - by) * inv_area, w0_dy = (cx - bx) * inv_area;
  const double w1_dx = -(ay - cy) * inv_area, w1_dy = (ax - cx) * inv_area;
  const double px = x0 + 0.5, py = y0 + 0.5;
  double row_w0 = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) * inv_area;
  double row_w1 = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) * inv_area;
  constexpr double kEdge = -1e-9;  // shared edges belong to both triangles: no cracks
  for (int y = y0; y <= y1; ++y) {
    double w0 = row_w0, w1 = row_w1;
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    std::uint8_t* out = rgb_ + (row + static_cast<std::size_t>(x0)) * 3;
    float* depth = inv_depth_.data() + row + x0;
    for (int x = x0; x <= x1; ++x, out += 3, ++depth) {
      const double w2 = 1.0 - w0 - w1;
      if (w0 >= kEdge && w1 >= kEdge && w2 >= kEdge) {
        const auto inv_z = static_cast<float>(w0 * a.inv_z + w1 * b.inv_z + w2 * c.inv_z);
        if (inv_z > *depth) {
          *depth = inv_z;
          out[0] = color.r;
          out[1] = color.g;
          out[2] = color.b;
          if (labels_) labels_[row + static_cast<std::size_t>(x)] = label;
        }
      }
      w0 += w0_dx;
      w1 += w1_dx;
    }
    row_w0 += w0_dy;
    row_w1 += w1_dy;
  }
}

}  // namespace nuno::sim
