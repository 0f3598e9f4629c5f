// What every service shares: the message checks common::Reader runs before any callback, the
// rate-limited count of refused messages, and the INI config parser's errors.

#include <atomic>
#include <chrono>
#include <fstream>
#include <functional>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <csignal>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "nuno/common/config.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/heartbeat.hpp"
#include "nuno/common/message_checks.hpp"
#include "nuno/common/rejections.hpp"
#include "nuno/common/service_main.hpp"
#include "nuno/common/service_notify.hpp"
#include "nuno/common/signals.hpp"

namespace nuno::common {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

sensor_msgs::msg::Image image(std::uint32_t width, std::uint32_t height, const std::string& encoding, std::uint32_t step,
                              std::size_t bytes) {
  sensor_msgs::msg::Image msg;
  msg.width(width);
  msg.height(height);
  msg.encoding(encoding);
  msg.step(step);
  msg.data(std::vector<std::uint8_t>(bytes, 0));
  return msg;
}

// A thread started before the ShutdownSignal (as OpenBLAS starts its pool while the library
// loads) does not block SIGTERM; sent while nobody waits, the signal lands there. It must
// count as a shutdown request, not kill the process (nuno-hal exited 143 under CI load).
TEST(ShutdownSignalTest, ASignalTakenByAThreadStartedBeforeItCountsAndDoesNotKill) {
  EXPECT_EXIT(
      {
        std::thread early([] { std::this_thread::sleep_for(std::chrono::seconds(5)); });
        early.detach();
        ShutdownSignal shutdown;
        kill(getpid(), SIGTERM);  // the main thread blocks it and is not waiting: the early thread takes it
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        const bool seen = shutdown.received() && shutdown.wait(std::chrono::milliseconds(2000)) && shutdown.count() == 1;
        _exit(seen ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(ShutdownSignalTest, ASignalToTheWaitingThreadIsCountedOnce) {
  ShutdownSignal shutdown;
  EXPECT_FALSE(shutdown.wait(std::chrono::milliseconds(120)));
  kill(getpid(), SIGINT);
  EXPECT_TRUE(shutdown.wait(std::chrono::milliseconds(2000)));
  EXPECT_EQ(shutdown.count(), 1);
  EXPECT_TRUE(shutdown.received());
}

TEST(MessageChecksTest, AnImageMustHoldExactlyStepTimesHeightBytes) {
  EXPECT_EQ(check_message(image(4, 2, "rgb8", 12, 24)), "");
  EXPECT_EQ(check_message(image(4, 2, "rgb8", 16, 32)), "") << "rows may be padded";
  EXPECT_NE(check_message(image(4, 2, "rgb8", 12, 23)).find("data holds 23 bytes, not step x height = 24"),
            std::string::npos);
  EXPECT_NE(check_message(image(4, 2, "rgb8", 8, 16)).find("step 8 is less than width x 3"), std::string::npos);
  EXPECT_NE(check_message(image(4, 2, "yuv422-ish", 12, 24)).find("encoding 'yuv422-ish'"), std::string::npos);
  EXPECT_NE(check_message(image(0, 2, "rgb8", 0, 0)).find("0 x 2 pixels"), std::string::npos);
  EXPECT_NE(check_message(image(100000, 1, "mono8", 100000, 100000)).find("each side 1 to"), std::string::npos);
  auto stamp = image(4, 2, "mono8", 4, 8);
  stamp.header().stamp().nanosec(1000000000u);
  EXPECT_NE(check_message(stamp).find("header.stamp.nanosec"), std::string::npos);
}

TEST(MessageChecksTest, JointStateArraysMatchTheNamesAndAreFinite) {
  sensor_msgs::msg::JointState msg;
  msg.name({"A", "B"});
  msg.position({0.1, 0.2});
  EXPECT_EQ(check_message(msg), "");
  msg.velocity({1.0});
  EXPECT_NE(check_message(msg).find("velocity has 1 values for 2 names"), std::string::npos);
  msg.velocity({});
  msg.position({0.1, kNaN});
  EXPECT_NE(check_message(msg).find("position holds a NaN or inf"), std::string::npos);
  msg.position({0.1, 0.2});
  msg.name({"A", "A"});
  EXPECT_NE(check_message(msg).find("names 'A' twice"), std::string::npos);
  msg.name(std::vector<std::string>(1000, "x"));
  EXPECT_NE(check_message(msg).find("1000 names (at most 64)"), std::string::npos);
}

TEST(MessageChecksTest, UnknownEnumValuesAndSequenceLengthsAreNamed) {
  nuno_msgs::msg::HalCommand command;
  command.command(7);
  EXPECT_NE(check_message(command).find("command is 7, not one of the known values (0, 1)"), std::string::npos);
  nuno_msgs::msg::TrajectoryStatus status;
  status.status(0);
  EXPECT_NE(check_message(status).find("status is 0"), std::string::npos);
  nuno_msgs::msg::ClothState cloth;
  cloth.particles_per_side(25);
  cloth.particle_count(25 * 25);
  cloth.positions_m(std::vector<float>(25 * 25 * 3 - 1, 0.f));
  EXPECT_NE(check_message(cloth).find("positions_m holds 1874 values"), std::string::npos);
  cloth.particle_count(600);
  EXPECT_NE(check_message(cloth).find("particle_count 600 is not particles_per_side^2 = 625"), std::string::npos);
  // A garment: no side, its own particle count, one distance per goal fold.
  cloth.particles_per_side(0);
  cloth.particle_count(301);
  cloth.positions_m(std::vector<float>(301 * 3, 0.f));
  cloth.fold_names({"left-side", "right-side", "bottom-half"});
  cloth.fold_distances_m({0.01f, 0.02f, 0.03f});
  EXPECT_EQ(check_message(cloth), "");
  cloth.fold_distances_m({0.01f});
  EXPECT_NE(check_message(cloth).find("fold_distances_m holds 1 values for 3 fold_names"), std::string::npos);
  nuno_msgs::msg::GraspCandidates candidates;
  candidates.cloth_found(true);
  candidates.picks(std::vector<nuno_msgs::msg::GraspPoint>(2));
  EXPECT_EQ(check_message(candidates), "");
  candidates.picks()[1].position().y(kNaN);
  EXPECT_NE(check_message(candidates).find("a point's position is not finite"), std::string::npos);
  sensor_msgs::msg::CameraInfo info;
  info.width(640);
  info.height(480);
  EXPECT_NE(check_message(info).find("focal lengths"), std::string::npos);
}

TEST(MessageChecksTest, ADiagnosticArrayNeedsKnownLevelsAndBoundedLists) {
  diagnostic_msgs::msg::DiagnosticArray msg;
  msg.status(std::vector<diagnostic_msgs::msg::DiagnosticStatus>(2));
  EXPECT_EQ(check_message(msg), "");
  msg.status()[1].level(7);
  EXPECT_EQ(check_message(msg).rfind("status[1].level is 7, not one of the known values", 0), 0u) << check_message(msg);
  msg.status()[1].level(diagnostic_msgs::msg::DiagnosticStatus_Constants::STALE);
  msg.status()[0].values(std::vector<diagnostic_msgs::msg::KeyValue>(MessageLimits::kMaxDiagnostics + 1));
  EXPECT_NE(check_message(msg).find("status[0].values holds 1025 entries"), std::string::npos) << check_message(msg);
}

TEST(MessageChecksTest, RequestsWithAnAnswerAreLeftToTheirService) {
  // nuno-skills answers a NaN point or an unknown arm with a SkillResult; the HAL answers a
  // trajectory with mismatched arrays on trajectory_status (hal::validate_trajectory).
  nuno_msgs::msg::SkillRequest request;
  request.arm(9);
  request.pick().x(kNaN);
  EXPECT_EQ(check_message(request), "");
  trajectory_msgs::msg::JointTrajectory trajectory;
  trajectory.joint_names({"LARM_JOINT0"});
  trajectory.points(std::vector<trajectory_msgs::msg::JointTrajectoryPoint>(1));
  EXPECT_EQ(check_message(trajectory), "");
}

TEST(RejectionsTest, CountsEveryOneAndSummarisesTheLast) {
  auto& rejections = Rejections::of_process();
  const auto before = rejections.total();
  for (int i = 0; i < 100; ++i) rejections.reject("rt/test/flood", "bad " + std::to_string(i));
  EXPECT_EQ(rejections.total(), before + 100);
  EXPECT_EQ(rejections.on("rt/test/flood"), 100u);
  EXPECT_NE(rejections.summary().find("the last on rt/test/flood: bad 99"), std::string::npos) << rejections.summary();
}

std::string config_error(const std::string& text) {
  try {
    auto file = ConfigFile::parse(text, "test.conf");
    auto& hal = file.section("hal");
    hal.take_int("rate_hz", 10, 1, 100);
    hal.take_bool("on", false);
    hal.take_double("gain", 0.25, 0, 1e6);
    hal.finish();
    file.check_sections({"hal"});
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, ErrorsNameTheFileTheLineAndTheKey) {
  EXPECT_EQ(config_error("# a comment\n[hal]\nrate_hz = 20\non = yes\n"), "");
  EXPECT_NE(config_error("[hal]\n\nrate_hz = 200\n").find("test.conf:3: [hal] key 'rate_hz': 200 is outside"),
            std::string::npos);
  EXPECT_NE(config_error("[hal]\nrate_hz = fast\n").find("test.conf:2: [hal] key 'rate_hz': 'fast' is not a whole number"),
            std::string::npos);
  // Numbers as a config line writes them, not as std::to_string's 0.250000.
  EXPECT_NE(config_error("[hal]\ngain = -1\n").find("'gain': -1 is outside [0, 1e+06] (fix: choose"), std::string::npos)
      << config_error("[hal]\ngain = -1\n");
  EXPECT_NE(config_error("[hal]\ngain = high\n").find("(fix: write e.g. gain = 0.25)"), std::string::npos);
  EXPECT_NE(config_error("[hal]\nrate = 2\n").find("test.conf:2: [hal] key 'rate': unknown key"), std::string::npos);
  EXPECT_NE(config_error("[hal]\non = maybe\n").find("'maybe' is not a boolean"), std::string::npos);
  EXPECT_NE(config_error("[hal]\nrate_hz = 2\nrate_hz = 3\n").find("test.conf:3: key 'rate_hz' is already set"),
            std::string::npos);
  EXPECT_NE(config_error("rate_hz = 2\n").find("before any [section]"), std::string::npos);
  EXPECT_NE(config_error("[hal\n").find("is not a section header"), std::string::npos);
  EXPECT_NE(config_error("[hal]\nrate_hz\n").find("is not 'key = value'"), std::string::npos);
  EXPECT_NE(config_error("[hall]\n").find("unknown section [hall]"), std::string::npos);
}

// A notify socket of the test's own, as nuno up's supervisor makes: $NOTIFY_SOCKET and
// $WATCHDOG_USEC (600 ms: pings every 200 ms) set while it lives.
class NotifySocket {
 public:
  NotifySocket() : path_("/tmp/nuno-notify-test-" + std::to_string(getpid())) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path_.c_str());
    unlink(path_.c_str());
    bound_ = fd_ >= 0 && bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
    timeval wait{0, 100000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
    setenv("WATCHDOG_USEC", "600000", 1);
    unsetenv("WATCHDOG_PID");
  }
  ~NotifySocket() {
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  bool bound() const { return bound_; }
  // What arrived within `span`: the number of WATCHDOG=1 pings, and every message, one a line.
  // `each_turn` runs between receives (at least every 100 ms).
  std::pair<int, std::string> listen(std::chrono::milliseconds span, const std::function<void()>& each_turn = {}) {
    std::pair<int, std::string> heard{0, ""};
    char buffer[512];
    for (auto end = std::chrono::steady_clock::now() + span; std::chrono::steady_clock::now() < end;) {
      if (each_turn) each_turn();
      const ssize_t n = recv(fd_, buffer, sizeof buffer - 1, 0);
      if (n <= 0) continue;
      const std::string message(buffer, static_cast<std::size_t>(n));
      heard.first += message == "WATCHDOG=1";
      heard.second += message + "\n";
    }
    return heard;
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

// ProgressWatchdog: WATCHDOG=1 while beats come, none once they stop.
TEST(ProgressWatchdogTest, PingsWhileProgressIsMadeAndStopsWhenItIsNot) {
  {
    NotifySocket notify;
    ASSERT_TRUE(notify.bound());
    ProgressWatchdog watchdog;
    const auto beat = [&] { watchdog.beat(); };
    EXPECT_GE(notify.listen(std::chrono::milliseconds(1500), beat).first, 3);
    notify.listen(std::chrono::milliseconds(1000));  // the last beat goes stale
    EXPECT_EQ(notify.listen(std::chrono::milliseconds(1000)).first, 0);
    EXPECT_GE(notify.listen(std::chrono::milliseconds(1000), beat).first, 1) << "pings again with progress";
  }
  {
    ProgressWatchdog without;  // no WatchdogSec=: nothing, and no thread
    without.beat();
  }
}

// A worker that beats is watched until its allowed quiet has passed; one that rests is not.
TEST(HeartbeatTest, IsOverdueOnlyAfterItsAllowedQuietAndNotWhileResting) {
  using namespace std::chrono_literals;
  Heartbeat worker("image worker");
  EXPECT_EQ(worker.overdue(), "") << "never beaten: not watched";
  worker.beat(10min);
  EXPECT_EQ(worker.overdue(), "");
  worker.beat(20ms);
  std::this_thread::sleep_for(60ms);
  const std::string overdue = worker.overdue();
  EXPECT_EQ(overdue.rfind("the image worker has not turned for ", 0), 0u) << overdue;
  EXPECT_NE(overdue.find("(allowed 0.0 s)"), std::string::npos) << overdue;
  worker.beat(10min);
  EXPECT_EQ(worker.overdue(), "") << "a beat ends it";
  worker.beat(20ms);
  worker.rest();
  std::this_thread::sleep_for(60ms);
  EXPECT_EQ(worker.overdue(), "") << "resting: not watched";
}

// run_service_main: READY=1, then WATCHDOG=1 while the service says it is healthy; none, and
// STATUS=unhealthy with the reason, while it says it is not; pings again once it recovers;
// SIGTERM stops it with exit 0.
TEST(ServiceMainTest, WithholdsTheWatchdogWhileTheServiceIsUnhealthy) {
  const std::string config = "/tmp/nuno-service-main-test-" + std::to_string(getpid()) + ".conf";
  std::ofstream(config) << "# nothing to configure\n";
  NotifySocket notify;
  ASSERT_TRUE(notify.bound());
  std::atomic<bool> healthy{true}, stopped{false};
  int exit_code = -1;
  std::thread service([&] {
    std::string arg0 = "test-service", arg1 = "--config";
    char* argv[] = {arg0.data(), arg1.data(), const_cast<char*>(config.c_str()), nullptr};
    exit_code = run_service_main(3, argv,
                                 {.log_component = "svc.test", .description = "a test service",
                                  .default_config = "unused.conf", .config_section = "test"},
                                 [&](ConfigFile&, const std::string&, bool, ShutdownSignal&) -> Serving {
                                   return {[&] { stopped = true; },
                                           [&] { return healthy ? std::string() : std::string("the test loop stopped"); }};
                                 });
  });
  const auto healthy_start = notify.listen(std::chrono::milliseconds(1500));
  EXPECT_NE(healthy_start.second.find("READY=1"), std::string::npos) << healthy_start.second;
  EXPECT_GE(healthy_start.first, 3) << healthy_start.second;
  healthy = false;
  const auto turning = notify.listen(std::chrono::milliseconds(700));  // a ping already on its way may still come
  const auto unhealthy = notify.listen(std::chrono::milliseconds(1500));
  EXPECT_NE((turning.second + unhealthy.second).find("STATUS=unhealthy: the test loop stopped"), std::string::npos)
      << turning.second << unhealthy.second;
  EXPECT_EQ(unhealthy.first, 0) << unhealthy.second;
  healthy = true;
  const auto recovered = notify.listen(std::chrono::milliseconds(1500));
  EXPECT_GE(recovered.first, 3) << recovered.second;
  EXPECT_NE(recovered.second.find("STATUS=serving"), std::string::npos) << recovered.second;
  kill(getpid(), SIGTERM);  // the service's thread blocks it; the test's takes it, for the service to see
  service.join();
  EXPECT_EQ(exit_code, 0);
  EXPECT_TRUE(stopped);
  unlink(config.c_str());
}

TEST(StaticPeersTest, ReadsRosStaticPeersAsAddressesAndRefusesANameThatDoesNotResolve) {
  setenv("ROS_STATIC_PEERS", "10.77.1.2; localhost ,,10.77.2.2;", 1);
  EXPECT_EQ(static_peers(), (std::vector<std::string>{"10.77.1.2", "127.0.0.1", "10.77.2.2"}));
  setenv("ROS_STATIC_PEERS", "10.77.1.2;no-such-host.invalid", 1);
  try {
    static_peers();
    ADD_FAILURE() << "no error for a peer that does not resolve";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("'no-such-host.invalid' is neither an IPv4 address nor a host name"),
              std::string::npos)
        << e.what();
  }
  unsetenv("ROS_STATIC_PEERS");
  EXPECT_TRUE(static_peers().empty());
}

}  // namespace
}  // namespace nuno::common
