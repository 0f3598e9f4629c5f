// nuno-perception and nuno-hal (simulation) as real processes on a private DDS domain: the
// GraspCandidates they publish, matched to the images they came from; malformed images;
// configs. Whether the simulated image shows a cloth is detected, not assumed: without
// one, the candidates must say so; with one, there must be 10 picks, and where the
// simulation publishes its ground truth (sim/cloth_state) the red shares must agree.

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "child_process.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"

namespace nuno {
namespace {

using namespace std::chrono_literals;
namespace topics = common::topics;
using Candidates = nuno_msgs::msg::GraspCandidates;

constexpr const char* kHalBinary = NUNO_BIN_DIR "/nuno-hal";
constexpr const char* kPerceptionBinary = NUNO_BIN_DIR "/nuno-perception";
constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout = 10s) {
  for (auto deadline = std::chrono::steady_clock::now() + timeout; !condition();) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

double seconds(const builtin_interfaces::msg::Time& t) { return common::to_seconds(t); }

/// The last few samples of a topic, straight from DDS.
template <typename Msg, typename MsgPubSubType>
class Recent {
 public:
  Recent(common::DdsNode& node, const std::string& topic, const std::string& qos_profile, std::size_t keep)
      : keep_(keep), reader_(node, topic, qos_profile, [this](const Msg& msg) {
          std::lock_guard lock(mutex_);
          samples_.push_back(msg);
          if (samples_.size() > keep_) samples_.pop_front();
          ++count_;
        }) {}
  std::deque<Msg> samples() const {
    std::lock_guard lock(mutex_);
    return samples_;
  }
  std::optional<Msg> latest() const {
    std::lock_guard lock(mutex_);
    if (samples_.empty()) return std::nullopt;
    return samples_.back();
  }
  std::uint64_t count() const {
    std::lock_guard lock(mutex_);
    return count_;
  }

 private:
  std::size_t keep_;
  mutable std::mutex mutex_;
  std::deque<Msg> samples_;
  std::uint64_t count_ = 0;
  common::Reader<Msg, MsgPubSubType> reader_;  // last: its callback uses the members above
};

class PerceptionServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = testing::test_domain(5);
    const std::map<std::string, std::string> env = {{"ROS_DOMAIN_ID", std::to_string(domain_)}};
    const auto hal_config = testing::write_temp_file(
        "perception-hal.conf", "[hal]\ndriver = sim\ncamera_rate_hz = 10\nrealtime_priority = 0\n[sim]\nclock = fast\n");
    const auto perception_config = testing::write_temp_file("perception.conf", "[perception]\nrobot = nextage\n");
    hal_ = new testing::ChildProcess(kHalBinary, {"--config", hal_config.string()}, env);
    perception_ = new testing::ChildProcess(kPerceptionBinary, {"--config", perception_config.string()}, env);
    node_ = new common::DdsNode("perception-test", domain_);
    images_ = new Recent<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>(
        *node_, topics::image_raw("nextage", "head_camera"), topics::kSensorData, 50);
    candidates_ = new Recent<Candidates, nuno_msgs::msg::GraspCandidatesPubSubType>(
        *node_, topics::grasp_candidates("nextage"), topics::kLatest, 50);
    cloth_states_ = new Recent<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>(
        *node_, topics::sim_cloth_state("nextage"), topics::kLatest, 5);
  }
  static void TearDownTestSuite() {
    delete cloth_states_;
    delete candidates_;
    delete images_;
    delete node_;
    const int code = perception_->stop();
    EXPECT_EQ(code, 0) << "nuno-perception did not shut down cleanly on SIGTERM:\n" << perception_->stderr_text();
    delete perception_;
    hal_->stop();
    delete hal_;
  }

  /// The newest candidates whose stamp is the stamp of an image this test also received.
  static std::optional<Candidates> candidates_with_their_image(std::chrono::milliseconds timeout = 30s) {
    std::optional<Candidates> found;
    eventually(
        [&] {
          const auto images = images_->samples();
          const auto candidates = candidates_->samples();
          for (auto c = candidates.rbegin(); c != candidates.rend(); ++c) {
            for (const auto& image : images) {
              if (image.header().stamp() == c->header().stamp()) {
                found = *c;
                return true;
              }
            }
          }
          return false;
        },
        timeout);
    return found;
  }

  static inline std::uint32_t domain_ = 0;
  static inline testing::ChildProcess* hal_ = nullptr;
  static inline testing::ChildProcess* perception_ = nullptr;
  static inline common::DdsNode* node_ = nullptr;
  static inline Recent<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>* images_ = nullptr;
  static inline Recent<Candidates, nuno_msgs::msg::GraspCandidatesPubSubType>* candidates_ = nullptr;
  static inline Recent<nuno_msgs::msg::ClothState, nuno_msgs::msg::ClothStatePubSubType>* cloth_states_ = nullptr;
};

TEST_F(PerceptionServiceTest, PublishesCandidatesStampedWithTheirSourceImage) {
  const auto c = candidates_with_their_image();
  ASSERT_TRUE(c) << "no GraspCandidates matching an image's stamp; received " << candidates_->count() << " candidates, "
                 << images_->count() << " images\nnuno-perception:\n" << perception_->stderr_text()
                 << "\nnuno-hal:\n" << hal_->stderr_text();
  EXPECT_EQ(c->header().frame_id(), "world");
  ASSERT_EQ(c->drops().size(), 6u);
  // deploy defaults: rows x 0.35 (near), 0.45 (far); columns y 0.20, 0, -0.20 (left to right in the image).
  const double xs[] = {0.35, 0.45}, ys[] = {0.20, 0.0, -0.20};
  for (int r = 0; r < 2; ++r) {
    for (int col = 0; col < 3; ++col) {
      const auto& d = c->drops()[static_cast<std::size_t>(r * 3 + col)];
      EXPECT_NEAR(d.position().x(), xs[r], 1e-9);
      EXPECT_NEAR(d.position().y(), ys[col], 1e-9);
      EXPECT_NEAR(d.position().z(), 0.80, 1e-9);
      EXPECT_GT(d.u_px(), 0);
      EXPECT_LT(d.u_px(), 640);
      EXPECT_GT(d.v_px(), 0);
      EXPECT_LT(d.v_px(), 480);
    }
  }
  if (!c->cloth_found()) {
    EXPECT_TRUE(c->picks().empty());
    EXPECT_EQ(c->red_share_of_cloth(), 0.0f);
    EXPECT_LT(c->cloth_pixels(), 300u);
    return;
  }
  ASSERT_EQ(c->picks().size(), 10u);
  EXPECT_GE(c->cloth_pixels(), 300u);
  EXPECT_GT(c->square_side_px(), 0.0f);
  for (const auto& p : c->picks()) {
    EXPECT_GE(p.u_px(), c->square_u_px() - 0.5f);
    EXPECT_LE(p.u_px(), c->square_u_px() + c->square_side_px() + 0.5f);
    EXPECT_GE(p.v_px(), c->square_v_px() - 0.5f);
    EXPECT_LE(p.v_px(), c->square_v_px() + c->square_side_px() + 0.5f);
    EXPECT_NEAR(p.position().z(), 0.80, 1e-6);
    EXPECT_GT(p.position().x(), 0.1);  // on the table in front of the robot
    EXPECT_LT(p.position().x(), 1.1);
  }
}

TEST_F(PerceptionServiceTest, PublishesAtMostOneCandidatesPerImage) {
  ASSERT_TRUE(candidates_with_their_image());
  const auto images_before = images_->count(), candidates_before = candidates_->count();
  std::this_thread::sleep_for(2s);
  const auto images = images_->count() - images_before, candidates = candidates_->count() - candidates_before;
  ASSERT_GT(images, 5u);
  // Some, and never more than one per image (a loaded machine may starve the worker now and
  // then; it then skips to the newest). How fast it keeps up is nuno_perception_bench's job.
  EXPECT_GT(candidates, 0u);
  EXPECT_LE(candidates, images + 2);
}

TEST_F(PerceptionServiceTest, AgreesWithTheSimulationsGroundTruthWhenThereIsACloth) {
  ASSERT_TRUE(eventually([] { return cloth_states_->count() > 0; }, 10s))
      << "nuno-hal publishes no " << topics::sim_cloth_state("nextage");
  // Lay the cloth out red-up and then green-up; each time the shares must follow.
  common::Writer<nuno_msgs::msg::SimControl, nuno_msgs::msg::SimControlPubSubType> control(
      *node_, topics::sim_control("nextage"), topics::kCommand);
  ASSERT_TRUE(eventually([&] { return control.matched_readers() > 0; }));
  for (const std::string scene : {"flat-red", "flat-green"}) {
    SCOPED_TRACE(scene);
    nuno_msgs::msg::SimControl reset;
    reset.command(nuno_msgs::msg::SimControl_Constants::RESET_SCENE);
    reset.scene(scene);
    ASSERT_TRUE(control.write(reset));
    const bool red = scene == "flat-red";
    // First the ground truth shows the new scene at rest, then an image from after it.
    std::optional<nuno_msgs::msg::ClothState> truth;
    ASSERT_TRUE(eventually(
        [&] {
          truth = cloth_states_->latest();
          return truth && truth->settled() && (red ? truth->red_share_of_cloth() > 0.9f : truth->red_share_of_cloth() < 0.1f);
        },
        60s))
        << "the simulation did not lay out " << scene;
    const double truth_s = seconds(truth->header().stamp());
    std::optional<Candidates> c;
    ASSERT_TRUE(eventually(
        [&] {
          c = candidates_with_their_image(1s);
          return c && seconds(c->header().stamp()) >= truth_s;
        },
        30s))
        << "no candidates of an image after the reset";
    truth = cloth_states_->latest();
    ASSERT_TRUE(truth->settled());
    ASSERT_TRUE(c->cloth_found());
    EXPECT_EQ(c->picks().size(), 10u);
    EXPECT_NEAR(c->red_share_of_cloth(), truth->red_share_of_cloth(), 0.03);
    EXPECT_NEAR(c->red_share_of_image(), truth->red_share_of_image(), 0.03 * truth->red_share_of_image() + 1e-3);
  }
}

TEST_F(PerceptionServiceTest, SkipsMalformedImagesLogsThemAndGoesOn) {
  ASSERT_TRUE(candidates_with_their_image());
  common::Writer<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType> writer(
      *node_, topics::image_raw("nextage", "head_camera"), topics::kSensorData);
  ASSERT_TRUE(eventually([&] { return writer.matched_readers() >= 2; }));  // perception's and ours
  sensor_msgs::msg::Image bad;
  constexpr std::int32_t kBadStamp_s = 2000000000;  // far beyond any simulation time of this test
  bad.header().stamp().sec(kBadStamp_s);
  bad.width(4);
  bad.height(4);
  bad.encoding("mono8");
  bad.step(4);
  bad.data(std::vector<std::uint8_t>(16, 0));
  sensor_msgs::msg::Image short_data = bad;
  short_data.encoding("rgb8");
  short_data.step(12);
  sensor_msgs::msg::Image wrong_size;
  wrong_size.header().stamp().sec(kBadStamp_s);
  wrong_size.width(320);
  wrong_size.height(240);
  wrong_size.encoding("rgb8");
  wrong_size.step(960);
  wrong_size.data(std::vector<std::uint8_t>(960 * 240, 0));
  for (int i = 0; i < 5; ++i) {
    writer.write(bad);
    writer.write(short_data);
    writer.write(wrong_size);
    std::this_thread::sleep_for(20ms);
  }
  const std::string refused = "refused a message on rt/nextage/head_camera/image_raw";
  EXPECT_TRUE(eventually([&] { return perception_->stderr_text().find(refused) != std::string::npos; }, 10s))
      << perception_->stderr_text();
  // 15 refused within a second: logged once, the rest counted for the next line (10 s later).
  const std::string log = perception_->stderr_text();
  std::size_t lines = 0;
  for (auto at = log.find(refused); at != std::string::npos; at = log.find(refused, at + 1)) ++lines;
  EXPECT_LE(lines, 2u) << log;
  EXPECT_TRUE(perception_->running());
  // And it goes on with the good ones.
  const auto before = candidates_->count();
  EXPECT_TRUE(eventually([&] { return candidates_->count() > before + 3; }));
  for (const auto& c : candidates_->samples()) EXPECT_NE(c.header().stamp().sec(), kBadStamp_s) << "a bad image was processed";
}

TEST_F(PerceptionServiceTest, CliShowSavesTheImageWithTheCandidatesAndPrintsThem) {
  ASSERT_TRUE(candidates_with_their_image());
  const std::map<std::string, std::string> env = {{"ROS_DOMAIN_ID", std::to_string(domain_)}};
  const auto out = std::filesystem::temp_directory_path() / ("nuno-perception-show-" + std::to_string(::getpid()) + ".png");
  const auto shown = testing::run(kNuno, {"perception", "show", "--out", out.string(), "--wait", "20"}, env);
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_NE(shown.out.find("drop     5"), std::string::npos) << shown.out;
  EXPECT_NE(shown.out.find("saved " + out.string()), std::string::npos) << shown.out;
  const cv::Mat image = cv::imread(out.string());
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 480);
  std::filesystem::remove(out);

  const auto json = testing::run(kNuno, {"perception", "show", "--json", "--wait", "20"}, env);
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_EQ(json.out.front(), '{');
  EXPECT_NE(json.out.find("\"drops\": [{\"u_px\""), std::string::npos) << json.out;
}

TEST(PerceptionConfigTest, CheckConfigPrintsTheEffectiveSettings) {
  const auto config = testing::write_temp_file("perception-ok.conf", "[perception]\ndrop_row_x_m = 0.33, 0.47\n");
  const auto result = testing::run(kPerceptionBinary, {"--config", config.string(), "--check-config"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("drop_row_x_m=0.33,0.47"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("min_saturation=0.45"), std::string::npos) << result.err;
}

TEST(PerceptionConfigTest, BadKeysAndValuesAreRefusedWithTheirLine) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"[perception]\nmin_saturaton = 0.5\n", ":2: [perception] key 'min_saturaton': unknown key"},
      {"[perception]\nrobot = nextage\ndrop_row_x_m = 0.35\n", ":3: [perception] key 'drop_row_x_m'"},
      {"[perception]\ndrop_column_y_m = 0.2, x, 0\n", "must be 3 numbers"},
      {"[perception]\nred_hue_half_width_deg = 80\n", "red_hue_half_width_deg"},
      {"[perception]\ngreen_hue_min_deg = 150\ngreen_hue_max_deg = 100\n", "green hue range"},
      {"[perceptoin]\n", "unknown section [perceptoin]"},
  };
  for (const Case& c : cases) {
    const auto config = testing::write_temp_file("perception-bad.conf", c.text);
    const auto result = testing::run(kPerceptionBinary, {"--config", config.string(), "--check-config"});
    EXPECT_EQ(result.exit_code, 1) << c.text;
    EXPECT_NE(result.err.find(c.expected), std::string::npos) << c.text << "\n" << result.err;
  }
}

}  // namespace
}  // namespace nuno
