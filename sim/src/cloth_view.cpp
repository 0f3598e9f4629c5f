#include "nuno/sim/cloth_view.hpp"

#include <algorithm>

#include <Eigen/Geometry>

namespace nuno::sim {

void update_cloth_mesh(const Cloth& cloth, TriangleMesh& mesh, Rgb front, Rgb back) {
  const auto x = cloth.positions();
  const auto triangles = cloth.triangles();
  auto same = [](const Rgb& a, const Rgb& b) { return a.r == b.r && a.g == b.g && a.b == b.b; };
  if (mesh.vertices.size() != x.size() || mesh.triangles.size() != triangles.size() ||
      mesh.colors.size() != triangles.size() || mesh.back_colors.size() != triangles.size() ||
      (!mesh.colors.empty() && (!same(mesh.colors[0], front) || !same(mesh.back_colors[0], back))) ||
      !std::equal(triangles.begin(), triangles.end(), mesh.triangles.begin())) {
    mesh.vertices.resize(x.size());
    mesh.triangles.assign(triangles.begin(), triangles.end());
    mesh.colors.assign(triangles.size(), front);
    mesh.back_colors.assign(triangles.size(), back);
  }
  mesh.two_sided = true;
  for (std::size_t p = 0; p < x.size(); ++p) mesh.vertices[p] = x[p].cast<float>();
}

RedShare red_share(std::span<const std::uint8_t> labels, int mesh_index) {
  const std::uint8_t front = world_mesh_label(mesh_index, true), back = world_mesh_label(mesh_index, false);
  RedShare share;
  share.image_px = labels.size();
  for (const std::uint8_t l : labels) {
    share.front_px += l == front;
    share.back_px += l == back;
  }
  return share;
}

double front_up_share(const Cloth& cloth) {
  const auto x = cloth.positions();
  double up = 0, total = 0;
  for (const auto& [a, b, c] : cloth.triangles()) {
    const Eigen::Vector3d normal = (x[b] - x[a]).cross(x[c] - x[a]);  // length: twice the area
    const double area2 = normal.norm();
    total += area2;
    if (normal.z() > 0) up += area2;
  }
  return total > 0 ? up / total : 0.0;
}

}  // namespace nuno::sim
