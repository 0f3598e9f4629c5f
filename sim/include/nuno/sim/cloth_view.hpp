#pragma once
// How the handkerchief looks: its triangle mesh for the renderer (red front, green back),
// and how much of its red front shows, from a rendered label image and from the cloth's own
// faces (two independent measures of the same thing).

#include <cstddef>
#include <cstdint>
#include <span>

#include "nuno/sim/cloth.hpp"
#include "nuno/sim/renderer.hpp"

namespace nuno::sim {

/// The cloth's front colour: a saturated red (HSV hue 0 deg, saturation 0.84). Shading
/// scales all three channels alike, so hue and saturation stay and only the value drops,
/// to 0.35 of it at worst (about (77, 12, 12) facing away from the light). Far from the table's
/// blue-grey (115 133 148, saturation 0.22), the white/grey/dark robot and the grey floor
/// and background (saturation below 0.1).
inline constexpr Rgb kClothFrontColor{220, 35, 35};

/// The cloth's back colour: a saturated green (HSV hue 128 deg, saturation 0.78; at worst
/// about (14, 63, 18) in shadow).
inline constexpr Rgb kClothBackColor{40, 180, 50};

/// Builds or updates `mesh` so that it shows `cloth` now: vertices at the particles (world
/// frame), the cloth's triangles (front counter-clockwise), `front` in front, `back` behind
/// (the handkerchief's red and green by default; a garment's: garment_front_color), two-sided.
/// The first call (or one after the particles or colours changed) sizes the mesh; later
/// calls only move its vertices and do not allocate.
void update_cloth_mesh(const Cloth& cloth, TriangleMesh& mesh, Rgb front = kClothFrontColor, Rgb back = kClothBackColor);

/// Pixel counts of one world mesh in a label image from Renderer::render().
struct RedShare {
  std::size_t front_px = 0;  // pixels where the mesh shows its front (red for the cloth)
  std::size_t back_px = 0;   // pixels where it shows its back
  std::size_t image_px = 0;  // all pixels of the image
  /// Share of the visible cloth that is its front: front / (front + back); 0 when none shows.
  double of_cloth() const {
    const std::size_t seen = front_px + back_px;
    return seen == 0 ? 0.0 : static_cast<double>(front_px) / static_cast<double>(seen);
  }
  /// Share of the whole image that is the mesh's front: front / all pixels; 0 for no image.
  double of_image() const { return image_px == 0 ? 0.0 : static_cast<double>(front_px) / static_cast<double>(image_px); }
};

/// Counts the front and back pixels of world mesh `mesh_index` (its index in the
/// world_meshes given to Renderer::render()) in `labels`.
RedShare red_share(std::span<const std::uint8_t> labels, int mesh_index = 0);

/// Camera-independent: the area-weighted share of the cloth's triangles whose normal
/// (front side) has a positive world z component, i.e. whose front faces up. 1 for a flat
/// cloth front up, 0 turned over; about 0.5 for a flat cloth folded in half.
double front_up_share(const Cloth& cloth);

}  // namespace nuno::sim
