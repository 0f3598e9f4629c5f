#pragma once
// The `nuno` command: each group of subcommands registers itself on the app.

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "nuno/common/signals.hpp"

namespace nuno::cli {

/// Options every subcommand shares, and where a subcommand leaves its exit code.
struct Context {
  std::uint32_t domain_id = 0;  // --domain, default $ROS_DOMAIN_ID or 0
  std::string robot = "nextage";  // --robot: topic namespace rt/<robot>/...
  int exit_code = 0;
  /// SIGINT/SIGTERM are blocked from the start of main(); long-running commands sleep in
  /// shutdown->wait(...) so that Ctrl-C ends them cleanly.
  common::ShutdownSignal* shutdown = nullptr;
};

/// nuno topic list|echo|hz|info
void add_topic_commands(CLI::App& app, Context& context);
/// nuno robot move|gripper|state|activate|deactivate
void add_robot_commands(CLI::App& app, Context& context);
/// nuno demo
void add_demo_command(CLI::App& app, Context& context);
/// nuno sim reset|state
void add_sim_commands(CLI::App& app, Context& context);
/// nuno skill pick-place|reset
void add_skill_commands(CLI::App& app, Context& context);
/// nuno perception show
void add_perception_commands(CLI::App& app, Context& context);
/// nuno teach (records demonstrations through the robot's topics; teach_command.cpp)
void add_teach_command(CLI::App& app, Context& context);
/// nuno dataset info|check|label (files only; dataset_command.cpp)
void add_dataset_commands(CLI::App& app, Context& context);
/// nuno experiment ... (execs nuno-experiment, which links torch; torch_commands.cpp)
void add_experiment_command(CLI::App& app, Context& context);
/// nuno train ..., nuno eval ..., nuno explain ... (exec nuno-learner, which links torch;
/// torch_commands.cpp)
void add_learner_commands(CLI::App& app, Context& context);

/// nuno up|down|status (the stack from its systemd units, supervised; up_command.cpp)
void add_up_commands(CLI::App& app, Context& context);

/// "/nextage/joint_states" (a ROS name) or "rt/nextage/joint_states" (a DDS name) -> the DDS name.
std::string to_dds_topic_name(const std::string& name);

}  // namespace nuno::cli
