#pragma once
// The handkerchief: a square cloth simulated with extended position-based dynamics (XPBD,
// small-steps variant: many substeps, one constraint sweep each). Stretch, shear and bending
// are distance constraints with compliances; the table top, its sides and the floor are
// contacts with Coulomb-like friction; self-collision keeps a folded cloth layered. The
// solver is deterministic for the same settings, seed and inputs, and step() never
// allocates. It knows nothing about the robot: grasping is by particle index.

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace nuno::sim {

/// Which cells of a particle grid are cloth: a garment's outline cut from the grid (see
/// sim/garment.hpp). A cell is the square between particles (i, j), (i+1, j), (i, j+1) and
/// (i+1, j+1); the particles are the corners of the cloth's cells, the constraints and
/// triangles those of its cells, so a cut (a shirt's armpit, the gap between two legs)
/// holds nothing across it. Empty (`columns == 0`): every cell of the n x n grid, the
/// handkerchief.
struct ClothOutline {
  int columns = 0;                  // cells along the cloth's local x
  int rows = 0;                     // cells along its local y
  std::vector<std::uint8_t> cells;  // rows * columns, row-major (cell (i, j) at j * columns + i): 1 = cloth
  bool empty() const { return columns == 0; }
  bool has(int i, int j) const {
    return i >= 0 && j >= 0 && i < columns && j < rows && cells[static_cast<std::size_t>(j * columns + i)] != 0;
  }
};

/// Everything that defines a cloth and its world. Units in the names; defaults are the
/// paper's handkerchief (about 0.35 m, light cotton) on the table of deploy/urdf/nextage.urdf.
struct ClothSettings {
  int particles_per_side = 25;  // n: the square cloth is an n x n grid of particles (n >= 3); with an outline, n only sets the spacing
  double side_m = 0.35;         // edge length of the square at rest; the grid spacing is side_m / (n - 1)
  // Non-empty: the cloth is this outline's cells instead of the n x n square, on a grid of
  // the same spacing ((columns + 1) x (rows + 1) particle places, the cloth's corners used).
  ClothOutline outline;
  double mass_kg = 0.05;        // whole cloth, shared equally by the particles
  double thickness_m = 0.004;   // layers stay this far apart; particles rest half of it above a surface

  // XPBD compliances (inverse stiffness, m/N): 0 is rigid. Bending is across two cells.
  double stretch_compliance = 1e-8;  // structural edges (grid rows and columns)
  double shear_compliance = 1e-6;    // cell diagonals
  double bend_compliance = 0.05;     // edges skipping one particle; thin cotton: a fold on the table stays (2e-2 sprang open)

  Eigen::Vector3d gravity_mps2{0.0, 0.0, -9.81};
  int substeps = 20;            // per step(): each substep is one prediction and one constraint sweep
  // Sweep four distance constraints at a time where the processor has AVX2 (else two, in
  // SSE2): the results are bit-identical either way; false is there to compare the two.
  bool avx2_distance_sweep = true;
  double damping_per_s = 1.0;   // velocity decays by this fraction per second
  double max_speed_mps = 5.0;   // a particle faster than this is slowed, which keeps a bad input from exploding

  // The table: a box whose top at table_height_m spans [table_min_xy, table_max_xy]; the
  // defaults are the URDF's table (world frame). Coupling to the robot will read them from it.
  double table_height_m = 0.80;
  Eigen::Vector2d table_min_xy_m{0.25, -0.60};
  Eigen::Vector2d table_max_xy_m{0.85, 0.60};
  double friction = 0.6;  // Coulomb coefficient for the table, the floor (z = 0) and the cloth on itself

  bool self_collision = true;  // particles kept thickness_m from other triangles, found through a spatial hash grid
  // Layers resting on each other rub within thickness_m + this (their weight presses them
  // together): without it, position-based friction acts only while a layer is pushed out of
  // another, and folded layers slide over each other freely. 0 keeps the handkerchief's
  // tuning; garments use 2 mm (sim/garment.hpp).
  double layer_rub_m = 0.0;
  // A particle pushed out of another layer leaves it at most this fast: the push becomes
  // velocity otherwise, and layers at rest on each other jitter.
  double max_separation_mps = 0.01;

  // Sleep: once every particle has been slower than sleep_speed_mps for sleep_after_s and
  // nothing is grasped, the cloth stops (velocities zero) and step() only advances time
  // until grasp() or reset_flat() wakes it. sleep_speed_mps = 0 never sleeps.
  double sleep_speed_mps = 1e-3;
  double sleep_after_s = 0.25;
  int max_grasped = 64;        // capacity of the grasp: more particles than this are refused

  std::uint64_t random_seed = 1;  // for crumple() when no seed is given
};

/// A cloth of particles on a table: a square (the handkerchief) or a garment's outline cut
/// from the same grid. Construction allocates everything; step() and move_grasped() then
/// run without allocating, throwing or blocking. Not thread-safe.
///
/// Particles are grid places (i, j) — column i along the cloth's local x, row j along its
/// local y — numbered row by row, skipping places that are no cell's corner: for the square,
/// particle (i, j) has index j * n + i. Triangles are wound so that the front faces +z when
/// the cloth lies flat front-up (reset_flat with front_up = true).
///
/// Self-collision cost: the particles near another layer (a particle far along the cloth
/// within reach) are listed with their neighbours, with a skin, and searched anew only once
/// two particles may have closed on each other by the skin (a cloth falling or carried as a
/// whole does not count); only those are checked in the substeps, so a flat or hanging
/// cloth pays little for it and one at rest nothing.
///
/// Known limits: self-collision is discrete (particle against triangle, once per substep),
/// so a layer moving more than thickness_m per substep can pass through another; and in
/// some piles (1 of 12 crumple seeds tried) layers in contact keep creeping at a few cm/s
/// instead of coming to rest.
class Cloth {
 public:
  /// Builds the cloth lying flat, front up, centred on the table. Throws
  /// std::invalid_argument naming the setting and its valid range when settings are bad.
  explicit Cloth(ClothSettings settings = {});

  /// Advances by `dt_s` seconds (0 < dt_s <= 0.1; other values are ignored and return
  /// false) in settings().substeps substeps. Grasped particles move linearly during the
  /// step from where they were to their latest targets. Asleep (see ClothSettings), it only
  /// advances time_s().
  bool step(double dt_s);

  /// True while the cloth sleeps: at rest, nothing grasped, step() costs nothing.
  bool asleep() const { return asleep_; }

  /// Holds `particles` (indices, no duplicates) and sends them to `targets_m` (world,
  /// metres, same length) over the next step, waking the cloth. Replaces any previous grasp. Returns false and
  /// changes nothing when an index is out of range or repeated, the lengths differ, a target
  /// is not finite, or there are more than settings().max_grasped particles.
  bool grasp(std::span<const std::uint32_t> particles, std::span<const Eigen::Vector3d> targets_m);

  /// New targets for the grasped particles, in the order given to grasp(). Returns false and
  /// changes nothing when the length differs from the grasp's or a target is not finite.
  bool move_grasped(std::span<const Eigen::Vector3d> targets_m);

  /// Lets the grasped particles go; they keep their velocity.
  void release();

  /// Indices of the particles within `radius_m` of `point_m` (world), nearest first (ties by
  /// index). Allocates the result: not for the real-time path.
  std::vector<std::uint32_t> nearest_particles(const Eigen::Vector3d& point_m, double radius_m) const;

  /// Lays the cloth flat, at rest, its centre at `center_xy_m`, its local x turned by
  /// `yaw_rad` about world z, just above the table top (or the floor outside the table).
  /// front_up = false turns it over (the back faces +z). `drop_height_m` raises it that much
  /// higher, to be dropped. Releases any grasp and wakes the cloth.
  void reset_flat(const Eigen::Vector2d& center_xy_m, double yaw_rad, bool front_up, double drop_height_m = 0.0);

  /// Crumples the cloth by `n_actions` random pick-lift-drop-settle actions through the
  /// grasp API, like the paper's episode reset: a random particle is lifted 0.15-0.25 m,
  /// carried to a random point of the table near its centre, dropped, and left to settle
  /// until max_speed_mps() < 1 mm/s (at most 5 s). Deterministic for the seed. Advances the
  /// simulation by 2.3-6.3 s per action.
  void crumple(std::uint64_t seed, int n_actions);
  void crumple(int n_actions) { crumple(settings_.random_seed, n_actions); }

  const ClothSettings& settings() const { return settings_; }
  int particles_per_side() const { return settings_.particles_per_side; }
  /// Particles: n*n for the square, the outline's cell corners otherwise.
  std::size_t particle_count() const { return count_; }
  /// Particle places of the grid: columns along local x, rows along local y (n and n for the square).
  int grid_columns() const { return grid_columns_; }
  int grid_rows() const { return grid_rows_; }
  /// Particle p's place in the grid.
  int grid_column(std::uint32_t p) const { return column_[p]; }
  int grid_row(std::uint32_t p) const { return row_[p]; }
  /// The particle at grid place (i, j), or -1 where there is none.
  int particle_at(int i, int j) const {
    if (i < 0 || j < 0 || i >= grid_columns_ || j >= grid_rows_) return -1;
    return place_particle_[static_cast<std::size_t>(j * grid_columns_ + i)];
  }
  /// Particle positions, world frame, metres (particle_count()).
  std::span<const Eigen::Vector3d> positions() const { return x_; }
  /// Particle velocities, world frame, m/s (particle_count()).
  std::span<const Eigen::Vector3d> velocities() const { return v_; }
  /// Triangles as particle index triples (two per cell), counter-clockwise seen from the front.
  std::span<const std::array<std::uint32_t, 3>> triangles() const { return triangles_; }
  /// The fastest particle's speed, m/s: below about 1e-3 the cloth is at rest.
  double max_speed_mps() const;
  /// Rest length of a grid edge, metres.
  double spacing_m() const { return spacing_m_; }
  /// Simulated time since construction, seconds.
  double time_s() const { return time_s_; }
  /// Particles currently grasped, in the order given to grasp().
  std::span<const std::uint32_t> grasped() const { return {grasped_.data(), grasp_count_}; }

 private:
  struct DistanceConstraint {
    std::uint32_t a, b;
    double rest_m;
    double compliance;
    // w_a and w_b over (w_a + w_b + compliance / h^2), for h = denominator_h_s_ (0: both grasped)
    double gain_a, gain_b;
  };

  void do_substep(double h_s, double grasp_blend);
  void update_denominators(double h_s);
  void solve_distances();
  void flag_near_other_layers();
  bool moved_beyond_skin() const;
  void solve_self_collisions();
  void next_query();                  // new marks
  void begin_query(std::uint32_t p);  // new marks; p and its own triangles marked
  void collide_with_triangles_of(std::uint32_t p, std::uint32_t q);
  void build_hash(double cell_m);
  Eigen::Vector3i cell_of(const Eigen::Vector3d& p, double cell_m) const;
  std::uint32_t cell_hash(const Eigen::Vector3i& cell) const;
  // Chebyshev distance between two particles in the grid, in cells.
  // (From tables: integer divisions in the collision loops cost more than the tests.)
  int grid_distance(std::uint32_t p, std::uint32_t q) const {
    return std::max(std::abs(column_[p] - column_[q]), std::abs(row_[p] - row_[q]));
  }
  void solve_surface_contacts();

  ClothSettings settings_;
  std::size_t count_ = 0;  // particles
  int grid_columns_ = 0, grid_rows_ = 0;  // particle places
  std::vector<int> place_particle_;       // particle at each place (grid_rows_ x grid_columns_, row-major), -1 none
  double spacing_m_ = 0;
  double time_s_ = 0;

  std::vector<Eigen::Vector3d> x_;       // positions, world, metres (count)
  std::vector<Eigen::Vector3d> x_prev_;  // positions at the start of the substep (count)
  std::vector<Eigen::Vector3d> v_;       // velocities, world, m/s (count)
  std::vector<Eigen::Vector3d> pushed_m_;  // self-collision pushes in the current substep (count)
  bool any_pushed_ = false;
  std::vector<int> column_, row_;        // each particle's grid column i and row j (count)
  std::vector<double> w_;                // inverse masses, 1/kg; 0 while grasped (count)
  double particle_w_ = 0;                // inverse mass of a free particle

  std::vector<DistanceConstraint> constraints_;  // grouped by colour: no two of a colour share a particle
  std::vector<std::uint32_t> colour_start_;      // colour k is constraints_[colour_start_[k] .. colour_start_[k + 1])
  double denominator_h_s_ = 0;  // substep the denominators are for; 0 = recompute (weights changed)
  double substep_h_s_ = 0;      // the current substep
  bool avx2_ = false;           // settings_.avx2_distance_sweep and the processor has AVX2
  bool asleep_ = false;
  double slow_s_ = 0;  // how long every particle has been slower than sleep_speed_mps
  std::vector<std::array<std::uint32_t, 3>> triangles_;
  std::vector<std::array<std::uint32_t, 6>> vertex_triangles_;  // triangles around each particle (count)
  std::vector<std::uint8_t> vertex_triangle_count_;            // (count)

  // Grasp: preallocated to max_grasped.
  std::vector<std::uint32_t> grasped_;
  std::vector<Eigen::Vector3d> grasp_from_m_;  // target at the start of the current step
  std::vector<Eigen::Vector3d> grasp_to_m_;    // latest target
  std::size_t grasp_count_ = 0;

  // Spatial hash: particles sorted by cell bucket (counting sort, index order within a bucket).
  double cell_m_ = 0;
  std::uint32_t bucket_mask_ = 0;             // buckets - 1, buckets a power of two
  std::vector<Eigen::Vector3i> cell_;         // each particle's cell when the hash was built (count)
  std::vector<std::uint32_t> bucket_start_;   // (buckets + 1)
  std::vector<std::uint32_t> bucket_fill_;    // scratch (buckets)
  std::vector<std::uint32_t> sorted_;         // particle indices by bucket (count)
  std::vector<std::uint32_t> particle_mark_;  // last query that visited a particle (count)
  std::vector<std::uint32_t> triangle_mark_;  // last query that visited a triangle (triangles)
  std::uint32_t query_ = 0;
  // Self-collision candidates for the current step: particles within reach of another
  // layer (a particle far along the cloth, nearer than the cloth between them would allow).
  std::vector<std::uint32_t> near_layer_;  // (count), first near_layer_count_ used
  std::size_t near_layer_count_ = 0;
  // Their neighbours: near_layer_[i]'s are candidate_q_[candidate_start_[i] .. candidate_start_[i + 1]),
  // valid unless they did not fit (then the substeps hash as before).
  std::vector<std::uint32_t> candidate_start_;  // (count + 1)
  std::vector<std::uint32_t> candidate_q_;      // (48 count)
  // The search's scratch: pairs within reach, each once (24 count), whether each particle is
  // near another layer (count), and its partners' count, then fill position (count).
  std::vector<std::array<std::uint32_t, 2>> pair_;
  std::vector<std::uint8_t> near_flag_;
  std::vector<std::uint32_t> partner_fill_;
  bool candidates_valid_ = false;
  std::vector<Eigen::Vector3d> x_search_;  // positions when the lists were made (count)
  bool search_valid_ = false;              // false: search before the next self-collision pass
};

}  // namespace nuno::sim
