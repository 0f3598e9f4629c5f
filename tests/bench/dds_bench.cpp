// nuno_dds_bench: how nuno-hal's topics perform, beside raw Fast DDS in the same run.
//   (b) joint_states period jitter at 200 Hz and 1 kHz (realtime clock)
//   (c) trajectory published -> first joint_states showing motion, beside a raw ping-pong
//       of the same message sizes (JointTrajectory out, JointState back)
//   (d) 640x480 rgb8 images at 30 Hz: delivered rate and latency, beside a raw image ping-pong
// Prints a Markdown section for docs/benchmarks.md. Wall-clock figures: run on an idle machine.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "child_process.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using nuno::common::DdsNode;
using nuno::common::Reader;
using nuno::common::Writer;
using JointStateReader = Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using JointStateWriter = Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>;
using TrajectoryReader = Reader<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>;
using TrajectoryWriter = Writer<trajectory_msgs::msg::JointTrajectory, trajectory_msgs::msg::JointTrajectoryPubSubType>;
using ImageReader = Reader<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>;
using ImageWriter = Writer<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>;

double now_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::clamp(p / 100.0 * double(v.size() - 1), 0.0, double(v.size() - 1)));
  return v[i];
}

sensor_msgs::msg::JointState nextage_joint_state() {
  sensor_msgs::msg::JointState msg;
  for (const char* n : {"CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1", "RARM_JOINT0", "RARM_JOINT1", "RARM_JOINT2",
                        "RARM_JOINT3", "RARM_JOINT4", "RARM_JOINT5", "LARM_JOINT0", "LARM_JOINT1", "LARM_JOINT2",
                        "LARM_JOINT3", "LARM_JOINT4", "LARM_JOINT5"})
    msg.name().push_back(n);
  msg.position().assign(15, 0.1);
  msg.velocity().assign(15, 0.0);
  msg.effort().assign(15, 0.0);
  return msg;
}

trajectory_msgs::msg::JointTrajectory larm_trajectory(double target_rad, double duration_s) {
  trajectory_msgs::msg::JointTrajectory t;
  t.joint_names({"LARM_JOINT0"});
  trajectory_msgs::msg::JointTrajectoryPoint p;
  p.positions({target_rad});
  p.time_from_start(nuno::common::to_duration_msg(duration_s));
  t.points().push_back(p);
  return t;
}

// --- the echo side of the raw ping-pongs (a separate process) -------------------------
int run_echo(std::uint32_t domain) {
  DdsNode node("nuno-bench-echo", domain);
  JointStateWriter pong(node, "bench/pong", "command");
  ImageWriter image_pong(node, "bench/image_pong", "command");
  sensor_msgs::msg::JointState reply = nextage_joint_state();
  std::mutex mutex;
  TrajectoryReader ping(node, "bench/ping", "command", [&](const trajectory_msgs::msg::JointTrajectory& msg) {
    std::lock_guard lock(mutex);
    reply.header() = msg.header();
    pong.write(reply);
  });
  ImageReader image_ping(node, "bench/image_ping", "command", [&](const sensor_msgs::msg::Image& msg) {
    auto copy = msg;
    image_pong.write(copy);
  });
  std::this_thread::sleep_for(600s);  // killed by the benchmark when done
  return 0;
}

// --- raw ping-pong ----------------------------------------------------------------------
struct PingPong {
  std::vector<double> small_rtt_ms;
  std::vector<double> image_rtt_ms;
};

PingPong raw_ping_pong(std::uint32_t domain, int samples) {
  nuno::testing::ChildProcess echo("/proc/self/exe", {"--echo", std::to_string(domain)});
  DdsNode node("nuno-bench", domain);
  TrajectoryWriter ping(node, "bench/ping", "command");
  ImageWriter image_ping(node, "bench/image_ping", "command");
  std::atomic<int> got{0};
  JointStateReader pong(node, "bench/pong", "command", [&](const sensor_msgs::msg::JointState&) { got.fetch_add(1); });
  ImageReader image_pong(node, "bench/image_pong", "command", [&](const sensor_msgs::msg::Image&) { got.fetch_add(1); });
  while (ping.matched_readers() == 0 || pong.matched_writers() == 0 || image_ping.matched_readers() == 0 ||
         image_pong.matched_writers() == 0)
    std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(500ms);
  PingPong result;
  auto trajectory = larm_trajectory(0.3, 1.0);
  for (int i = 0; i < samples; ++i) {
    const int before = got.load();
    const auto t0 = Clock::now();
    trajectory.header().stamp(nuno::common::to_time_msg(now_s()));
    ping.write(trajectory);
    while (got.load() == before && Clock::now() - t0 < 1s) std::this_thread::yield();
    result.small_rtt_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    std::this_thread::sleep_for(5ms);
  }
  sensor_msgs::msg::Image image;
  image.width(640);
  image.height(480);
  image.step(640 * 3);
  image.encoding("rgb8");
  image.data().assign(640 * 480 * 3, 128);
  for (int i = 0; i < samples / 2; ++i) {
    const int before = got.load();
    const auto t0 = Clock::now();
    image_ping.write(image);
    while (got.load() == before && Clock::now() - t0 < 1s) std::this_thread::yield();
    result.image_rtt_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    std::this_thread::sleep_for(30ms);
  }
  return result;
}

// --- against nuno-hal ---------------------------------------------------------------
struct HalRun {
  std::vector<double> period_ms;
  double nominal_ms = 0;
  std::vector<double> motion_latency_ms;
  double image_rate_hz = 0;
  std::vector<double> image_latency_ms;
  std::size_t images = 0;
  std::string hal_loop_timing;  // nuno-hal's wake-up lateness summary
};

HalRun measure_hal(const std::string& hal_binary, std::uint32_t domain, double rate_hz, double seconds,
                   bool motion, bool images) {
  const auto config = nuno::testing::write_temp_file(
      "bench-hal.conf", "[hal]\ndriver = sim\njoint_states_rate_hz = " + std::to_string(rate_hz) +
                            "\ncamera_rate_hz = " + std::string(images ? "30" : "0") + "\n[sim]\nclock = realtime\n");
  nuno::testing::ChildProcess hal(hal_binary, {"--config", config.string()},
                                  {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"NUNO_LOG_LEVEL", "info"}});
  DdsNode node("nuno-bench", domain);
  HalRun run;
  run.nominal_ms = 1000.0 / rate_hz;
  std::mutex mutex;
  std::vector<double> arrivals_s;
  std::vector<double> offsets_s;  // receive wall time - stamp: clock offset + transport latency
  double motion_seen_s = 0;
  bool watching = false;
  JointStateReader joint_states(node, nuno::common::topics::joint_states("nextage"), "sensor_data",
                                [&](const sensor_msgs::msg::JointState& msg) {
                                  const double t = now_s();
                                  std::lock_guard lock(mutex);
                                  arrivals_s.push_back(t);
                                  offsets_s.push_back(t - nuno::common::to_seconds(msg.header().stamp()));
                                  if (watching && motion_seen_s == 0 && std::abs(msg.velocity()[9]) > 1e-6)
                                    motion_seen_s = t;
                                });
  std::vector<std::pair<double, double>> image_times;  // (receive wall, stamp)
  std::unique_ptr<ImageReader> image_reader;
  if (images)
    image_reader = std::make_unique<ImageReader>(
        node, nuno::common::topics::image_raw("nextage", "head_camera"), "sensor_data",
        [&](const sensor_msgs::msg::Image& msg) {
          const double t = now_s();
          std::lock_guard lock(mutex);
          image_times.emplace_back(t, nuno::common::to_seconds(msg.header().stamp()));
        });
  TrajectoryWriter trajectories(node, nuno::common::topics::joint_trajectory("nextage", "larm"), "command");
  while (joint_states.received() < 10) std::this_thread::sleep_for(10ms);
  {
    std::lock_guard lock(mutex);
    arrivals_s.clear();
    image_times.clear();
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  {
    std::lock_guard lock(mutex);
    for (std::size_t i = 1; i < arrivals_s.size(); ++i) run.period_ms.push_back(1000 * (arrivals_s[i] - arrivals_s[i - 1]));
    if (images && image_times.size() > 1) {
      run.images = image_times.size();
      run.image_rate_hz = double(image_times.size() - 1) / (image_times.back().first - image_times.front().first);
      // The simulation's clock has its own epoch: its offset from the wall clock is the
      // smallest (receive - stamp) of the small joint_states samples.
      const double offset = *std::min_element(offsets_s.begin(), offsets_s.end());
      for (const auto& [received, stamp] : image_times) run.image_latency_ms.push_back(1000 * (received - stamp - offset));
    }
  }
  if (motion) {
    while (trajectories.matched_readers() == 0) std::this_thread::sleep_for(10ms);
    std::this_thread::sleep_for(300ms);
    for (int i = 0; i < 40; ++i) {
      {
        std::lock_guard lock(mutex);
        motion_seen_s = 0;
        watching = false;
      }
      std::this_thread::sleep_for(400ms);  // at rest again
      auto t = larm_trajectory(i % 2 ? 0.0 : 0.3, 0.3);
      t.header().stamp(nuno::common::to_time_msg(now_s()));
      const double sent = now_s();
      {
        std::lock_guard lock(mutex);
        watching = true;
      }
      trajectories.write(t);
      for (int k = 0; k < 1000; ++k) {
        {
          std::lock_guard lock(mutex);
          if (motion_seen_s != 0) {
            run.motion_latency_ms.push_back(1000 * (motion_seen_s - sent));
            break;
          }
        }
        std::this_thread::sleep_for(100us);
      }
    }
  }
  // nuno-hal's own view of its publishing loop, from the line it logs at shutdown.
  hal.stop();
  const std::string log = hal.stderr_text();
  if (const auto at = log.find("joint_states loop: "); at != std::string::npos)
    run.hal_loop_timing = log.substr(at, log.find('\n', at) - at);
  return run;
}

void print_stats(const char* what, const std::vector<double>& v) {
  std::printf("| %s | %zu | %.3f | %.3f | %.3f |\n", what, v.size(), percentile(v, 50), percentile(v, 99),
              v.empty() ? NAN : *std::max_element(v.begin(), v.end()));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nuno_dds_bench: nuno-hal topic performance beside raw Fast DDS in the same run"};
  std::uint32_t echo_domain = 0;
  std::uint32_t domain = 77;
  double seconds = 10;
  std::string hal = NUNO_BIN_DIR "/nuno-hal";
  app.add_option("--echo", echo_domain, "(internal) run the echo side of the ping-pong on this domain");
  app.add_option("--domain", domain, "DDS domain to use")->capture_default_str();
  app.add_option("--seconds", seconds, "seconds per jitter/image measurement")->capture_default_str();
  app.add_option("--hal", hal, "nuno-hal binary")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (app.count("--echo")) return run_echo(echo_domain);

  std::printf("Measuring (about %.0f s)...\n", 3 * seconds + 60);
  std::fflush(stdout);
  const auto raw = raw_ping_pong(domain, 200);
  const auto at200 = measure_hal(hal, domain, 200, seconds, false, true);
  const auto at1000 = measure_hal(hal, domain, 1000, seconds, true, false);

  auto jitter = [](const HalRun& r) {
    std::vector<double> d;
    for (double p : r.period_ms) d.push_back(std::abs(p - r.nominal_ms));
    return d;
  };
  std::printf("\n#### (b) joint_states period, realtime clock\n\n");
  std::printf("| rate | samples | period p50 ms | \\|period − nominal\\| p50 ms | p99 ms | p99 / period |\n|---|---|---|---|---|---|\n");
  for (const HalRun* r : {&at200, &at1000}) {
    const auto d = jitter(*r);
    std::printf("| %.0f Hz | %zu | %.3f | %.3f | %.3f | %.1f %% |\n", 1000 / r->nominal_ms, r->period_ms.size(),
                percentile(r->period_ms, 50), percentile(d, 50), percentile(d, 99), 100 * percentile(d, 99) / r->nominal_ms);
  }
  std::printf("\nAt the publisher (nuno-hal's own log):\n\n");
  for (const HalRun* r : {&at200, &at1000})
    std::printf("- %.0f Hz: %s\n", 1000 / r->nominal_ms, r->hal_loop_timing.c_str());
  std::printf("\n#### (c) trajectory published → first joint_states showing motion (joint_states at 1 kHz, physics 1 kHz)\n\n");
  std::printf("| what | samples | p50 ms | p99 ms | max ms |\n|---|---|---|---|---|\n");
  print_stats("nuno-hal: trajectory → joint_states with LARM_JOINT0 moving", at1000.motion_latency_ms);
  print_stats("raw Fast DDS ping-pong: JointTrajectory → JointState (round trip)", raw.small_rtt_ms);
  std::printf("\nratio p50: %.2f× raw\n", percentile(at1000.motion_latency_ms, 50) / percentile(raw.small_rtt_ms, 50));
  std::printf("\n#### (d) 640×480 rgb8 head-camera images at 30 Hz\n\n");
  std::printf("delivered: %zu images, %.2f Hz\n\n", at200.images, at200.image_rate_hz);
  std::printf("| what | samples | p50 ms | p99 ms | max ms |\n|---|---|---|---|---|\n");
  print_stats("nuno-hal: image stamp → received (capture, render, transport)", at200.image_latency_ms);
  print_stats("raw Fast DDS ping-pong: 921,600-byte Image round trip", raw.image_rtt_ms);
  return 0;
}
