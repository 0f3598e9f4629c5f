#include "nuno/sim/garment.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace nuno::sim {
namespace {

constexpr std::array<GridFold, 3> kShirtFolds{{
    {"left-side", 1, 15.0, +1},   // the left sleeve and 3 of the body's 14 cells, laid over the body
    {"right-side", 1, 7.0, -1},   // the same on the right
    {"bottom-half", 0, 8.0, -1},  // then the hem up onto the collar
}};
constexpr std::array<GridFold, 2> kShortsFolds{{
    {"centre", 1, 10.0, +1},      // the left leg over the right
    {"bottom-half", 0, 8.0, -1},  // the hems up onto the waistband
}};

constexpr double kGarmentBendCompliance = 1.0;
constexpr double kGarmentLayerRub_m = 0.002;

ClothOutline outline_of(int columns, int rows, auto is_cloth) {
  ClothOutline o;
  o.columns = columns;
  o.rows = rows;
  o.cells.assign(static_cast<std::size_t>(columns * rows), 0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) o.cells[static_cast<std::size_t>(j * columns + i)] = is_cloth(i, j) ? 1 : 0;
  return o;
}

// Where reset_flat puts grid place (i, j) of a grid of `columns` x `rows` places laid front up
// as `layout` says.
Eigen::Vector2d laid_xy(double i, double j, int columns, int rows, double spacing_m, const GarmentLayout& layout) {
  const double u = (i - 0.5 * (columns - 1)) * spacing_m;
  const double v = (j - 0.5 * (rows - 1)) * spacing_m;
  const double c = std::cos(layout.yaw_rad), s = std::sin(layout.yaw_rad);
  return layout.center_xy_m + Eigen::Vector2d(c * u - s * v, s * u + c * v);
}

// Fills the triangles' silhouette, seen from above, into `grid` (cols x rows cells of
// `cell_m` from `origin`) with `bit`.
void fill_silhouette(std::span<const std::array<std::uint32_t, 3>> triangles, auto xy_of, const Eigen::Vector2d& origin,
                     double cell_m, int cols, int rows, std::uint8_t bit, std::vector<std::uint8_t>& grid) {
  for (const auto& t : triangles) {
    const Eigen::Vector2d a = xy_of(t[0]), b = xy_of(t[1]), c = xy_of(t[2]);
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    const Eigen::Vector2d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    const int i0 = std::max(0, static_cast<int>(std::floor((lo.x() - origin.x()) / cell_m)));
    const int i1 = std::min(cols - 1, static_cast<int>(std::floor((hi.x() - origin.x()) / cell_m)));
    const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - origin.y()) / cell_m)));
    const int j1 = std::min(rows - 1, static_cast<int>(std::floor((hi.y() - origin.y()) / cell_m)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p = origin + cell_m * Eigen::Vector2d(i + 0.5, j + 0.5);
        auto edge = [&](const Eigen::Vector2d& e0, const Eigen::Vector2d& e1) {
          return ((e1 - e0).x() * (p - e0).y() - (e1 - e0).y() * (p - e0).x()) * area;
        };
        if (edge(a, b) >= 0 && edge(b, c) >= 0 && edge(c, a) >= 0)
          grid[static_cast<std::size_t>(j * cols + i)] |= bit;
      }
  }
}

}  // namespace

std::optional<Garment> garment_from_string(std::string_view name) {
  for (std::size_t k = 0; k < kGarmentNames.size(); ++k)
    if (kGarmentNames[k] == name) return static_cast<Garment>(k);
  return std::nullopt;
}

ClothOutline garment_outline(Garment g) {
  if (g == Garment::Shirt) {
    // Local x (columns 0..15) from the hem to the collar, local y (rows 0..21) across.
    return outline_of(16, 22, [](int i, int j) {
      const bool body = j >= 4 && j < 18;
      const bool sleeve = !body && i >= 10;
      const bool neck = i >= 14 && j >= 8 && j < 14;
      return (body || sleeve) && !neck;
    });
  }
  // Shorts: the waistband's 7 columns across the whole width, the legs below, apart.
  return outline_of(16, 20, [](int i, int j) { return i >= 9 || j < 9 || j >= 11; });
}

ClothSettings garment_cloth_settings(Garment g, const ClothSettings& base) {
  ClothSettings s = base;
  s.outline = garment_outline(g);
  std::size_t cells = 0;
  for (const std::uint8_t c : s.outline.cells) cells += c;
  // Light cotton of the handkerchief's areal density (0.05 kg over 0.35 m x 0.35 m), doubled:
  // a garment's fabric is heavier than a handkerchief's.
  const double cell_area_m2 = std::pow(base.side_m / (base.particles_per_side - 1), 2);
  s.mass_kg = 2.0 * base.mass_kg / (base.side_m * base.side_m) * static_cast<double>(cells) * cell_area_m2;
  // Softer across two cells than the handkerchief: a garment's narrow folds (3 cells of body
  // beside a sleeve) sprang open at the handkerchief's 0.05.
  s.bend_compliance = kGarmentBendCompliance;
  // Folded layers rub on each other: a fold laid over another does not drag it along.
  s.layer_rub_m = kGarmentLayerRub_m;
  return s;
}

Rgb garment_front_color(Garment g) { return g == Garment::Shirt ? Rgb{45, 95, 215} : Rgb{230, 140, 30}; }
Rgb garment_back_color(Garment g) { return g == Garment::Shirt ? Rgb{120, 160, 240} : Rgb{245, 195, 110}; }

std::span<const GridFold> garment_folds(Garment g) {
  if (g == Garment::Shirt) return kShirtFolds;
  return kShortsFolds;
}

std::vector<Eigen::Vector2d> folded_goal_xy(std::span<const int> grid_columns, std::span<const int> grid_rows, int columns,
                                            int rows, double spacing_m, Garment g, const GarmentLayout& layout) {
  std::vector<Eigen::Vector2d> goal(grid_columns.size());
  for (std::size_t p = 0; p < goal.size(); ++p) {
    double place[2] = {static_cast<double>(grid_columns[p]), static_cast<double>(grid_rows[p])};
    for (const GridFold& f : garment_folds(g)) {
      double& x = place[f.axis];
      if ((x - f.at) * f.moving_side > 0) x = 2 * f.at - x;
    }
    goal[p] = laid_xy(place[0], place[1], columns, rows, spacing_m, layout);
  }
  return goal;
}

std::vector<Eigen::Vector2d> folded_goal_xy(const Cloth& cloth, Garment g, const GarmentLayout& layout) {
  std::vector<int> columns(cloth.particle_count()), rows(cloth.particle_count());
  for (std::uint32_t p = 0; p < cloth.particle_count(); ++p) {
    columns[p] = cloth.grid_column(p);
    rows[p] = cloth.grid_row(p);
  }
  return folded_goal_xy(columns, rows, cloth.grid_columns(), cloth.grid_rows(), cloth.spacing_m(), g, layout);
}

FoldTruth fold_truth(std::span<const Eigen::Vector3d> positions_m, std::span<const int> grid_columns,
                     std::span<const int> grid_rows, int columns, int rows, std::span<const GridFold> folds,
                     std::span<const std::array<std::uint32_t, 3>> triangles, std::span<const Eigen::Vector2d> goal_xy,
                     std::vector<std::uint8_t>& scratch) {
  const std::size_t count = positions_m.size();
  if (grid_columns.size() != count || grid_rows.size() != count || goal_xy.size() != count)
    throw std::invalid_argument("fold_truth: positions, grid places and goal differ in length");
  // A cloth that blew up has no fold to measure (and no silhouette grid to size): 1 m off.
  for (std::size_t p = 0; p < count; ++p)
    if (!positions_m[p].allFinite() || !goal_xy[p].allFinite()) return FoldTruth{std::vector<double>(folds.size(), 1.0), 0.0, false};
  std::vector<int> at_place(static_cast<std::size_t>(columns * rows), -1);
  for (std::size_t p = 0; p < count; ++p) at_place[static_cast<std::size_t>(grid_rows[p] * columns + grid_columns[p])] = static_cast<int>(p);

  FoldTruth truth;
  for (const GridFold& f : folds) {
    double sum = 0;
    std::size_t pairs = 0;
    for (std::size_t p = 0; p < count; ++p) {
      int place[2] = {grid_columns[p], grid_rows[p]};
      if ((place[f.axis] - f.at) * f.moving_side <= 0) continue;
      place[f.axis] = static_cast<int>(std::lround(2 * f.at - place[f.axis]));
      if (place[0] < 0 || place[1] < 0 || place[0] >= columns || place[1] >= rows) continue;
      const int q = at_place[static_cast<std::size_t>(place[1] * columns + place[0])];
      if (q < 0) continue;
      sum += (positions_m[p].head<2>() - positions_m[static_cast<std::size_t>(q)].head<2>()).norm();
      ++pairs;
    }
    truth.fold_distances_m.push_back(pairs ? sum / static_cast<double>(pairs) : 0.0);
  }

  // The goal laid where the garment lies: the rigid motion (turn and shift in the table
  // plane) that best maps each particle's goal place onto where it is (least squares), so
  // that a folded garment lying a little turned counts as folded.
  Eigen::Vector2d goal_mean = Eigen::Vector2d::Zero(), mean = Eigen::Vector2d::Zero();
  for (std::size_t p = 0; p < count; ++p) {
    goal_mean += goal_xy[p];
    mean += positions_m[p].head<2>();
  }
  goal_mean /= static_cast<double>(std::max<std::size_t>(count, 1));
  mean /= static_cast<double>(std::max<std::size_t>(count, 1));
  double dot = 0, cross = 0;
  for (std::size_t p = 0; p < count; ++p) {
    const Eigen::Vector2d a = goal_xy[p] - goal_mean, b = positions_m[p].head<2>() - mean;
    dot += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
  }
  const Eigen::Rotation2Dd turn(std::atan2(cross, dot));
  std::vector<Eigen::Vector2d> placed_goal(count);
  for (std::size_t p = 0; p < count; ++p) placed_goal[p] = mean + turn * (goal_xy[p] - goal_mean);

  // Both silhouettes on one grid covering both.
  constexpr double kCell_m = 0.0025;
  Eigen::Vector2d lo = placed_goal.empty() ? Eigen::Vector2d::Zero() : placed_goal[0], hi = lo;
  for (std::size_t p = 0; p < count; ++p) {
    lo = lo.cwiseMin(placed_goal[p]).cwiseMin(positions_m[p].head<2>());
    hi = hi.cwiseMax(placed_goal[p]).cwiseMax(positions_m[p].head<2>());
  }
  const int cols = static_cast<int>(std::ceil((hi.x() - lo.x()) / kCell_m)) + 1;
  const int rws = static_cast<int>(std::ceil((hi.y() - lo.y()) / kCell_m)) + 1;
  scratch.assign(static_cast<std::size_t>(cols) * static_cast<std::size_t>(rws), 0);
  fill_silhouette(triangles, [&](std::uint32_t p) -> Eigen::Vector2d { return positions_m[p].head<2>(); }, lo, kCell_m, cols,
                  rws, 1, scratch);
  fill_silhouette(triangles, [&](std::uint32_t p) -> Eigen::Vector2d { return placed_goal[p]; }, lo, kCell_m, cols, rws, 2,
                  scratch);
  std::size_t both = 0, either = 0;
  for (const std::uint8_t c : scratch) {
    both += c == 3;
    either += c != 0;
  }
  truth.goal_silhouette_iou = either ? static_cast<double>(both) / static_cast<double>(either) : 0.0;
  truth.folded = truth.goal_silhouette_iou >= kFoldedIou &&
                 std::all_of(truth.fold_distances_m.begin(), truth.fold_distances_m.end(),
                             [](double d) { return d <= kFoldedDistance_m; });
  return truth;
}

FoldTruth fold_truth(const Cloth& cloth, Garment g, const GarmentLayout& layout) {
  std::vector<int> columns(cloth.particle_count()), rows(cloth.particle_count());
  for (std::uint32_t p = 0; p < cloth.particle_count(); ++p) {
    columns[p] = cloth.grid_column(p);
    rows[p] = cloth.grid_row(p);
  }
  std::vector<std::uint8_t> scratch;
  const std::vector<Eigen::Vector2d> goal =
      folded_goal_xy(columns, rows, cloth.grid_columns(), cloth.grid_rows(), cloth.spacing_m(), g, layout);
  return fold_truth(cloth.positions(), columns, rows, cloth.grid_columns(), cloth.grid_rows(), garment_folds(g),
                    cloth.triangles(), goal, scratch);
}

bool fold_by_hand(Cloth& cloth, std::span<const Eigen::Vector3d> picks, std::span<const Eigen::Vector3d> drops) {
  constexpr double kDt = 1.0 / 60.0, kGrip_m = 0.02, kLayer_m = 0.01;
  // The arc rises to this share of the grip's distance from the line: a little slack, so that
  // the flap does not pull its crease (and the garment) toward the grip. The robot's fold
  // (skills::FoldMotionSettings) uses the same 0.9 and 1 cm: change both together.
  constexpr double kArcShare = 0.9;
  if (picks.size() != drops.size() || picks.empty()) return false;
  const auto x = cloth.positions();
  std::vector<std::uint32_t> held;
  std::vector<Eigen::Vector3d> from;
  std::vector<Eigen::Vector2d> foot, normal;  // per held particle: its pick's fold line
  std::vector<double> axis_z;                 // ... and the height it turns about
  for (std::size_t k = 0; k < picks.size(); ++k) {
    // The top of the cloth under the pick: the highest particle within the grip in x y.
    double top_z = -1e9;
    for (const auto& p : x)
      if ((p.head<2>() - picks[k].head<2>()).norm() <= kGrip_m) top_z = std::max(top_z, p.z());
    if (top_z < -1e8) return false;
    const Eigen::Vector2d pick = picks[k].head<2>(), drop = drops[k].head<2>();
    if ((pick - drop).norm() < 1e-3) return false;
    for (const std::uint32_t p : cloth.nearest_particles(Eigen::Vector3d(pick.x(), pick.y(), top_z), kGrip_m)) {
      if (std::find(held.begin(), held.end(), p) != held.end()) continue;
      if (held.size() == static_cast<std::size_t>(cloth.settings().max_grasped)) break;
      held.push_back(p);
      from.push_back(x[p]);
      foot.push_back(0.5 * (pick + drop));
      normal.push_back((pick - drop).normalized());
      axis_z.push_back(top_z + 0.5 * cloth.settings().thickness_m);
    }
  }
  std::vector<Eigen::Vector3d> target = from;
  if (!cloth.grasp(held, target)) return false;
  // Each held particle turns about its fold line (the perpendicular bisector of pick and
  // drop, just above the grip's top layer) as the layers it holds would turn as a whole:
  // they land in reverse order, the bottom one on top. The arc rises to kArcShare of the
  // circle's height, and ends a layer higher than it started.
  constexpr int kSteps = 120;  // 2 s
  for (int k = 1; k <= kSteps; ++k) {
    const double theta = M_PI * static_cast<double>(k) / kSteps;
    for (std::size_t m = 0; m < held.size(); ++m) {
      const Eigen::Vector2d rel = from[m].head<2>() - foot[m];
      const double r = rel.dot(normal[m]);  // > 0: on the pick's side
      const double h = from[m].z() - axis_z[m];  // <= 0: below the axis
      const Eigen::Vector2d along = rel - r * normal[m];
      const Eigen::Vector2d xy = foot[m] + along + (r * std::cos(theta) - h * std::sin(theta)) * normal[m];
      const double z = axis_z[m] + kArcShare * r * std::sin(theta) + h * std::cos(theta) + kLayer_m * theta / M_PI;
      target[m] = Eigen::Vector3d(xy.x(), xy.y(), z);
    }
    cloth.move_grasped(target);
    cloth.step(kDt);
  }
  for (int k = 0; k < 18; ++k) cloth.step(kDt);  // 0.3 s for the swing to die down
  cloth.release();
  for (int k = 0; k < 60; ++k) cloth.step(kDt);
  for (int k = 0; k < 300 && !cloth.asleep(); ++k) cloth.step(kDt);
  return true;
}

}  // namespace nuno::sim
