// The pick-candidate pipeline on images the simulator's renderer draws of the robot, the
// table and the handkerchief, checked against the renderer's own label image (which pixels
// show the cloth's front or back) and the cloth's particles: the independent truth.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nuno/perception/grasp_detector.hpp"
#include "nuno/sim/cloth.hpp"
#include "nuno/sim/cloth_view.hpp"
#include "scene.hpp"

// Counts heap allocations through operator new (the detector's own containers), for the
// no-allocation-after-warm-up promise.
namespace {
std::atomic<long> g_allocations{0};
}
// GCC pairs the free() below with its built-in operator new and warns; both are replaced here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace nuno::perception {
namespace {

// How far a pick may be from the true edge: the boundary of the renderer's cloth pixels.
constexpr int kEdgeTolerance_px = 2;

/// HSV straight from its definition, in floating point: the reference for the classifier.
PixelLabel reference_label(int r, int g, int b, const ColorThresholds& t) {
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  const double value = mx / 255.0, chroma = mx - mn;
  if (chroma <= 0 || value < t.min_value || chroma / mx < t.min_saturation) return kOtherPixel;
  double hue;
  if (mx == r) hue = 60.0 * (g - b) / chroma;
  else if (mx == g) hue = 120.0 + 60.0 * (b - r) / chroma;
  else hue = 240.0 + 60.0 * (r - g) / chroma;
  if (hue < 0) hue += 360;
  if (hue <= t.red_hue_half_width_deg || hue >= 360 - t.red_hue_half_width_deg) return kRedPixel;
  if (hue >= t.green_hue_min_deg && hue <= t.green_hue_max_deg) return kGreenPixel;
  return kOtherPixel;
}

/// Distance from the reference's decision boundaries (to skip pixels where rounding decides).
double margin(int r, int g, int b, const ColorThresholds& t) {
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  if (mx == mn) return 1;
  const double chroma = mx - mn;
  double hue = mx == r ? 60.0 * (g - b) / chroma : mx == g ? 120.0 + 60.0 * (b - r) / chroma : 240.0 + 60.0 * (r - g) / chroma;
  if (hue < 0) hue += 360;
  const double hue_margin = std::min({std::abs(hue - t.red_hue_half_width_deg), std::abs(hue - (360 - t.red_hue_half_width_deg)),
                                      std::abs(hue - t.green_hue_min_deg), std::abs(hue - t.green_hue_max_deg)}) / 360.0;
  return std::min({hue_margin, std::abs(chroma / mx - t.min_saturation), std::abs(mx / 255.0 - t.min_value)});
}

TEST(ColorClassifierTest, AgreesWithTheHsvDefinition) {
  const ColorThresholds thresholds;
  const ColorClassifier classifier(thresholds);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> channel(0, 255);
  int compared = 0;
  for (int i = 0; i < 200000; ++i) {
    const int r = channel(rng), g = channel(rng), b = channel(rng);
    if (margin(r, g, b, thresholds) < 0.003) continue;
    ++compared;
    ASSERT_EQ(classifier.classify(r, g, b), reference_label(r, g, b, thresholds)) << r << " " << g << " " << b;
  }
  EXPECT_GT(compared, 190000);
}

TEST(ColorClassifierTest, TellsTheClothColoursFromTheSceneInLightAndShadow) {
  const ColorClassifier classifier;
  auto shaded = [](sim::Rgb c, double shade) {
    return sim::Rgb{static_cast<std::uint8_t>(std::min(255.0, c.r * shade + 0.5)),
                    static_cast<std::uint8_t>(std::min(255.0, c.g * shade + 0.5)),
                    static_cast<std::uint8_t>(std::min(255.0, c.b * shade + 0.5))};
  };
  // Renderer: shade = ambient 0.35 + diffuse; URDF materials and the renderer's floor and background.
  const sim::Rgb others[] = {{115, 133, 148}, {235, 235, 230}, {140, 145, 153}, {56, 59, 64}, {31, 31, 33},
                             {89, 92, 97},    {13, 13, 20},    {110, 110, 105}, {190, 190, 190}};
  for (double shade = 0.35; shade <= 1.0; shade += 0.05) {
    const sim::Rgb front = shaded(sim::kClothFrontColor, shade), back = shaded(sim::kClothBackColor, shade);
    EXPECT_EQ(classifier.classify(front.r, front.g, front.b), kRedPixel) << shade;
    EXPECT_EQ(classifier.classify(back.r, back.g, back.b), kGreenPixel) << shade;
    for (const sim::Rgb& other : others) {
      const sim::Rgb c = shaded(other, shade);
      EXPECT_EQ(classifier.classify(c.r, c.g, c.b), kOtherPixel) << int(c.r) << " " << int(c.g) << " " << int(c.b);
    }
  }
}

// ---------------------------------------------------------------------------------------

/// One rendered view and what the detector made of it.
class GraspDetectorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { scene_ = new testing::HeadCameraScene(); }
  static void TearDownTestSuite() {
    delete scene_;
    scene_ = nullptr;
  }

  const Detection& render_and_detect(const sim::Cloth* cloth) {
    scene_->render(cloth, rgb_, truth_);
    const Detection& d = detector_.detect(rgb_, ChannelOrder::kRgb, scene_->camera());
    save_for_inspection(d);
    return d;
  }
  /// With $NUNO_PERCEPTION_TEST_IMAGES set to a folder, writes each test image there with
  /// the square, picks and drops drawn, to look at.
  void save_for_inspection(const Detection& d) {
    const char* folder = std::getenv("NUNO_PERCEPTION_TEST_IMAGES");
    if (!folder) return;
    cv::Mat bgr;
    cv::cvtColor(rgb_, bgr, cv::COLOR_RGB2BGR);
    if (d.cloth_found) {
      cv::rectangle(bgr, cv::Rect2d(d.square.u_px, d.square.v_px, d.square.side_px, d.square.side_px), {0, 255, 255});
      for (int k = 0; k < kPickCount; ++k) {
        const cv::Point p(static_cast<int>(d.picks[k].u_px), static_cast<int>(d.picks[k].v_px));
        cv::circle(bgr, p, 3, {255, 255, 255}, 1);
        cv::putText(bgr, std::to_string(k), p + cv::Point(4, -4), cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255});
      }
    }
    for (const TablePoint& p : d.drops) cv::drawMarker(bgr, cv::Point(static_cast<int>(p.u_px), static_cast<int>(p.v_px)), {255, 255, 0});
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    cv::imwrite(std::string(folder) + "/" + info->name() + "_" + std::to_string(image_index_++) + ".png", bgr);
  }
  int image_index_ = 0;
  std::uint8_t truth(int u, int v) const {
    return truth_[static_cast<std::size_t>(v) * static_cast<std::size_t>(rgb_.cols) + static_cast<std::size_t>(u)];
  }
  bool truth_cloth(int u, int v) const {
    return u >= 0 && v >= 0 && u < rgb_.cols && v < rgb_.rows && truth(u, v) != 0;
  }

  /// Every pick is a true cloth pixel within kEdgeTolerance_px of a non-cloth pixel, lies in
  /// the square, and its scan line holds no cloth before it (beyond the tolerance).
  void expect_picks_on_the_true_edge(const Detection& d) {
    ASSERT_TRUE(d.cloth_found);
    const auto lines = scan_lines(d.square);
    for (int k = 0; k < kPickCount; ++k) {
      const TablePoint& p = d.picks[static_cast<std::size_t>(k)];
      const int u = static_cast<int>(p.u_px), v = static_cast<int>(p.v_px);
      ASSERT_TRUE(truth_cloth(u, v)) << "pick " << k << " at " << u << "," << v << " is not on the cloth";
      bool near_edge = false;
      for (int dv = -kEdgeTolerance_px; dv <= kEdgeTolerance_px; ++dv)
        for (int du = -kEdgeTolerance_px; du <= kEdgeTolerance_px; ++du) near_edge |= !truth_cloth(u + du, v + dv);
      EXPECT_TRUE(near_edge) << "pick " << k << " at " << u << "," << v << " is more than " << kEdgeTolerance_px
                             << " px inside the cloth";
      EXPECT_GE(p.u_px, d.square.u_px - 0.5);
      EXPECT_LE(p.u_px, d.square.u_px + d.square.side_px + 0.5);
      EXPECT_GE(p.v_px, d.square.v_px - 0.5);
      EXPECT_LE(p.v_px, d.square.v_px + d.square.side_px + 0.5);
      // Walk back along the scan line from the pick towards the side: no true cloth there.
      const ScanLine& line = lines[static_cast<std::size_t>(k)];
      const int du = -line.direction.x(), dv = -line.direction.y();
      for (int s = kEdgeTolerance_px + 1;; ++s) {
        const int x = u + s * du, y = v + s * dv;
        if (x < 0 || y < 0 || x >= rgb_.cols || y >= rgb_.rows) break;
        if ((du != 0 && std::abs(x - line.start_px.x()) < 0.5) || (dv != 0 && std::abs(y - line.start_px.y()) < 0.5)) break;
        if (du < 0 && x < line.start_px.x()) break;
        if (du > 0 && x > line.start_px.x()) break;
        if (dv < 0 && y < line.start_px.y()) break;
        if (dv > 0 && y > line.start_px.y()) break;
        EXPECT_FALSE(truth_cloth(x, y)) << "pick " << k << ": cloth at " << x << "," << y << " before the edge";
      }
    }
  }

  void expect_red_shares_match_the_truth(const Detection& d, double tolerance = 0.02) {
    const sim::RedShare truth = sim::red_share(truth_);
    EXPECT_NEAR(d.red_share_of_cloth(), truth.of_cloth(), tolerance);
    EXPECT_NEAR(d.red_share_of_image(), truth.of_image(), tolerance * truth.of_image() + 1e-4);
    const double cloth_px = static_cast<double>(truth.front_px + truth.back_px);
    EXPECT_NEAR(static_cast<double>(d.extent.red_px + d.extent.green_px), cloth_px, 0.01 * cloth_px);
  }

  static sim::Cloth flat_cloth(double x_m, double y_m, double yaw_rad, bool front_up) {
    sim::Cloth cloth;
    cloth.reset_flat({x_m, y_m}, yaw_rad, front_up);
    return cloth;
  }

  static inline testing::HeadCameraScene* scene_ = nullptr;
  GraspDetector detector_;
  cv::Mat rgb_;
  std::vector<std::uint8_t> truth_;
};

/// Distance from `p` to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

TEST_F(GraspDetectorTest, FindsNoClothWhereThereIsNone) {
  const Detection& d = render_and_detect(nullptr);
  EXPECT_FALSE(d.cloth_found);
  EXPECT_EQ(d.extent.red_px, 0u);
  EXPECT_EQ(d.extent.green_px, 0u);  // the table, robot, floor and background are never cloth
  EXPECT_EQ(d.red_share_of_cloth(), 0.0);
  EXPECT_EQ(d.red_share_of_image(), 0.0);
  for (const TablePoint& drop : d.drops) EXPECT_TRUE(drop.on_table);
}

TEST_F(GraspDetectorTest, FindsTenPicksOnTheEdgeOfAFlatCloth) {
  for (const bool front_up : {true, false}) {
    for (const double yaw : {0.0, 0.2, 0.7}) {
      SCOPED_TRACE(::testing::Message() << "front_up " << front_up << " yaw " << yaw);
      const sim::Cloth cloth = flat_cloth(0.52, 0.02, yaw, front_up);  // all on the table
      const Detection& d = render_and_detect(&cloth);
      expect_picks_on_the_true_edge(d);
      expect_red_shares_match_the_truth(d);
      EXPECT_NEAR(d.red_share_of_cloth(), front_up ? 1.0 : 0.0, 1e-9);
    }
  }
}

TEST_F(GraspDetectorTest, FindsTenPicksOnTheEdgeOfACrumpledCloth) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    sim::Cloth cloth = flat_cloth(0.45, 0.0, 0.0, seed % 2 == 0);
    cloth.crumple(seed, 3);
    const Detection& d = render_and_detect(&cloth);
    expect_picks_on_the_true_edge(d);
    expect_red_shares_match_the_truth(d);
  }
}

TEST_F(GraspDetectorTest, PicksOfAFlatClothMapToPointsOnTheCloth) {
  const sim::Cloth cloth = flat_cloth(0.52, -0.03, 0.35, true);  // all on the table: no part hangs over its edge
  const Detection& d = render_and_detect(&cloth);
  ASSERT_TRUE(d.cloth_found);
  for (int k = 0; k < kPickCount; ++k) {
    const TablePoint& p = d.picks[static_cast<std::size_t>(k)];
    ASSERT_TRUE(p.on_table) << k;
    double nearest_particle = 1e9, surface = 1e9;
    for (const Eigen::Vector3d& x : cloth.positions()) nearest_particle = std::min(nearest_particle, (x - p.position_m).norm());
    const auto x = cloth.positions();
    for (const auto& t : cloth.triangles()) surface = std::min(surface, distance_to_triangle(p.position_m, x[t[0]], x[t[1]], x[t[2]]));
    EXPECT_LT(nearest_particle, 0.01) << "pick " << k;
    EXPECT_LT(surface, 0.005) << "pick " << k;  // a pixel is about 1.5 mm on the table here
  }
}

TEST_F(GraspDetectorTest, RedSharesOfAFoldedClothMatchTheRenderersLabels) {
  // Half the cloth folded over: both colours show.
  for (const std::uint64_t seed : {5u, 6u}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    sim::Cloth cloth = flat_cloth(0.45, 0.0, 0.0, true);
    cloth.crumple(seed, 1);
    const Detection& d = render_and_detect(&cloth);
    ASSERT_TRUE(d.cloth_found);
    expect_red_shares_match_the_truth(d);
  }
}

TEST_F(GraspDetectorTest, DropPointsProjectIntoTheImageInTheirNumberedOrder) {
  const Detection& d = render_and_detect(nullptr);
  for (int r = 0; r < kDropRows; ++r) {
    for (int c = 0; c < kDropColumns; ++c) {
      const TablePoint& p = d.drops[static_cast<std::size_t>(r * kDropColumns + c)];
      EXPECT_GT(p.u_px, 0);
      EXPECT_LT(p.u_px, scene_->camera().width_px);
      EXPECT_GT(p.v_px, 0);
      EXPECT_LT(p.v_px, scene_->camera().height_px);
      EXPECT_NEAR(p.position_m.z(), detector_.settings().table_z_m, 1e-12);
      const auto back = pixel_to_plane(scene_->camera(), p.u_px, p.v_px, detector_.settings().table_z_m);
      ASSERT_TRUE(back);
      EXPECT_LT((*back - p.position_m).norm(), 1e-9);
      if (c > 0) {
        EXPECT_GT(p.u_px, d.drops[static_cast<std::size_t>(r * kDropColumns + c - 1)].u_px);  // left to right
      }
      if (r > 0) {
        EXPECT_LT(p.v_px, d.drops[static_cast<std::size_t>(c)].v_px);  // the far row is higher in the image
      }
    }
  }
}

TEST_F(GraspDetectorTest, DetectAllocatesNothingAfterTheFirstImage) {
  sim::Cloth cloth = flat_cloth(0.45, 0.0, 0.3, true);
  render_and_detect(&cloth);
  const void* labels = detector_.labels().data;
  const long before = g_allocations.load();
  detector_.detect(rgb_, ChannelOrder::kRgb, scene_->camera());
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_EQ(detector_.labels().data, labels);
}

TEST_F(GraspDetectorTest, ReadsBgrImagesAsWellAsRgb) {
  const sim::Cloth cloth = flat_cloth(0.45, 0.0, 0.3, false);
  const Detection rgb_detection = render_and_detect(&cloth);
  cv::Mat bgr;
  cv::cvtColor(rgb_, bgr, cv::COLOR_RGB2BGR);
  const Detection& d = detector_.detect(bgr, ChannelOrder::kBgr, scene_->camera());
  EXPECT_EQ(d.extent.green_px, rgb_detection.extent.green_px);
  EXPECT_EQ(d.extent.red_px, rgb_detection.extent.red_px);
  for (int k = 0; k < kPickCount; ++k) EXPECT_EQ(d.picks[static_cast<std::size_t>(k)].u_px, rgb_detection.picks[static_cast<std::size_t>(k)].u_px);
}

TEST_F(GraspDetectorTest, RefusesImagesThatDoNotMatchTheCamera) {
  const cv::Mat small(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(detector_.detect(small, ChannelOrder::kRgb, scene_->camera()), std::invalid_argument);
  const cv::Mat grey(480, 640, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(detector_.detect(grey, ChannelOrder::kRgb, scene_->camera()), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Synthetic label images: the geometry of the square and the scans on shapes drawn by hand.

/// A 200x200 rgb image with `shape` painted in the cloth's front colour.
cv::Mat painted(const std::function<void(cv::Mat&)>& shape) {
  cv::Mat image(200, 200, CV_8UC3, cv::Scalar(115, 133, 148));
  shape(image);
  return image;
}
CameraModel synthetic_camera() {
  CameraModel camera;
  set_intrinsics(camera, 200, 200, {200, 0, 99.5, 0, 200, 99.5, 0, 0, 1});
  // 1 m above the table, looking straight down, image x along world -y, image y along world -x.
  camera.world_from_optical.linear() << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  camera.world_from_optical.translation() << 0.4, 0, 1.8;
  return camera;
}
const cv::Scalar kRed(220, 35, 35);

TEST(GraspDetectorShapeTest, NumbersPicksClockwiseFromTheTopLeft) {
  // A rectangle 100 wide, 60 tall: the square (side 100) is taller than the cloth.
  const cv::Mat image = painted([](cv::Mat& m) { cv::rectangle(m, cv::Rect(50, 70, 100, 60), kRed, cv::FILLED); });
  GraspDetector detector;
  const Detection& d = detector.detect(image, ChannelOrder::kRgb, synthetic_camera());
  ASSERT_TRUE(d.cloth_found);
  EXPECT_DOUBLE_EQ(d.square.side_px, 100);
  EXPECT_DOUBLE_EQ(d.square.u_px, 49.5);
  EXPECT_DOUBLE_EQ(d.square.v_px, 49.5);
  auto pick = [&](int k) { return Eigen::Vector2d(d.picks[static_cast<std::size_t>(k)].u_px, d.picks[static_cast<std::size_t>(k)].v_px); };
  // Top side: 3 points at quarters, left to right, hitting the rectangle's top row.
  EXPECT_EQ(pick(0), Eigen::Vector2d(75, 70));  // 49.5 + 25 = 74.5 rounds to 75 (away from zero)
  EXPECT_EQ(pick(1), Eigen::Vector2d(100, 70));
  EXPECT_EQ(pick(2), Eigen::Vector2d(125, 70));
  // Right side: 2 points at thirds, top to bottom; the upper one (v = 82.8) meets the cloth.
  EXPECT_EQ(pick(3), Eigen::Vector2d(149, 83));
  EXPECT_EQ(pick(4), Eigen::Vector2d(149, 116));
  // Bottom side: right to left.
  EXPECT_EQ(pick(5), Eigen::Vector2d(125, 129));
  EXPECT_EQ(pick(6), Eigen::Vector2d(100, 129));
  EXPECT_EQ(pick(7), Eigen::Vector2d(75, 129));
  // Left side: bottom to top.
  EXPECT_EQ(pick(8), Eigen::Vector2d(50, 116));
  EXPECT_EQ(pick(9), Eigen::Vector2d(50, 83));
  for (int k = 0; k < kPickCount; ++k) EXPECT_EQ(d.pick_shift_px[static_cast<std::size_t>(k)], 0) << k;
  EXPECT_DOUBLE_EQ(d.red_share_of_cloth(), 1.0);
  EXPECT_DOUBLE_EQ(d.red_share_of_image(), 6000.0 / 40000.0);
}

TEST(GraspDetectorShapeTest, AScanLineThatMissesTheClothIsMovedSidewaysOntoIt) {
  // A thin vertical bar with a blob at its foot: the square is 100 wide, so the top side's
  // outer division points (u = 75, 125) pass beside the bar and meet only the blob.
  const cv::Mat image = painted([](cv::Mat& m) {
    cv::rectangle(m, cv::Rect(96, 50, 8, 100), kRed, cv::FILLED);
    cv::rectangle(m, cv::Rect(60, 140, 80, 10), kRed, cv::FILLED);
  });
  GraspDetector detector;
  const Detection& d = detector.detect(image, ChannelOrder::kRgb, synthetic_camera());
  ASSERT_TRUE(d.cloth_found);
  // Top 0 (u 75) and 2 (u 125) scan down to the blob's top row; 1 (u 100) meets the bar's top.
  EXPECT_EQ(d.picks[0].v_px, 140);
  EXPECT_EQ(d.picks[1].v_px, 50);
  EXPECT_EQ(d.picks[2].v_px, 140);
  // The left side's lines (v = 116.8, 83.5) cross the square at rows where only the bar is:
  // they meet the bar's left column as drawn; none needs a shift.
  EXPECT_EQ(d.picks[8].u_px, 96);
  EXPECT_EQ(d.picks[9].u_px, 96);

  for (int k = 0; k < kPickCount; ++k) EXPECT_EQ(d.pick_shift_px[static_cast<std::size_t>(k)], 0) << k;

  // Now a diagonal pair of blobs: a scan through the empty middle must be moved.
  const cv::Mat pair = painted([](cv::Mat& m) {
    cv::rectangle(m, cv::Rect(40, 40, 30, 30), kRed, cv::FILLED);
    cv::rectangle(m, cv::Rect(130, 130, 30, 30), kRed, cv::FILLED);
  });
  const Detection& p = detector.detect(pair, ChannelOrder::kRgb, synthetic_camera());
  ASSERT_TRUE(p.cloth_found);
  // Square 39.5..159.5; the top side's points are at u = 69.5, 99.5, 129.5 (columns 70, 100, 130).
  // Column 70 passes just beside the first blob (columns 40..69): moved 1 px, away from the middle.
  EXPECT_EQ(p.pick_shift_px[0], 1);
  EXPECT_EQ(p.picks[0].u_px, 69);
  EXPECT_EQ(p.picks[0].v_px, 40);
  // Column 100 misses both: moved towards the middle first (+), 30 px to the second blob's edge.
  EXPECT_EQ(p.pick_shift_px[1], 30);
  EXPECT_EQ(p.picks[1].u_px, 130);
  EXPECT_EQ(p.picks[1].v_px, 130);
  EXPECT_EQ(p.pick_shift_px[2], 0);
  const cv::Mat& labels = detector.labels();
  for (int k = 0; k < kPickCount; ++k) {
    const auto& pk = p.picks[static_cast<std::size_t>(k)];
    EXPECT_NE(labels.at<std::uint8_t>(static_cast<int>(pk.v_px), static_cast<int>(pk.u_px)), kOtherPixel) << k;
  }
}

TEST(GraspDetectorShapeTest, SpecksDoNotWidenTheSquare) {
  const cv::Mat image = painted([](cv::Mat& m) {
    cv::rectangle(m, cv::Rect(60, 60, 80, 80), kRed, cv::FILLED);
    m.at<cv::Vec3b>(5, 5) = cv::Vec3b(220, 35, 35);
    m.at<cv::Vec3b>(190, 180) = cv::Vec3b(40, 180, 50);
  });
  GraspDetector detector;
  const Detection& d = detector.detect(image, ChannelOrder::kRgb, synthetic_camera());
  ASSERT_TRUE(d.cloth_found);
  EXPECT_DOUBLE_EQ(d.square.u_px, 59.5);
  EXPECT_DOUBLE_EQ(d.square.v_px, 59.5);
  EXPECT_DOUBLE_EQ(d.square.side_px, 80);
  EXPECT_EQ(d.extent.green_px, 1u);  // counted in the ratios all the same
}

TEST(GraspDetectorShapeTest, TooFewClothPixelsAreNoCloth) {
  const cv::Mat image = painted([](cv::Mat& m) { cv::rectangle(m, cv::Rect(60, 60, 10, 10), kRed, cv::FILLED); });
  DetectorSettings settings;
  settings.min_cloth_pixels = 101;
  GraspDetector detector(settings);
  EXPECT_FALSE(detector.detect(image, ChannelOrder::kRgb, synthetic_camera()).cloth_found);
  settings.min_cloth_pixels = 100;
  GraspDetector lenient(settings);
  EXPECT_TRUE(lenient.detect(image, ChannelOrder::kRgb, synthetic_camera()).cloth_found);
}

TEST(GraspDetectorShapeTest, BadSettingsAreRefusedWithTheFieldAndItsRange) {
  DetectorSettings settings;
  settings.colors.red_hue_half_width_deg = 70;
  EXPECT_NE(check_settings(settings).find("red_hue_half_width_deg"), std::string::npos);
  EXPECT_THROW(GraspDetector{settings}, std::invalid_argument);
  settings = {};
  settings.colors.green_hue_min_deg = 170;
  settings.colors.green_hue_max_deg = 100;
  EXPECT_NE(check_settings(settings).find("green hue"), std::string::npos);
  EXPECT_EQ(check_settings(DetectorSettings{}), "");
}

}  // namespace
}  // namespace nuno::perception
