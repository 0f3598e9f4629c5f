#include "nuno/sim/cloth.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Geometry>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace nuno::sim {
namespace {

[[noreturn]] void bad_setting(const std::string& name, double value, const std::string& fix) {
  std::ostringstream message;
  message << "ClothSettings." << name << " = " << value << ": " << fix;
  throw std::invalid_argument(message.str());
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Self-collision neighbour lists hold the pairs this much beyond collision reach, and are
// searched anew once two particles may have closed on each other by as much.
constexpr double kSkin_m = 0.01;

// Uniform in [0, 1) from the generator's raw bits: std's distributions differ between
// standard libraries, this does not.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

void validate(const ClothSettings& s) {
  if (s.particles_per_side < 3 || s.particles_per_side > 200)
    bad_setting("particles_per_side", s.particles_per_side, "must be between 3 and 200");
  if (!(s.side_m > 0) || !std::isfinite(s.side_m)) bad_setting("side_m", s.side_m, "must be a positive length");
  if (!(s.mass_kg > 0) || !std::isfinite(s.mass_kg)) bad_setting("mass_kg", s.mass_kg, "must be a positive mass");
  const double spacing = s.side_m / (s.particles_per_side - 1);
  if (!(s.thickness_m > 0) || !(s.thickness_m < 0.5 * spacing))
    bad_setting("thickness_m", s.thickness_m, "must be positive and less than half the particle spacing");
  for (auto [name, value] : {std::pair{"stretch_compliance", s.stretch_compliance},
                             std::pair{"shear_compliance", s.shear_compliance},
                             std::pair{"bend_compliance", s.bend_compliance},
                             std::pair{"damping_per_s", s.damping_per_s}, std::pair{"friction", s.friction},
                             std::pair{"max_separation_mps", s.max_separation_mps},
                             std::pair{"layer_rub_m", s.layer_rub_m},
                             std::pair{"sleep_speed_mps", s.sleep_speed_mps}, std::pair{"sleep_after_s", s.sleep_after_s}})
    if (!(value >= 0) || !std::isfinite(value)) bad_setting(name, value, "must be zero or positive");
  if (s.substeps < 1 || s.substeps > 1000) bad_setting("substeps", s.substeps, "must be between 1 and 1000");
  if (!(s.max_speed_mps > 0)) bad_setting("max_speed_mps", s.max_speed_mps, "must be positive");
  if (!s.gravity_mps2.allFinite()) bad_setting("gravity_mps2", s.gravity_mps2.norm(), "must be finite");
  if (!std::isfinite(s.table_height_m) || s.table_height_m < 0)
    bad_setting("table_height_m", s.table_height_m, "must be zero or positive");
  if (!(s.table_min_xy_m.array() < s.table_max_xy_m.array()).all() || !s.table_min_xy_m.allFinite() ||
      !s.table_max_xy_m.allFinite())
    bad_setting("table_min_xy_m.x", s.table_min_xy_m.x(), "table_min_xy_m must be below table_max_xy_m in x and y");
  if (s.max_grasped < 1 || (s.outline.empty() && s.max_grasped > s.particles_per_side * s.particles_per_side))
    bad_setting("max_grasped", s.max_grasped, "must be between 1 and the number of particles");
  const ClothOutline& o = s.outline;
  if (!o.empty()) {
    if (o.columns < 1 || o.columns > 200 || o.rows < 1 || o.rows > 200)
      bad_setting("outline.columns", o.columns, "an outline must be 1 to 200 cells in each direction (outline.rows too)");
    if (o.cells.size() != static_cast<std::size_t>(o.columns) * static_cast<std::size_t>(o.rows))
      bad_setting("outline.cells", static_cast<double>(o.cells.size()),
                  "must hold rows x columns = " + std::to_string(o.rows * o.columns) + " entries");
    if (std::none_of(o.cells.begin(), o.cells.end(), [](std::uint8_t c) { return c != 0; }))
      bad_setting("outline.cells", 0, "must have at least one cloth cell");
  }
}

}  // namespace

Cloth::Cloth(ClothSettings settings) : settings_(std::move(settings)) {
  validate(settings_);
  const int n = settings_.particles_per_side;
  const ClothOutline& outline = settings_.outline;
  const bool square = outline.empty();
  spacing_m_ = settings_.side_m / (n - 1);
  grid_columns_ = square ? n : outline.columns + 1;
  grid_rows_ = square ? n : outline.rows + 1;
  auto cell = [&](int i, int j) {
    return square ? i >= 0 && j >= 0 && i < n - 1 && j < n - 1 : outline.has(i, j);
  };

  // The particles: every grid place that is a corner of a cell, row by row.
  place_particle_.assign(static_cast<std::size_t>(grid_columns_) * static_cast<std::size_t>(grid_rows_), -1);
  for (int j = 0; j < grid_rows_; ++j)
    for (int i = 0; i < grid_columns_; ++i)
      if (cell(i, j) || cell(i - 1, j) || cell(i, j - 1) || cell(i - 1, j - 1)) {
        place_particle_[static_cast<std::size_t>(j * grid_columns_ + i)] = static_cast<int>(count_++);
        column_.push_back(i);
        row_.push_back(j);
      }
  if (settings_.max_grasped > static_cast<int>(count_))
    bad_setting("max_grasped", settings_.max_grasped,
                "must be between 1 and the number of particles, " + std::to_string(count_) + " for this outline");
  particle_w_ = static_cast<double>(count_) / settings_.mass_kg;

  x_.assign(count_, Eigen::Vector3d::Zero());
  x_prev_.assign(count_, Eigen::Vector3d::Zero());
  v_.assign(count_, Eigen::Vector3d::Zero());
  pushed_m_.assign(count_, Eigen::Vector3d::Zero());
  w_.assign(count_, particle_w_);

  auto id = [this](int i, int j) { return static_cast<std::uint32_t>(particle_at(i, j)); };
  auto add = [&](std::uint32_t a, std::uint32_t b, double rest, double compliance) {
    constraints_.push_back({a, b, rest, compliance, 0.0, 0.0});
  };
  // An edge along x from (i, j), or along y: it exists when a cell on either side of it does.
  auto edge_x = [&](int i, int j) { return cell(i, j) || cell(i, j - 1); };
  auto edge_y = [&](int i, int j) { return cell(i, j) || cell(i - 1, j); };
  const double diagonal = spacing_m_ * std::sqrt(2.0);
  for (int j = 0; j < grid_rows_; ++j)
    for (int i = 0; i < grid_columns_; ++i) {
      if (edge_x(i, j)) add(id(i, j), id(i + 1, j), spacing_m_, settings_.stretch_compliance);
      if (edge_y(i, j)) add(id(i, j), id(i, j + 1), spacing_m_, settings_.stretch_compliance);
    }
  for (int j = 0; j + 1 < grid_rows_; ++j)
    for (int i = 0; i + 1 < grid_columns_; ++i)
      if (cell(i, j)) {
        add(id(i, j), id(i + 1, j + 1), diagonal, settings_.shear_compliance);
        add(id(i + 1, j), id(i, j + 1), diagonal, settings_.shear_compliance);
      }
  // Bending across two cells, along straight runs of edges only.
  for (int j = 0; j < grid_rows_; ++j)
    for (int i = 0; i < grid_columns_; ++i) {
      if (edge_x(i, j) && edge_x(i + 1, j)) add(id(i, j), id(i + 2, j), 2 * spacing_m_, settings_.bend_compliance);
      if (edge_y(i, j) && edge_y(i, j + 1)) add(id(i, j), id(i, j + 2), 2 * spacing_m_, settings_.bend_compliance);
    }

  // Sweep order: constraints grouped by a greedy colouring, so that consecutive constraints
  // share no particle and the processor overlaps their square roots and divisions (a
  // sweep in grid order is one long dependency chain). Stable, hence deterministic.
  {
    std::vector<std::uint64_t> used(count_, 0);  // colours taken at each particle
    std::vector<int> colour(constraints_.size(), 0);
    for (std::size_t c = 0; c < constraints_.size(); ++c) {
      const std::uint64_t taken = used[constraints_[c].a] | used[constraints_[c].b];
      int k = 0;
      while (k < 63 && (taken >> k & 1u)) ++k;
      colour[c] = k;
      used[constraints_[c].a] |= std::uint64_t{1} << k;
      used[constraints_[c].b] |= std::uint64_t{1} << k;
    }
    std::vector<std::size_t> order(constraints_.size());
    for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t l, std::size_t r) { return colour[l] < colour[r]; });
    std::vector<DistanceConstraint> sorted;
    sorted.reserve(constraints_.size());
    colour_start_.clear();
    for (std::size_t c : order) {
      if (sorted.empty() || colour[c] != colour[order[sorted.size() - 1]])
        colour_start_.push_back(static_cast<std::uint32_t>(sorted.size()));
      sorted.push_back(constraints_[c]);
    }
    colour_start_.push_back(static_cast<std::uint32_t>(sorted.size()));
    constraints_ = std::move(sorted);
  }

  vertex_triangles_.assign(count_, {});
  vertex_triangle_count_.assign(count_, 0);
  for (int j = 0; j + 1 < grid_rows_; ++j)
    for (int i = 0; i + 1 < grid_columns_; ++i)
      if (cell(i, j)) {
        triangles_.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        triangles_.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
  for (std::size_t t = 0; t < triangles_.size(); ++t)
    for (std::uint32_t p : triangles_[t]) {
      auto& k = vertex_triangle_count_[p];
      if (k >= 6) throw std::logic_error("Cloth: a grid particle touches more than 6 triangles");
      vertex_triangles_[p][k++] = static_cast<std::uint32_t>(t);
    }

#if defined(__SSE2__) && (defined(__x86_64__) || defined(__i386__))
  avx2_ = settings_.avx2_distance_sweep && __builtin_cpu_supports("avx2");
#endif

  const auto grasp_capacity = static_cast<std::size_t>(settings_.max_grasped);
  grasped_.assign(grasp_capacity, 0);
  grasp_from_m_.assign(grasp_capacity, Eigen::Vector3d::Zero());
  grasp_to_m_.assign(grasp_capacity, Eigen::Vector3d::Zero());

  // A particle within thickness of a triangle is within this distance of one of its
  // corners, with 15% stretch allowed: half the diagonal reaches the farthest point.
  cell_m_ = settings_.thickness_m + settings_.layer_rub_m + 0.5 * diagonal * 1.15;
  std::size_t buckets = 1;
  while (buckets < 4 * count_) buckets *= 2;
  bucket_mask_ = static_cast<std::uint32_t>(buckets - 1);
  cell_.assign(count_, Eigen::Vector3i::Zero());
  bucket_start_.assign(buckets + 1, 0);
  bucket_fill_.assign(buckets, 0);
  sorted_.assign(count_, 0);
  particle_mark_.assign(count_, 0);
  triangle_mark_.assign(triangles_.size(), 0);
  near_layer_.assign(count_, 0);
  candidate_start_.assign(count_ + 1, 0);
  candidate_q_.assign(48 * count_, 0);
  pair_.assign(24 * count_, {0, 0});
  near_flag_.assign(count_, 0);
  partner_fill_.assign(count_, 0);
  x_search_.assign(count_, Eigen::Vector3d::Zero());

  const Eigen::Vector2d table_center = 0.5 * (settings_.table_min_xy_m + settings_.table_max_xy_m);
  reset_flat(table_center, 0.0, true);
}

bool Cloth::step(double dt_s) {
  if (!(dt_s > 0) || !(dt_s <= 0.1)) return false;
  if (asleep_) {
    time_s_ += dt_s;
    return true;
  }
  const int substeps = settings_.substeps;
  const double h = dt_s / substeps;
  update_denominators(h);
  for (int k = 0; k < substeps; ++k) do_substep(h, static_cast<double>(k + 1) / substeps);
  for (std::size_t g = 0; g < grasp_count_; ++g) grasp_from_m_[g] = grasp_to_m_[g];
  time_s_ += dt_s;
  if (settings_.sleep_speed_mps > 0 && grasp_count_ == 0 && max_speed_mps() < settings_.sleep_speed_mps) {
    slow_s_ += dt_s;
    if (slow_s_ >= settings_.sleep_after_s) {
      asleep_ = true;
      for (auto& v : v_) v.setZero();
    }
  } else {
    slow_s_ = 0;
  }
  return true;
}

void Cloth::do_substep(double h, double grasp_blend) {
  substep_h_s_ = h;
  const Eigen::Vector3d dv = settings_.gravity_mps2 * h;
  for (std::size_t p = 0; p < count_; ++p) {
    x_prev_[p] = x_[p];
    if (w_[p] > 0) {
      v_[p] += dv;
      x_[p] += v_[p] * h;
    }
  }
  for (std::size_t g = 0; g < grasp_count_; ++g)
    x_[grasped_[g]] = grasp_from_m_[g] + (grasp_to_m_[g] - grasp_from_m_[g]) * grasp_blend;

  solve_distances();
  if (settings_.self_collision && (!search_valid_ || moved_beyond_skin())) flag_near_other_layers();
  if (settings_.self_collision && near_layer_count_ > 0) {
    if (!candidates_valid_) build_hash(cell_m_);
    solve_self_collisions();
  }
  // Last, so that nothing ends a substep inside the table or the floor.
  solve_surface_contacts();

  const double keep = std::max(0.0, 1.0 - settings_.damping_per_s * h);
  const double max_speed = settings_.max_speed_mps;
  const double max_separation = settings_.max_separation_mps;
  const double inv_h = 1.0 / h;
  for (std::size_t p = 0; p < count_; ++p) {
    Eigen::Vector3d v = (x_[p] - x_prev_[p]) * inv_h;
    if (any_pushed_) {
      // Pushed out of another layer: the push stops the approach, and separates no faster
      // than max_separation_mps (a full push as velocity makes layers at rest jitter).
      const double pushed = pushed_m_[p].norm();
      if (pushed > 0) {
        const Eigen::Vector3d along = pushed_m_[p] / pushed;
        const double separating = v.dot(along);
        if (separating > max_separation) v -= (separating - max_separation) * along;
        pushed_m_[p].setZero();
      }
    }
    if (w_[p] > 0) v *= keep;
    const double speed2 = v.squaredNorm();
    if (speed2 > max_speed * max_speed) v *= max_speed / std::sqrt(speed2);
    v_[p] = v;
  }
  any_pushed_ = false;
}

void Cloth::update_denominators(double h) {
  if (h == denominator_h_s_) return;
  const double inv_h2 = 1.0 / (h * h);
  for (DistanceConstraint& c : constraints_) {
    const double w = w_[c.a] + w_[c.b];
    const double inv_denominator = w == 0 ? 0.0 : 1.0 / (w + c.compliance * inv_h2);
    c.gain_a = w_[c.a] * inv_denominator;
    c.gain_b = w_[c.b] * inv_denominator;
  }
  denominator_h_s_ = h;
}

namespace {

// One XPBD distance constraint (one sweep per substep: the multiplier starts at zero).
inline void solve_distance(Eigen::Vector3d& a, Eigen::Vector3d& b, double rest_m, double gain_a, double gain_b) {
  const Eigen::Vector3d d = a - b;
  const double length2 = d.x() * d.x() + d.y() * d.y() + d.z() * d.z();
  if (length2 < 1e-24) return;
  const double length = std::sqrt(length2);
  const double stretch = (rest_m - length) / length;
  a += (gain_a * stretch) * d;
  b -= (gain_b * stretch) * d;
}

#if defined(__SSE2__)
// Two constraints of one colour (no shared particle) in SSE2 registers, with the same
// operations in the same order as solve_distance(): bit-identical to one at a time.
struct DistancePair {
  double *a0, *b0, *a1, *b1;
  __m128d d0xy, d1xy, d0z, d1z;  // a - b of each: x and y, then z in the low lane
  __m128d dx, dy, dz;            // the same by component, constraint 0 in the low lane

  DistancePair(Eigen::Vector3d* x, std::uint32_t ia0, std::uint32_t ib0, std::uint32_t ia1, std::uint32_t ib1)
      : a0(x[ia0].data()), b0(x[ib0].data()), a1(x[ia1].data()), b1(x[ib1].data()) {
    d0xy = _mm_sub_pd(_mm_loadu_pd(a0), _mm_loadu_pd(b0));
    d1xy = _mm_sub_pd(_mm_loadu_pd(a1), _mm_loadu_pd(b1));
    d0z = _mm_sub_sd(_mm_load_sd(a0 + 2), _mm_load_sd(b0 + 2));
    d1z = _mm_sub_sd(_mm_load_sd(a1 + 2), _mm_load_sd(b1 + 2));
    dx = _mm_unpacklo_pd(d0xy, d1xy);
    dy = _mm_unpackhi_pd(d0xy, d1xy);
    dz = _mm_unpacklo_pd(d0z, d1z);
  }
  // a += sa d and b -= sb d, constraint 0's factors in the low lanes.
  void apply(__m128d sa, __m128d sb) const {
    const __m128d sa0 = _mm_unpacklo_pd(sa, sa), sa1 = _mm_unpackhi_pd(sa, sa);
    const __m128d sb0 = _mm_unpacklo_pd(sb, sb), sb1 = _mm_unpackhi_pd(sb, sb);
    _mm_storeu_pd(a0, _mm_add_pd(_mm_loadu_pd(a0), _mm_mul_pd(sa0, d0xy)));
    _mm_store_sd(a0 + 2, _mm_add_sd(_mm_load_sd(a0 + 2), _mm_mul_sd(sa0, d0z)));
    _mm_storeu_pd(b0, _mm_sub_pd(_mm_loadu_pd(b0), _mm_mul_pd(sb0, d0xy)));
    _mm_store_sd(b0 + 2, _mm_sub_sd(_mm_load_sd(b0 + 2), _mm_mul_sd(sb0, d0z)));
    _mm_storeu_pd(a1, _mm_add_pd(_mm_loadu_pd(a1), _mm_mul_pd(sa1, d1xy)));
    _mm_store_sd(a1 + 2, _mm_add_sd(_mm_load_sd(a1 + 2), _mm_mul_sd(sa1, d1z)));
    _mm_storeu_pd(b1, _mm_sub_pd(_mm_loadu_pd(b1), _mm_mul_pd(sb1, d1xy)));
    _mm_store_sd(b1 + 2, _mm_sub_sd(_mm_load_sd(b1 + 2), _mm_mul_sd(sb1, d1z)));
  }
};

template <class Constraint>
inline void solve_distance_pair(Eigen::Vector3d* x, const Constraint& c0, const Constraint& c1) {
  const DistancePair pair(x, c0.a, c0.b, c1.a, c1.b);
  const __m128d length2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(pair.dx, pair.dx), _mm_mul_pd(pair.dy, pair.dy)),
                                     _mm_mul_pd(pair.dz, pair.dz));
  if (_mm_movemask_pd(_mm_cmplt_pd(length2, _mm_set1_pd(1e-24))) != 0) {
    solve_distance(x[c0.a], x[c0.b], c0.rest_m, c0.gain_a, c0.gain_b);
    solve_distance(x[c1.a], x[c1.b], c1.rest_m, c1.gain_a, c1.gain_b);
    return;
  }
  const __m128d length = _mm_sqrt_pd(length2);
  const __m128d stretch = _mm_div_pd(_mm_sub_pd(_mm_set_pd(c1.rest_m, c0.rest_m), length), length);
  pair.apply(_mm_mul_pd(_mm_set_pd(c1.gain_a, c0.gain_a), stretch), _mm_mul_pd(_mm_set_pd(c1.gain_b, c0.gain_b), stretch));
}

// Four constraints of one colour: the differences and updates in pairs as above, the
// square roots and divisions (whose unit bounds the sweep, and takes four lanes about as
// fast as two here) four at once. The same operations per constraint, so
// bit-identical too. Its caller checks that the processor has AVX2.
template <class Constraint>
__attribute__((target("avx2"))) std::size_t solve_distance_quads(Eigen::Vector3d* x, const Constraint* constraints,
                                                                  std::size_t begin, std::size_t end) {
  std::size_t c = begin;
  for (; c + 3 < end; c += 4) {
    const Constraint &c0 = constraints[c], &c1 = constraints[c + 1], &c2 = constraints[c + 2], &c3 = constraints[c + 3];
    const DistancePair low(x, c0.a, c0.b, c1.a, c1.b), high(x, c2.a, c2.b, c3.a, c3.b);
    const __m256d dx = _mm256_insertf128_pd(_mm256_castpd128_pd256(low.dx), high.dx, 1);
    const __m256d dy = _mm256_insertf128_pd(_mm256_castpd128_pd256(low.dy), high.dy, 1);
    const __m256d dz = _mm256_insertf128_pd(_mm256_castpd128_pd256(low.dz), high.dz, 1);
    const __m256d length2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    if (_mm256_movemask_pd(_mm256_cmp_pd(length2, _mm256_set1_pd(1e-24), _CMP_LT_OQ)) != 0) {
      solve_distance_pair(x, c0, c1);
      solve_distance_pair(x, c2, c3);
      continue;
    }
    const __m256d length = _mm256_sqrt_pd(length2);
    const __m256d stretch =
        _mm256_div_pd(_mm256_sub_pd(_mm256_set_pd(c3.rest_m, c2.rest_m, c1.rest_m, c0.rest_m), length), length);
    const __m256d sa = _mm256_mul_pd(_mm256_set_pd(c3.gain_a, c2.gain_a, c1.gain_a, c0.gain_a), stretch);
    const __m256d sb = _mm256_mul_pd(_mm256_set_pd(c3.gain_b, c2.gain_b, c1.gain_b, c0.gain_b), stretch);
    low.apply(_mm256_castpd256_pd128(sa), _mm256_castpd256_pd128(sb));
    high.apply(_mm256_extractf128_pd(sa, 1), _mm256_extractf128_pd(sb, 1));
  }
  return c;
}
#endif

}  // namespace

void Cloth::solve_distances() {
  // Constraints of one colour share no particle, so they are solved four or two at a time
  // in vector registers, bit-identically to one at a time (see solve_distance_pair).
  Eigen::Vector3d* const x = x_.data();
  for (std::size_t k = 0; k + 1 < colour_start_.size(); ++k) {
    std::size_t c = colour_start_[k];
    const std::size_t end = colour_start_[k + 1];
#if defined(__SSE2__)
    if (avx2_) c = solve_distance_quads(x, constraints_.data(), c, end);
    for (; c + 1 < end; c += 2) solve_distance_pair(x, constraints_[c], constraints_[c + 1]);
#endif
    for (; c < end; ++c) {
      const DistanceConstraint& cc = constraints_[c];
      solve_distance(x[cc.a], x[cc.b], cc.rest_m, cc.gain_a, cc.gain_b);
    }
  }
}

bool Cloth::moved_beyond_skin() const {
  // Two particles have closed on each other since the search by at most the difference of
  // their displacements, whatever moved them (a cloth moving as a whole does not count).
  // That is at most the diagonal of the displacements' bounding box, and at most twice the
  // farthest displacement from the box's centre, which is less when the cloth turned.
  Eigen::Vector3d lo = x_[0] - x_search_[0], hi = lo;
  for (std::size_t p = 1; p < count_; ++p) {
    const Eigen::Vector3d moved = x_[p] - x_search_[p];
    lo = lo.cwiseMin(moved);
    hi = hi.cwiseMax(moved);
  }
  if ((hi - lo).squaredNorm() <= kSkin_m * kSkin_m) return false;
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  double farthest2 = 0;
  for (std::size_t p = 0; p < count_; ++p) farthest2 = std::max(farthest2, (x_[p] - x_search_[p] - centre).squaredNorm());
  return 4 * farthest2 > kSkin_m * kSkin_m;
}

void Cloth::flag_near_other_layers() {
  // Neighbour lists with a skin (Verlet lists): the pairs that may come within collision
  // reach (cell_m_) before any two particles have closed on each other by kSkin_m, found
  // now; moved_beyond_skin() says when to search again. Only a particle with
  // such a neighbour far along the cloth (two or more grid cells), nearer than the cloth
  // between them would be at rest (less the skin), is near another layer and checked in the
  // substeps; a flat or hanging cloth thus pays almost nothing, and a resting one nothing.
  std::copy(x_.begin(), x_.end(), x_search_.begin());
  search_valid_ = true;
  near_layer_count_ = 0;
  candidates_valid_ = false;
  const double reach = cell_m_ + kSkin_m;
  const double reach2 = reach * reach;
  constexpr double kCompressed = 0.8;  // nearer than 80% of the rest distance
  build_hash(reach);
  // Each pair once: from p, the particles of its own cell after it and those of the 13
  // neighbouring cells on one side (the other 13 see p from theirs). An entry of a bucket
  // counts only if its cell is the one asked for, so cells sharing a bucket add nothing.
  static constexpr int kOwnAndForward[14][3] = {{0, 0, 0},   {1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},
                                                {-1, -1, 1}, {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},
                                                {1, 0, 1},   {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
  std::fill(near_flag_.begin(), near_flag_.end(), std::uint8_t{0});
  std::size_t pairs = 0;
  bool overflow = false;
  // Particles in bucket order, so that those of one cell follow each other and share the
  // look-up of its neighbouring cells.
  std::array<Eigen::Vector3i, 14> cells;
  std::array<std::uint32_t, 14> first{}, last{};  // each cell's bucket: sorted_[first .. last)
  cells[0] = cell_[sorted_[0]] + Eigen::Vector3i::Ones();  // no particle's: look up the first
  for (std::size_t k0 = 0; k0 < count_; ++k0) {
    const std::uint32_t p = sorted_[k0];
    if (cell_[p] != cells[0])
      for (std::size_t o = 0; o < cells.size(); ++o) {
        const auto& offset = kOwnAndForward[o];
        cells[o] = cell_[p] + Eigen::Vector3i(offset[0], offset[1], offset[2]);
        const std::uint32_t b = cell_hash(cells[o]);
        first[o] = bucket_start_[b];
        last[o] = bucket_start_[b + 1];
      }
    for (std::size_t o = 0; o < cells.size(); ++o)
      for (std::uint32_t k = first[o]; k < last[o]; ++k) {
        const std::uint32_t q = sorted_[k];
        if (cell_[q] != cells[o] || (o == 0 && q <= p) || grid_distance(p, q) <= 1) continue;
        const double d2 = (x_[q] - x_[p]).squaredNorm();
        if (d2 >= reach2) continue;
        if (pairs < pair_.size()) {
          pair_[pairs++] = {std::min(p, q), std::max(p, q)};
        } else {
          overflow = true;
        }
        const double di = column_[p] - column_[q], dj = row_[p] - row_[q];
        const double compressed = kCompressed * spacing_m_ * std::sqrt(di * di + dj * dj) + kSkin_m;
        if (d2 < compressed * compressed) near_flag_[p] = near_flag_[q] = 1;
      }
  }
  // The near particles in index order, each with its partners as candidates.
  std::fill(partner_fill_.begin(), partner_fill_.end(), 0u);
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto [p, q] = pair_[k];
    partner_fill_[p] += near_flag_[p];
    partner_fill_[q] += near_flag_[q];
  }
  std::uint32_t fill = 0;
  candidate_start_[0] = 0;
  for (std::size_t pi = 0; pi < count_; ++pi) {
    if (!near_flag_[pi]) continue;
    const std::uint32_t partners = partner_fill_[pi];
    partner_fill_[pi] = fill;  // where its candidates go
    fill += partners;
    near_layer_[near_layer_count_++] = static_cast<std::uint32_t>(pi);
    candidate_start_[near_layer_count_] = fill;
  }
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto [p, q] = pair_[k];
    if (near_flag_[p]) candidate_q_[partner_fill_[p]++] = q;
    if (near_flag_[q]) candidate_q_[partner_fill_[q]++] = p;
  }
  // Each particle's candidates in index order: the collisions' order then does not depend
  // on the order the search met them in.
  for (std::size_t li = 0; li < near_layer_count_; ++li)
    std::sort(candidate_q_.begin() + candidate_start_[li], candidate_q_.begin() + candidate_start_[li + 1]);
  candidates_valid_ = !overflow;
}

Eigen::Vector3i Cloth::cell_of(const Eigen::Vector3d& p, double cell_m) const {
  return (p / cell_m).array().floor().cast<int>();
}

std::uint32_t Cloth::cell_hash(const Eigen::Vector3i& cell) const {
  const std::uint32_t h = (static_cast<std::uint32_t>(cell.x()) * 73856093u) ^
                          (static_cast<std::uint32_t>(cell.y()) * 19349663u) ^
                          (static_cast<std::uint32_t>(cell.z()) * 83492791u);
  return h & bucket_mask_;
}

void Cloth::build_hash(double cell_m) {
  std::fill(bucket_start_.begin(), bucket_start_.end(), 0u);
  for (std::size_t p = 0; p < count_; ++p) {
    cell_[p] = cell_of(x_[p], cell_m);
    ++bucket_start_[cell_hash(cell_[p]) + 1];
  }
  for (std::size_t b = 1; b < bucket_start_.size(); ++b) bucket_start_[b] += bucket_start_[b - 1];
  std::copy(bucket_start_.begin(), bucket_start_.end() - 1, bucket_fill_.begin());
  // In index order within a bucket, so the sweep below is the same every run.
  for (std::size_t p = 0; p < count_; ++p) sorted_[bucket_fill_[cell_hash(cell_[p])]++] = static_cast<std::uint32_t>(p);
}

void Cloth::next_query() {
  if (++query_ == 0) {  // marks wrapped around: forget them all
    std::fill(particle_mark_.begin(), particle_mark_.end(), 0u);
    std::fill(triangle_mark_.begin(), triangle_mark_.end(), 0u);
    query_ = 1;
  }
}

void Cloth::begin_query(std::uint32_t p) {
  next_query();
  for (std::uint32_t t = 0; t < vertex_triangle_count_[p]; ++t) triangle_mark_[vertex_triangles_[p][t]] = query_;
  particle_mark_[p] = query_;
}

void Cloth::solve_self_collisions() {
  const double reach2 = cell_m_ * cell_m_;
  for (std::size_t li = 0; li < near_layer_count_; ++li) {
    const std::uint32_t p = near_layer_[li];
    begin_query(p);
    if (candidates_valid_) {  // the step's neighbours of p, each once
      for (std::uint32_t k = candidate_start_[li]; k < candidate_start_[li + 1]; ++k) {
        const std::uint32_t q = candidate_q_[k];
        if ((x_[q] - x_[p]).squaredNorm() > reach2) continue;
        collide_with_triangles_of(p, q);
      }
      continue;
    }
    const Eigen::Vector3i cell = cell_[p];  // where the hash put p, even if it moved since
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::uint32_t b = cell_hash(cell + Eigen::Vector3i(dx, dy, dz));
          for (std::uint32_t k = bucket_start_[b]; k < bucket_start_[b + 1]; ++k) {
            const std::uint32_t q = sorted_[k];
            if (particle_mark_[q] == query_) continue;
            particle_mark_[q] = query_;
            if ((x_[q] - x_[p]).squaredNorm() > reach2) continue;
            // Neighbours in the grid are kept apart by the stretch and bending constraints.
            if (grid_distance(p, q) <= 1) continue;
            collide_with_triangles_of(p, q);
          }
        }
  }
}

void Cloth::collide_with_triangles_of(std::uint32_t p, std::uint32_t q) {
  const double thickness = settings_.thickness_m;
  const double contact = thickness + settings_.layer_rub_m;  // within this, layers rub
  const double mu = settings_.friction;
  // The weight's share of a normal correction in one substep: the friction of layers at rest
  // on each other (used only when layer_rub_m > 0).
  const double resting_normal_m = settings_.layer_rub_m > 0 ? settings_.gravity_mps2.norm() * substep_h_s_ * substep_h_s_ : 0.0;
  // Particle-triangle: p is kept `thickness` away on the side it came from, so
  // it cannot slip between the particles of another layer. (A particle-particle
  // minimum distance was tried as well: pushing along the line between two
  // particles sometimes drove one through the other layer, and it is redundant.)
  for (std::uint32_t ti = 0; ti < vertex_triangle_count_[q]; ++ti) {
    const std::uint32_t t = vertex_triangles_[q][ti];
    if (triangle_mark_[t] == query_) continue;
    triangle_mark_[t] = query_;
    const auto [ia, ib, ic] = triangles_[t];
    if (grid_distance(p, ia) <= 1 || grid_distance(p, ib) <= 1 || grid_distance(p, ic) <= 1) continue;
    const Eigen::Vector3d& a = x_[ia];
    const Eigen::Vector3d e1 = x_[ib] - a, e2 = x_[ic] - a;
    Eigen::Vector3d normal = e1.cross(e2);
    const Eigen::Vector3d r = x_[p] - a;
    // Most triangles are rejected here, before any square root.
    const double raw_distance = r.dot(normal), normal2 = normal.squaredNorm();
    if (normal2 < 1e-28 || raw_distance * raw_distance >= contact * contact * normal2) continue;
    const double area2 = std::sqrt(normal2);
    normal /= area2;
    const double distance = raw_distance / area2;
    if (std::abs(distance) >= contact) continue;
    // Barycentric coordinates of p's projection.
    const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
    const double r1 = r.dot(e1), r2 = r.dot(e2);
    const double denom = d11 * d22 - d12 * d12;
    const double bv = (d22 * r1 - d12 * r2) / denom;
    const double bw = (d11 * r2 - d12 * r1) / denom;
    const double bu = 1.0 - bv - bw;
    if (bu < 0 || bv < 0 || bw < 0) continue;
    const Eigen::Vector3d prev_normal =
        (x_prev_[ib] - x_prev_[ia]).cross(x_prev_[ic] - x_prev_[ia]);
    const double side = (x_prev_[p] - x_prev_[ia]).dot(prev_normal) >= 0 ? 1.0 : -1.0;
    const double violation = std::min(0.0, side * distance - thickness);  // < 0 inside the layer; 0 rubbing only
    if (violation == 0 && resting_normal_m == 0) continue;
    const double wsum = w_[p] + w_[ia] * bu * bu + w_[ib] * bv * bv + w_[ic] * bw * bw;
    if (wsum == 0) continue;
    const Eigen::Vector3d n = side * normal;
    const double dlambda = -violation / wsum;
    // Friction: relative sliding cancelled up to mu times the normal correction.
    const Eigen::Vector3d rel = (x_[p] - x_prev_[p]) - bu * (x_[ia] - x_prev_[ia]) -
                                bv * (x_[ib] - x_prev_[ib]) - bw * (x_[ic] - x_prev_[ic]);
    Eigen::Vector3d slide = rel - rel.dot(n) * n;
    const double slide_norm = slide.norm();
    const double limit = mu * std::max(-violation, resting_normal_m);  // the normal correction of p relative to the face
    if (slide_norm > limit && slide_norm > 0) slide *= limit / slide_norm;
    const Eigen::Vector3d move = dlambda * n - slide / wsum;
    x_[p] += w_[p] * move;
    x_[ia] -= (w_[ia] * bu) * move;
    x_[ib] -= (w_[ib] * bv) * move;
    x_[ic] -= (w_[ic] * bw) * move;
    // Where each was pushed, for the velocity update (which caps the separating speed).
    const Eigen::Vector3d push = dlambda * n;
    pushed_m_[p] += w_[p] * push;
    pushed_m_[ia] -= (w_[ia] * bu) * push;
    pushed_m_[ib] -= (w_[ib] * bv) * push;
    pushed_m_[ic] -= (w_[ic] * bw) * push;
    any_pushed_ = true;
  }
}

void Cloth::solve_surface_contacts() {
  const double r = 0.5 * settings_.thickness_m;
  const double mu = settings_.friction;
  const double top = settings_.table_height_m;
  const Eigen::Vector2d lo = settings_.table_min_xy_m, hi = settings_.table_max_xy_m;
  // Moves p by `correction` along the surface's outward `normal`, and
  // cancels its sliding since the substep began up to mu times that correction.
  auto push_out = [&](Eigen::Vector3d& p, const Eigen::Vector3d& before, const Eigen::Vector3d& normal,
                      double correction) {
    p += correction * normal;
    const Eigen::Vector3d moved = p - before;
    Eigen::Vector3d slide = moved - moved.dot(normal) * normal;
    const double slide_norm = slide.norm();
    const double limit = mu * correction;
    if (slide_norm > limit) slide *= limit / slide_norm;
    p -= slide;
  };
  for (std::size_t i = 0; i < count_; ++i) {
    if (w_[i] == 0) continue;
    Eigen::Vector3d& p = x_[i];
    const Eigen::Vector3d& before = x_prev_[i];
    if (p.z() - top >= r) continue;  // clear of the table top, hence of its sides and the floor
    if (p.z() > top && p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y()) {
      // Over the top, within r of it (most of a cloth lying on the table): the general case
      // below with its normal +z written out, the same arithmetic.
      const double distance = p.z() - top;
      if (distance < r) {
        p.z() += r - distance;
        const double sx = p.x() - before.x(), sy = p.y() - before.y();
        const double slide_norm = std::sqrt(sx * sx + sy * sy);
        const double limit = mu * (r - distance);
        const double scale = slide_norm > limit ? limit / slide_norm : 1.0;
        p.x() -= sx * scale;
        p.y() -= sy * scale;
      }
      if (p.z() < r) push_out(p, before, Eigen::Vector3d::UnitZ(), r - p.z());
      continue;
    }
    // The table is a box from the floor to its top; particles keep r away from it, so its
    // edges are rounded by r and a cloth slides over them without jumps.
    const Eigen::Vector3d closest(std::clamp(p.x(), lo.x(), hi.x()), std::clamp(p.y(), lo.y(), hi.y()),
                                  std::min(p.z(), top));
    const Eigen::Vector3d outside = p - closest;
    const double distance = outside.norm();
    if (distance > 0) {
      if (distance < r) push_out(p, before, outside / distance, r - distance);
    } else if (before.z() >= top) {  // went in through the top
      push_out(p, before, Eigen::Vector3d::UnitZ(), top + r - p.z());
    } else {  // went in through a side: out through the nearest one
      const double depths[4] = {p.x() - lo.x(), hi.x() - p.x(), p.y() - lo.y(), hi.y() - p.y()};
      const int side = static_cast<int>(std::min_element(depths, depths + 4) - depths);
      static constexpr double kNormals[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
      push_out(p, before, Eigen::Vector3d(kNormals[side][0], kNormals[side][1], 0), depths[side] + r);
    }
    if (p.z() < r) push_out(p, before, Eigen::Vector3d::UnitZ(), r - p.z());
  }
}

double Cloth::max_speed_mps() const {
  double fastest = 0;
  for (const auto& v : v_) fastest = std::max(fastest, v.norm());
  return fastest;
}

bool Cloth::grasp(std::span<const std::uint32_t> particles, std::span<const Eigen::Vector3d> targets_m) {
  if (particles.size() != targets_m.size() || particles.size() > grasped_.size()) return false;
  for (std::size_t k = 0; k < particles.size(); ++k) {
    if (particles[k] >= count_ || !finite(targets_m[k])) return false;
    for (std::size_t m = 0; m < k; ++m)
      if (particles[m] == particles[k]) return false;
  }
  release();
  for (std::size_t k = 0; k < particles.size(); ++k) {
    grasped_[k] = particles[k];
    grasp_from_m_[k] = x_[particles[k]];
    grasp_to_m_[k] = targets_m[k];
    w_[particles[k]] = 0;
  }
  grasp_count_ = particles.size();
  denominator_h_s_ = 0;  // the weights changed
  asleep_ = false;
  slow_s_ = 0;
  return true;
}

bool Cloth::move_grasped(std::span<const Eigen::Vector3d> targets_m) {
  if (targets_m.size() != grasp_count_) return false;
  for (const auto& t : targets_m)
    if (!finite(t)) return false;
  for (std::size_t k = 0; k < grasp_count_; ++k) {
    grasp_from_m_[k] = x_[grasped_[k]];
    grasp_to_m_[k] = targets_m[k];
  }
  return true;
}

void Cloth::release() {
  for (std::size_t k = 0; k < grasp_count_; ++k) w_[grasped_[k]] = particle_w_;
  if (grasp_count_ > 0) denominator_h_s_ = 0;  // the weights changed
  grasp_count_ = 0;
}

std::vector<std::uint32_t> Cloth::nearest_particles(const Eigen::Vector3d& point_m, double radius_m) const {
  std::vector<std::pair<double, std::uint32_t>> found;
  const double r2 = radius_m * radius_m;
  for (std::size_t p = 0; p < count_; ++p) {
    const double d2 = (x_[p] - point_m).squaredNorm();
    if (d2 <= r2) found.emplace_back(d2, static_cast<std::uint32_t>(p));
  }
  std::sort(found.begin(), found.end());
  std::vector<std::uint32_t> result;
  result.reserve(found.size());
  for (const auto& f : found) result.push_back(f.second);
  return result;
}

void Cloth::reset_flat(const Eigen::Vector2d& center_xy_m, double yaw_rad, bool front_up, double drop_height_m) {
  release();
  search_valid_ = false;
  asleep_ = false;
  slow_s_ = 0;
  const double half_i = 0.5 * (grid_columns_ - 1), half_j = 0.5 * (grid_rows_ - 1);
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector2d lo = settings_.table_min_xy_m, hi = settings_.table_max_xy_m;
  const double lift = 0.5 * settings_.thickness_m + 0.001 + drop_height_m;
  for (std::size_t p = 0; p < count_; ++p) {
    const double u = (column_[p] - half_i) * spacing_m_;
    // Turned over by mirroring local y: the winding, hence the front, then faces -z.
    const double v = (front_up ? 1.0 : -1.0) * (row_[p] - half_j) * spacing_m_;
    const Eigen::Vector2d xy = center_xy_m + Eigen::Vector2d(c * u - s * v, s * u + c * v);
    const bool on_table = xy.x() >= lo.x() && xy.x() <= hi.x() && xy.y() >= lo.y() && xy.y() <= hi.y();
    x_[p] = Eigen::Vector3d(xy.x(), xy.y(), (on_table ? settings_.table_height_m : 0.0) + lift);
    x_prev_[p] = x_[p];
    v_[p].setZero();
  }
}

void Cloth::crumple(std::uint64_t seed, int n_actions) {
  std::mt19937_64 rng(seed);
  constexpr double kDt = 1.0 / 60.0;
  const Eigen::Vector2d lo = settings_.table_min_xy_m, hi = settings_.table_max_xy_m;
  const Eigen::Vector2d center = 0.5 * (lo + hi);
  const double top = settings_.table_height_m;
  auto run = [&](double seconds) {
    for (int k = 0, steps = static_cast<int>(std::lround(seconds / kDt)); k < steps; ++k) step(kDt);
  };
  for (int action = 0; action < n_actions; ++action) {
    const auto particle = static_cast<std::uint32_t>(rng() % count_);
    const double lift_m = 0.15 + 0.10 * uniform01(rng);
    Eigen::Vector2d drop = center + 0.1 * Eigen::Vector2d(uniform01(rng) - 0.5, uniform01(rng) - 0.5);
    drop = drop.cwiseMax(lo).cwiseMin(hi);

    const Eigen::Vector3d start = x_[particle];
    const Eigen::Vector3d up(start.x(), start.y(), std::max(start.z(), top) + lift_m);
    const Eigen::Vector3d over(drop.x(), drop.y(), top + lift_m);
    Eigen::Vector3d target = start;
    grasp({&particle, 1}, {&target, 1});
    // Lift, then carry, each in 0.5 s at constant speed.
    for (const auto& [from, to] : {std::pair{start, up}, std::pair{up, over}}) {
      constexpr int kSteps = 30;
      for (int k = 1; k <= kSteps; ++k) {
        target = from + (to - from) * (static_cast<double>(k) / kSteps);
        move_grasped({&target, 1});
        step(kDt);
      }
    }
    run(0.3);  // let the swing die down a little before dropping
    release();
    // Settle: until every particle is slower than 1 mm/s, within 5 s.
    run(1.0);
    for (int k = 0; k < 240 && max_speed_mps() >= 1e-3; ++k) step(kDt);
  }
}

}  // namespace nuno::sim
