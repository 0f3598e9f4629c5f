// nuno: look at the robot's topics, command the robot, run the demo.

#include <cstdlib>

#include "cli.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/signals.hpp"

namespace nuno::cli {

std::string to_dds_topic_name(const std::string& name) {
  if (!name.empty() && name.front() == '/') return "rt" + name;
  return name;
}

}  // namespace nuno::cli

int main(int argc, char** argv) {
  nuno::common::ShutdownSignal shutdown;  // before any DDS thread starts
  nuno::cli::Context context;
  context.shutdown = &shutdown;
  try {
    context.domain_id = nuno::common::effective_domain_id(0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno: %s\n", e.what());
    return 2;
  }
  CLI::App app{"nuno: robot middleware for learning cloth manipulation on a Kawada NEXTAGE.\n"
               "Topics follow ROS 2's names and layouts: docs/topics.md."};
  app.require_subcommand(1);
  app.add_option("--domain", context.domain_id, "DDS domain id (default: $ROS_DOMAIN_ID or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--robot", context.robot, "robot namespace of the topics (rt/<robot>/...)")->capture_default_str();
  nuno::cli::add_topic_commands(app, context);
  nuno::cli::add_robot_commands(app, context);
  nuno::cli::add_demo_command(app, context);
  nuno::cli::add_skill_commands(app, context);
  nuno::cli::add_perception_commands(app, context);
  nuno::cli::add_sim_commands(app, context);
  nuno::cli::add_teach_command(app, context);
  nuno::cli::add_dataset_commands(app, context);
  nuno::cli::add_experiment_command(app, context);
  nuno::cli::add_learner_commands(app, context);
  nuno::cli::add_up_commands(app, context);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return context.exit_code;
}
