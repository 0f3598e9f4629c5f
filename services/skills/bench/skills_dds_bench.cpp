// nuno_skills_bench --dds: skill request -> result wall time over DDS, with nuno-hal (sim,
// fast clock) and nuno-skills as child processes on a private domain.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/skills/skill_client.hpp"

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::clamp(p * (v.size() - 1), 0.0, double(v.size() - 1)))];
}

}  // namespace

int run_dds_bench(int requests, double settle_s, bool keep_logs) {
  using namespace nuno;
  namespace SR = nuno_msgs::msg::SkillRequest_Constants;
  const std::uint32_t domain = testing::test_domain(16);
  std::map<std::string, std::string> env{{"ROS_DOMAIN_ID", std::to_string(domain)}};
  if (keep_logs) env["NUNO_LOG_LEVEL"] = "debug";
  const auto hal_config = testing::write_temp_file(
      "bench-hal.conf",
      "[hal]\nrobot = nextage\ndriver = sim\njoint_states_rate_hz = 200\ncamera_rate_hz = 0\n[sim]\nclock = fast\n");
  const auto skills_config =
      testing::write_temp_file("bench-skills.conf", "[skills]\nsettle_s = " + std::to_string(settle_s) + "\n");
  testing::ChildProcess hal(NUNO_BIN_DIR "/nuno-hal", {"--config", hal_config.string()}, env);
  testing::ChildProcess skills(NUNO_BIN_DIR "/nuno-skills", {"--config", skills_config.string()}, env);
  common::DdsNode node("skills-bench", domain);
  skills::SkillClient client(node, "nextage");
  // Pick-places inside the reach (docs/skills.md), left and right, each returning home.
  const double pairs[][4] = {{0.40, 0.15, 0.45, 0.05}, {0.38, -0.18, 0.44, -0.08}, {0.35, 0.05, 0.42, 0.20},
                             {0.44, -0.05, 0.36, -0.22}};
  std::vector<double> wall, planning, execution;
  int failed = 0;
  for (int i = 0; i < requests + 1; ++i) {
    const auto& p = pairs[i % 4];
    nuno_msgs::msg::SkillRequest request;
    request.skill(SR::PICK_PLACE);
    request.pick().x(p[0]);
    request.pick().y(p[1]);
    request.pick().z(0.80);
    request.drop().x(p[2]);
    request.drop().y(p[3]);
    request.drop().z(0.80);
    const auto call = client.call(request, std::chrono::seconds(60));
    if (!call.answered || !call.result.success()) {
      std::fprintf(stderr, "request %d: %s\n", i, call.answered ? call.result.reason().c_str() : call.error.c_str());
      ++failed;
      continue;
    }
    if (i == 0) continue;  // the first one waits for discovery and warms up
    wall.push_back(call.wall_s * 1e3);
    planning.push_back(call.result.planning_s() * 1e3);
    execution.push_back(call.result.execution_s());
  }
  std::printf("skill request -> result over DDS, nuno-hal sim fast clock (camera off), settle_s = %.2f, %zu "
              "pick-places (+1 warm-up), %d failed\n", settle_s, wall.size(), failed);
  std::printf("  wall   p50 %.1f ms  p95 %.1f ms  min %.1f ms  max %.1f ms\n", percentile(wall, 0.5),
              percentile(wall, 0.95), percentile(wall, 0), percentile(wall, 1));
  std::printf("  planning (in nuno-skills) p50 %.1f ms  max %.1f ms\n", percentile(planning, 0.5), percentile(planning, 1));
  std::printf("  execution (robot time, motion + settle) p50 %.2f s  → real-time factor of the whole skill %.1fx\n",
              percentile(execution, 0.5), percentile(execution, 0.5) / (percentile(wall, 0.5) / 1e3));
  if (keep_logs) std::fprintf(stderr, "--- nuno-skills:\n%s\n", skills.stderr_text().c_str());
  skills.stop();
  hal.stop();
  return failed == 0 ? 0 : 1;
}
