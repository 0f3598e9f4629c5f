#pragma once
// A small software renderer for the simulated cameras: flat-shaded triangles with a
// z-buffer, no GL and no display. It draws the URDF's <visual> shapes on their links and
// any extra triangle meshes (the cloth) given in the world frame.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "nuno/hal/driver.hpp"

namespace urdf {
class ModelInterface;
}

namespace nuno::sim {

/// An 8-bit RGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// Triangles with one colour each. Vertices are in the mesh's own frame (a link frame for
/// rigid meshes, the world for extra meshes), metres. A triangle's front is the side from
/// which its corners run counter-clockwise; closed meshes are wound so that their front
/// faces outward, and their back faces are skipped. Which side the camera sees is decided
/// per triangle against the ray from the camera centre.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Rgb> colors;       // one per triangle, seen from the front
  std::vector<Rgb> back_colors;  // two-sided meshes: colour of each triangle seen from behind; empty = colors
  bool two_sided = false;        // true for open surfaces (cloth): draw both faces
};

/// An ideal pinhole camera looking along +z of its optical frame, +x right, +y down.
struct PinholeCamera {
  Eigen::Isometry3d world_from_optical = Eigen::Isometry3d::Identity();
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  double near_m = 0.03;  // nearer geometry is clipped
};

/// The pinhole of a URDF camera (hal::intrinsics_of) whose optical frame is at `world_from_optical`.
inline PinholeCamera pinhole_camera(const hal::CameraIntrinsics& intrinsics,
                                    const Eigen::Isometry3d& world_from_optical) {
  PinholeCamera pinhole;
  pinhole.world_from_optical = world_from_optical;
  pinhole.width_px = intrinsics.width_px;
  pinhole.height_px = intrinsics.height_px;
  pinhole.fx_px = intrinsics.fx_px;
  pinhole.fy_px = intrinsics.fy_px;
  pinhole.cx_px = intrinsics.cx_px;
  pinhole.cy_px = intrinsics.cy_px;
  return pinhole;
}

/// Scene-wide appearance.
struct RenderOptions {
  Rgb background{190, 190, 190};  // neutral grey
  bool floor = true;              // a large plane at world z = 0
  Rgb floor_color{110, 110, 105};
  double floor_half_size_m = 4.0;
  Eigen::Vector3d light_towards_world{0.3, -0.2, 1.0};  // direction to a distant light
  double ambient = 0.35;                                // share of light without direction
};

/// The triangles of basic shapes, centred on their origin: a box of the given edge lengths,
/// a cylinder along z, a sphere. `segments` sets the tessellation around the round ones.
TriangleMesh make_box_mesh(const Eigen::Vector3f& size_m, Rgb color);
TriangleMesh make_cylinder_mesh(float radius_m, float length_m, Rgb color, int segments = 24);
TriangleMesh make_sphere_mesh(float radius_m, Rgb color, int segments = 16);

/// Renders rigid meshes attached to frames plus world-frame meshes. Holds its scratch
/// buffers, so it allocates only when the image size changes; not thread-safe (one caller
/// at a time).
class Renderer {
 public:
  explicit Renderer(RenderOptions options = {});

  /// Attaches `mesh` to frame `frame`: render() places it at frame_poses[frame].
  void add_rigid_mesh(int frame, TriangleMesh mesh);

  /// Adds a mesh for every box, cylinder and sphere <visual> of every URDF link named in
  /// `frame_links` (frame index = position in that list), with the visual's origin and
  /// material colour; mesh visuals are skipped. Returns the number of visuals added.
  int add_urdf_visuals(const urdf::ModelInterface& urdf, const std::vector<std::string>& frame_links);

  /// Draws everything into `rgb` (rgb8, row-major, width*height*3; resized when needed).
  /// `frame_poses` are world poses of the frames (metres); `world_meshes` are drawn as
  /// given, in the world frame (labels tell apart the first 127; later ones get 0).
  ///
  /// With `labels`, also says which surface is nearest in each pixel: `labels` is resized to
  /// width*height (row-major) and each pixel gets 0 when no world mesh is the nearest surface
  /// there (background, floor, robot), 2k+1 when world mesh k (index into `world_meshes`)
  /// shows its front, 2k+2 when it shows its back. See world_mesh_label().
  void render(const PinholeCamera& camera, std::span<const Eigen::Isometry3d> frame_poses,
              std::span<const TriangleMesh* const> world_meshes, std::vector<std::uint8_t>& rgb,
              std::vector<std::uint8_t>* labels = nullptr);

  std::size_t rigid_triangle_count() const;
  const RenderOptions& options() const { return options_; }

 private:
  struct RigidMesh {
    int frame = 0;
    TriangleMesh mesh;
  };
  struct ScreenVertex {
    float x, y, inv_z;  // pixels, and 1/depth for the z-buffer
  };

  // label_base: 0 for unlabelled meshes, else 2k+1 (front; the back is label_base + 1).
  void draw_mesh(const TriangleMesh& mesh, const Eigen::Isometry3f& optical_from_mesh,
                 const Eigen::Matrix3f& world_from_mesh_rotation, std::uint8_t label_base);
  void draw_triangle(const Eigen::Vector3f* optical, Rgb shaded, std::uint8_t label);
  void fill(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c, Rgb color, std::uint8_t label);

  RenderOptions options_;
  std::vector<RigidMesh> rigid_;
  TriangleMesh floor_;
  std::vector<float> inv_depth_;  // z-buffer of 1/depth (0 = nothing drawn), width*height
  PinholeCamera camera_;          // of the frame being drawn
  std::uint8_t* rgb_ = nullptr;     // of the frame being drawn
  std::uint8_t* labels_ = nullptr;  // of the frame being drawn, or null
  Eigen::Vector3f light_world_;
};

/// What Renderer::render() writes in the label image where world mesh `mesh_index` shows
/// its front (`front` = true) or its back: 2k+1 or 2k+2. 0 means no world mesh.
constexpr std::uint8_t world_mesh_label(int mesh_index, bool front) {
  return static_cast<std::uint8_t>(2 * mesh_index + (front ? 1 : 2));
}

}  // namespace nuno::sim
