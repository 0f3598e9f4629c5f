// The cloth solver: stability at rest and after drops, settling, stretch, table friction,
// determinism, grasping, layering of a fold, a fold that stays, sleep, and a step() that
// never allocates.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "nuno/sim/cloth.hpp"
#include "nuno/sim/cloth_view.hpp"

// Counts heap allocations through operator new, to pin "step() never allocates".
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace nuno::sim {
namespace {

constexpr double kDt = 1.0 / 60.0;

void run(Cloth& cloth, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds / kDt));
  for (int k = 0; k < steps; ++k) ASSERT_TRUE(cloth.step(kDt));
}

double max_speed(const Cloth& cloth) {
  double s = 0;
  for (const auto& v : cloth.velocities()) s = std::max(s, v.norm());
  return s;
}

// Largest relative change of a grid edge (rows and columns) from its rest length.
double max_edge_strain(const Cloth& cloth) {
  const int n = cloth.particles_per_side();
  const auto x = cloth.positions();
  double strain = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (i + 1 < n) strain = std::max(strain, std::abs((x[j * n + i + 1] - x[j * n + i]).norm() / cloth.spacing_m() - 1));
      if (j + 1 < n) strain = std::max(strain, std::abs((x[(j + 1) * n + i] - x[j * n + i]).norm() / cloth.spacing_m() - 1));
    }
  return strain;
}

Eigen::Vector3d centroid(const Cloth& cloth) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : cloth.positions()) c += p;
  return c / static_cast<double>(cloth.positions().size());
}

Eigen::Vector2d table_center(const ClothSettings& s) { return 0.5 * (s.table_min_xy_m + s.table_max_xy_m); }

// Finite, above the floor, and within half a metre of the table around it and 1 m above it.
::testing::AssertionResult finite_and_bounded(const Cloth& cloth) {
  const auto& s = cloth.settings();
  const auto x = cloth.positions();
  for (std::size_t p = 0; p < x.size(); ++p) {
    const auto& q = x[p];
    if (!q.allFinite()) return ::testing::AssertionFailure() << "particle " << p << " is not finite";
    if (q.x() < s.table_min_xy_m.x() - 0.5 || q.x() > s.table_max_xy_m.x() + 0.5 || q.y() < s.table_min_xy_m.y() - 0.5 ||
        q.y() > s.table_max_xy_m.y() + 0.5 || q.z() < 0 || q.z() > s.table_height_m + 1.0)
      return ::testing::AssertionFailure() << "particle " << p << " left the box at " << q.transpose();
  }
  return ::testing::AssertionSuccess();
}

// Nothing over the table is below its top.
::testing::AssertionResult above_table(const Cloth& cloth) {
  const auto& s = cloth.settings();
  const auto x = cloth.positions();
  for (std::size_t p = 0; p < x.size(); ++p) {
    const auto& q = x[p];
    const bool over = q.x() >= s.table_min_xy_m.x() && q.x() <= s.table_max_xy_m.x() &&
                      q.y() >= s.table_min_xy_m.y() && q.y() <= s.table_max_xy_m.y();
    if (over && q.z() < s.table_height_m)
      return ::testing::AssertionFailure() << "particle " << p << " is in the table at " << q.transpose();
  }
  return ::testing::AssertionSuccess();
}

TEST(ClothTest, StaysFiniteBoundedAndUnstretchedAtRestOnTheTableFor10s) {
  Cloth cloth;
  for (int k = 0; k < 600; ++k) {
    ASSERT_TRUE(cloth.step(kDt));
    ASSERT_TRUE(finite_and_bounded(cloth)) << "at step " << k;
  }
  EXPECT_TRUE(above_table(cloth));
  EXPECT_LT(max_edge_strain(cloth), 0.02);
  EXPECT_LT(max_speed(cloth), 1e-3);
}

TEST(ClothTest, StaysFiniteAndSettlesOnTheTableAfterADropFrom30cm) {
  Cloth cloth;
  cloth.reset_flat(table_center(cloth.settings()), 0.4, true, 0.3);
  for (int k = 0; k < 600; ++k) {
    ASSERT_TRUE(cloth.step(kDt));
    ASSERT_TRUE(finite_and_bounded(cloth)) << "at step " << k;
    ASSERT_TRUE(above_table(cloth)) << "at step " << k;
    if (k == 240) {
      EXPECT_LT(max_speed(cloth), 1e-3) << "not settled 4 s after the drop";
    }
  }
  EXPECT_LT(max_speed(cloth), 1e-3);
  EXPECT_LT(max_edge_strain(cloth), 0.1);
}

TEST(ClothTest, StaysFiniteAndSettlesAfterBeingDroppedByACorner) {
  Cloth cloth;
  const std::uint32_t corner = 0;
  Eigen::Vector3d target = cloth.positions()[corner];
  ASSERT_TRUE(cloth.grasp({&corner, 1}, {&target, 1}));
  for (int k = 1; k <= 60; ++k) {
    target.z() += 0.3 / 60;
    ASSERT_TRUE(cloth.move_grasped({&target, 1}));
    ASSERT_TRUE(cloth.step(kDt));
  }
  run(cloth, 1.0);
  cloth.release();
  for (int k = 0; k < 540; ++k) {
    ASSERT_TRUE(cloth.step(kDt));
    ASSERT_TRUE(finite_and_bounded(cloth)) << "at step " << k;
    ASSERT_TRUE(above_table(cloth)) << "at step " << k;
  }
  EXPECT_LT(max_speed(cloth), 1e-3);
  EXPECT_LT(max_edge_strain(cloth), 0.1);
}

TEST(ClothTest, GraspedCornerFollowsItsTargetAndTheClothHangsBelowIt) {
  Cloth cloth;
  const std::uint32_t corner = 0;
  const Eigen::Vector3d start = cloth.positions()[corner];
  Eigen::Vector3d target = start;
  ASSERT_TRUE(cloth.grasp({&corner, 1}, {&target, 1}));
  for (int k = 1; k <= 60; ++k) {
    target = start + Eigen::Vector3d(0, 0, 0.2 * k / 60.0);
    ASSERT_TRUE(cloth.move_grasped({&target, 1}));
    ASSERT_TRUE(cloth.step(kDt));
    EXPECT_LT((cloth.positions()[corner] - target).norm(), 1e-12);
  }
  run(cloth, 3.0);
  EXPECT_LT((cloth.positions()[corner] - target).norm(), 1e-12);
  const auto x = cloth.positions();
  for (std::size_t p = 1; p < x.size(); ++p) EXPECT_LE(x[p].z(), target.z() + 1e-3) << "particle " << p;
  const Eigen::Vector3d c = centroid(cloth);
  EXPECT_LT(c.z(), target.z() - 0.03);
  EXPECT_LT(max_edge_strain(cloth), 0.1) << "stretched hanging under its own weight";
  EXPECT_TRUE(above_table(cloth));
}

TEST(ClothTest, TableFrictionHoldsAClothHangingPartlyOverTheEdge) {
  // 30% of the cloth over the table's +x edge: the hanging part pulls, friction holds.
  auto centroid_drift = [](double friction) {
    ClothSettings settings;
    settings.friction = friction;
    Cloth cloth(settings);
    const Eigen::Vector2d center(settings.table_max_xy_m.x() - settings.side_m * (0.5 - 0.3), 0.0);
    cloth.reset_flat(center, 0.0, true);
    run(cloth, 1.0);
    const Eigen::Vector3d before = centroid(cloth);
    run(cloth, 3.0);
    return (centroid(cloth) - before).head<2>().norm();
  };
  EXPECT_LT(centroid_drift(0.6), 0.005);
  EXPECT_GT(centroid_drift(0.0), 0.03) << "without friction it should slide off";
}

TEST(ClothTest, SameSeedGivesBitIdenticalPositions) {
  auto crumpled = [](std::uint64_t seed) {
    Cloth cloth;
    cloth.crumple(seed, 1);
    std::vector<Eigen::Vector3d> x(cloth.positions().begin(), cloth.positions().end());
    return x;
  };
  const auto a = crumpled(7), b = crumpled(7), c = crumpled(8);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(Eigen::Vector3d)));
  EXPECT_NE(0, std::memcmp(a.data(), c.data(), a.size() * sizeof(Eigen::Vector3d)));
}

// The distance sweep four constraints at a time (AVX2) against two (SSE2), through a
// crumple: grasps, carries, drops and self-collision. Where the processor lacks AVX2 both
// runs take the SSE2 sweep and the test only checks determinism.
TEST(ClothTest, FourWideDistanceSweepIsBitIdenticalToTwoWide) {
  auto crumpled = [](bool avx2) {
    ClothSettings settings;
    settings.avx2_distance_sweep = avx2;
    Cloth cloth(settings);
    cloth.crumple(3, 2);
    return std::vector<Eigen::Vector3d>(cloth.positions().begin(), cloth.positions().end());
  };
  const auto four = crumpled(true), two = crumpled(false);
  ASSERT_EQ(four.size(), two.size());
  EXPECT_EQ(0, std::memcmp(four.data(), two.data(), four.size() * sizeof(Eigen::Vector3d)));
}

TEST(ClothTest, CrumpleLeavesACrumpledClothAtRestOnTheTable) {
  Cloth cloth;
  cloth.crumple(/*seed=*/1, /*n_actions=*/3);
  EXPECT_TRUE(finite_and_bounded(cloth));
  EXPECT_TRUE(above_table(cloth));
  double z_min = 1e9, z_max = -1e9;
  for (const auto& p : cloth.positions()) z_min = std::min(z_min, p.z()), z_max = std::max(z_max, p.z());
  EXPECT_GT(z_max - z_min, 0.01) << "still flat";
  EXPECT_TRUE(cloth.grasped().empty());
  // crumple() settles to 1 mm/s within 5 s; a few seeds keep creeping slowly (see cloth.hpp).
  EXPECT_LT(max_speed(cloth), 5e-3);
}

TEST(ClothTest, FoldedClothStaysLayeredAndOutOfTheTable) {
  Cloth cloth;
  const int n = cloth.particles_per_side();
  const auto& s = cloth.settings();
  // Grasp the edge at column 0 and carry it just past column n-1, over an arc.
  std::vector<std::uint32_t> edge;
  std::vector<Eigen::Vector3d> start, target;
  for (int j = 0; j < n; ++j) {
    edge.push_back(static_cast<std::uint32_t>(j * n));
    start.push_back(cloth.positions()[edge.back()]);
  }
  target = start;
  ASSERT_TRUE(cloth.grasp(edge, target));
  const double travel = s.side_m + 0.01;
  constexpr int kSteps = 120;
  for (int k = 1; k <= kSteps; ++k) {
    const double u = static_cast<double>(k) / kSteps;
    for (int j = 0; j < n; ++j)
      target[j] = start[j] + Eigen::Vector3d(travel * u, 0, 0.12 * std::sin(M_PI * u) + 0.02 * u);
    ASSERT_TRUE(cloth.move_grasped(target));
    ASSERT_TRUE(cloth.step(kDt));
  }
  run(cloth, 0.5);
  cloth.release();
  run(cloth, 3.0);
  ASSERT_TRUE(finite_and_bounded(cloth));
  EXPECT_TRUE(above_table(cloth));

  // In every row of the flat grid, particles of the folded-over half lie above those of the
  // other half they cover, by at least half the thickness.
  const auto x = cloth.positions();
  int covered = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n / 2 - 2; ++i) {
      const auto& top = x[j * n + i];
      for (int k = n / 2 + 2; k < n; ++k) {
        const auto& bottom = x[j * n + k];
        if ((top - bottom).head<2>().norm() > 0.5 * cloth.spacing_m()) continue;
        ++covered;
        EXPECT_GT(top.z() - bottom.z(), 0.5 * s.thickness_m) << "row " << j << ": column " << i << " over " << k;
      }
    }
  EXPECT_GT(covered, n * 3) << "the fold does not cover the other half";
}

// Thin cotton: folded in half on the table (one edge laid on the opposite edge), the cloth
// stays folded. Too stiff a bending springs the fold open (measured with the former
// bend_compliance 2e-2: in these 5 s the footprint grew 1.6 cm and the folded edge slid
// back 3.2 cm, and it kept opening).
TEST(ClothTest, FoldedInHalfStaysFoldedFor5s) {
  Cloth cloth;
  const int n = cloth.particles_per_side();
  const auto& s = cloth.settings();
  std::vector<std::uint32_t> edge;
  std::vector<Eigen::Vector3d> start, target;
  for (int j = 0; j < n; ++j) {
    edge.push_back(static_cast<std::uint32_t>(j * n));
    start.push_back(cloth.positions()[edge.back()]);
  }
  target = start;
  ASSERT_TRUE(cloth.grasp(edge, target));
  const double travel = s.side_m - cloth.spacing_m();  // onto the opposite edge's row of cells
  constexpr int kSteps = 120;
  for (int k = 1; k <= kSteps; ++k) {
    const double u = static_cast<double>(k) / kSteps;
    for (int j = 0; j < n; ++j)
      target[j] = start[j] + Eigen::Vector3d(travel * u, 0, 0.12 * std::sin(M_PI * u) + 0.006 * u);
    ASSERT_TRUE(cloth.move_grasped(target));
    ASSERT_TRUE(cloth.step(kDt));
  }
  cloth.release();
  run(cloth, 0.5);
  auto extent_x = [&] {
    double lo = 1e9, hi = -1e9;
    for (const auto& p : cloth.positions()) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
    return hi - lo;
  };
  auto fold_edge_x = [&] {  // where the grasped edge lies, mean over its particles
    double x = 0;
    for (std::uint32_t p : edge) x += cloth.positions()[p].x();
    return x / n;
  };
  const double extent_before = extent_x(), edge_before = fold_edge_x();
  EXPECT_LT(extent_before, 0.6 * s.side_m) << "not folded in half";
  run(cloth, 5.0);
  ASSERT_TRUE(finite_and_bounded(cloth));
  EXPECT_TRUE(above_table(cloth));
  EXPECT_LT(extent_x(), extent_before + 0.01) << "the fold sprang open";
  EXPECT_GT(fold_edge_x(), edge_before - 0.02) << "the folded edge slid back";
  EXPECT_LT(extent_x(), 0.6 * s.side_m);
}

TEST(ClothTest, TrianglesFaceUpWhenFrontUpAndDownWhenTurnedOver) {
  Cloth cloth;
  for (const bool front_up : {true, false}) {
    cloth.reset_flat(table_center(cloth.settings()), 0.7, front_up);
    const auto x = cloth.positions();
    EXPECT_EQ(cloth.triangles().size(), 2u * 24u * 24u);
    for (const auto& [a, b, c] : cloth.triangles()) {
      const double nz = (x[b] - x[a]).cross(x[c] - x[a]).z();
      EXPECT_EQ(nz > 0, front_up);
    }
  }
}

TEST(ClothTest, NearestParticlesAreSortedByDistanceWithinTheRadius) {
  Cloth cloth;
  const Eigen::Vector3d corner = cloth.positions()[0];
  const auto found = cloth.nearest_particles(corner + Eigen::Vector3d(0.001, 0.001, 0.0), 1.5 * cloth.spacing_m());
  ASSERT_EQ(found.size(), 4u);  // the corner cell
  EXPECT_EQ(found[0], 0u);
  EXPECT_EQ(found[3], static_cast<std::uint32_t>(cloth.particles_per_side() + 1));
  EXPECT_TRUE(cloth.nearest_particles(corner + Eigen::Vector3d(0, 0, 1), 0.1).empty());
}

TEST(ClothTest, RefusesBadGraspsAndSteps) {
  Cloth cloth;
  const std::uint32_t twice[] = {3, 3};
  const std::uint32_t outside[] = {100000};
  const Eigen::Vector3d two[] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  const Eigen::Vector3d nan[] = {Eigen::Vector3d::Constant(NAN)};
  EXPECT_FALSE(cloth.grasp(twice, two));
  EXPECT_FALSE(cloth.grasp(outside, {two, 1}));
  EXPECT_FALSE(cloth.grasp({twice, 1}, nan));
  EXPECT_FALSE(cloth.grasp({twice, 1}, two));
  EXPECT_TRUE(cloth.grasped().empty());
  EXPECT_FALSE(cloth.move_grasped({two, 1}));
  EXPECT_FALSE(cloth.step(0.0));
  EXPECT_FALSE(cloth.step(NAN));
  EXPECT_FALSE(cloth.step(1.0));
}

TEST(ClothTest, BadSettingsNameTheSettingAndTheFix) {
  ClothSettings settings;
  settings.particles_per_side = 2;
  try {
    Cloth cloth(settings);
    FAIL() << "accepted 2 particles per side";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("particles_per_side"), std::string::npos) << e.what();
  }
  settings = {};
  settings.thickness_m = 0.05;
  EXPECT_THROW(Cloth{settings}, std::invalid_argument);
}

TEST(ClothTest, StepAndMoveGraspedDoNotAllocate) {
  Cloth cloth;
  cloth.reset_flat(table_center(cloth.settings()), 0.0, true, 0.1);
  const std::uint32_t corner = 0;
  Eigen::Vector3d target = cloth.positions()[corner] + Eigen::Vector3d(0, 0, 0.1);
  ASSERT_TRUE(cloth.grasp({&corner, 1}, {&target, 1}));
  const long before = g_allocations.load();
  for (int k = 0; k < 60; ++k) {
    target.x() += 0.001;
    cloth.move_grasped({&target, 1});
    cloth.step(kDt);
  }
  cloth.release();
  cloth.step(kDt);
  EXPECT_EQ(g_allocations.load(), before);
}

TEST(ClothTest, SleepsAtRestUntilAGraspOrResetWakesIt) {
  Cloth cloth;
  run(cloth, 1.0);
  ASSERT_TRUE(cloth.asleep()) << "flat and still for 1 s";
  const std::vector<Eigen::Vector3d> before(cloth.positions().begin(), cloth.positions().end());
  const double t = cloth.time_s();
  run(cloth, 1.0);
  EXPECT_NEAR(cloth.time_s(), t + 1.0, 1e-9);
  EXPECT_EQ(0, std::memcmp(before.data(), cloth.positions().data(), before.size() * sizeof(Eigen::Vector3d)));
  EXPECT_EQ(max_speed(cloth), 0.0);

  const std::uint32_t corner = 0;
  Eigen::Vector3d target = cloth.positions()[corner] + Eigen::Vector3d(0, 0, 0.05);
  ASSERT_TRUE(cloth.grasp({&corner, 1}, {&target, 1}));
  EXPECT_FALSE(cloth.asleep());
  run(cloth, 2.0);
  EXPECT_FALSE(cloth.asleep()) << "never asleep while grasped";
  EXPECT_LT((cloth.positions()[corner] - target).norm(), 1e-12);
  cloth.release();
  run(cloth, 3.0);
  EXPECT_TRUE(cloth.asleep());
  cloth.reset_flat(table_center(cloth.settings()), 0.0, true, 0.1);
  EXPECT_FALSE(cloth.asleep());
  run(cloth, 0.2);
  EXPECT_LT(centroid(cloth).z(), cloth.settings().table_height_m + 0.1) << "a reset cloth falls";

  ClothSettings insomniac;
  insomniac.sleep_speed_mps = 0;
  Cloth awake(insomniac);
  run(awake, 1.0);
  EXPECT_FALSE(awake.asleep());
}

TEST(ClothTest, UpdatingTheClothMeshAllocatesOnlyTheFirstTime) {
  Cloth cloth;
  TriangleMesh mesh;
  update_cloth_mesh(cloth, mesh);
  ASSERT_EQ(mesh.vertices.size(), cloth.positions().size());
  ASSERT_EQ(mesh.triangles.size(), cloth.triangles().size());
  ASSERT_EQ(mesh.colors.size(), mesh.triangles.size());
  ASSERT_EQ(mesh.back_colors.size(), mesh.triangles.size());
  EXPECT_TRUE(mesh.two_sided);
  cloth.reset_flat(table_center(cloth.settings()), 0.0, true, 0.2);
  run(cloth, 0.1);
  const long before = g_allocations.load();
  update_cloth_mesh(cloth, mesh);
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_LT((mesh.vertices[7].cast<double>() - cloth.positions()[7]).norm(), 1e-6);
  EXPECT_EQ(mesh.colors[3].r, kClothFrontColor.r);
  EXPECT_EQ(mesh.back_colors[3].g, kClothBackColor.g);
}

}  // namespace
}  // namespace nuno::sim
