// The commands whose work needs torch, done by companion programs that link it (nuno itself
// does not): nuno experiment -> nuno-experiment (the paper's comparisons on its simulation
// tasks, sim/tasks/apps/), nuno train, nuno eval and nuno explain -> nuno-learner train /
// eval / explain (the handkerchief and folding tasks on the robot's topics, services/learner/). Each is
// exec'd from the folder nuno itself is in, as git runs its subcommands, with every argument
// passed through.

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include <unistd.h>

#include "cli.hpp"
#include "nuno/common/paths.hpp"

namespace nuno::cli {
namespace {

// Replaces this process with the companion `program`; returns only when that fails (with the exit code).
int exec_companion(const std::string& command, const std::string& program, const std::vector<std::string>& arguments) {
  const std::filesystem::path binary = common::executable_dir() / program;
  if (!std::filesystem::exists(binary)) {
    std::fprintf(stderr,
                 "nuno %s: %s is missing (fix: build it beside nuno with "
                 "cmake --build <build-dir> --target %s, or install it)\n",
                 command.c_str(), binary.c_str(), program.c_str());
    return 127;
  }
  std::vector<std::string> args{binary.string()};
  args.insert(args.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  sigset_t all;
  sigfillset(&all);
  pthread_sigmask(SIG_UNBLOCK, &all, nullptr);  // main() blocked SIGINT/SIGTERM; nuno-experiment handles them
  setenv("OPENBLAS_NUM_THREADS", "1", 0);       // the measured best with torch; before OpenBLAS starts its threads
  execv(binary.c_str(), argv.data());
  std::fprintf(stderr, "nuno %s: cannot run %s: %s\n", command.c_str(), binary.c_str(), std::strerror(errno));
  return 126;
}

}  // namespace

void add_experiment_command(CLI::App& app, Context& context) {
  auto* experiment = app.add_subcommand(
      "experiment",
      "the paper's comparisons on its simulation tasks: nuno experiment run CONFIG [--resume] "
      "(runs nuno-experiment; see nuno experiment --help and docs/learner.md)");
  experiment->set_help_flag();  // --help goes to nuno-experiment
  experiment->prefix_command();
  experiment->allow_extras();
  experiment->callback([experiment, &context] {
    context.exit_code = exec_companion("experiment", "nuno-experiment", experiment->remaining());
  });
}

namespace {

// nuno COMMAND ARGS -> nuno-learner --domain D --robot R COMMAND ARGS (D and R of nuno, unless ARGS give them)
void add_learner_command(CLI::App& app, Context& context, const std::string& command, const std::string& description) {
  auto* sub = app.add_subcommand(command, description);
  sub->set_help_flag();  // --help goes to nuno-learner
  sub->prefix_command();
  sub->allow_extras();
  sub->callback([sub, &context, command] {
    const auto rest = sub->remaining();
    // nuno-learner takes one of each: a --domain or --robot after the command is the user's.
    const auto given = [&rest](const std::string& option) {
      return std::any_of(rest.begin(), rest.end(), [&](const std::string& a) { return a == option || a.rfind(option + "=", 0) == 0; });
    };
    std::vector<std::string> args;
    if (!given("--domain")) args.insert(args.end(), {"--domain", std::to_string(context.domain_id)});
    if (!given("--robot")) args.insert(args.end(), {"--robot", context.robot});
    args.push_back(command);
    args.insert(args.end(), rest.begin(), rest.end());
    context.exit_code = exec_companion(command, "nuno-learner", args);
  });
}

}  // namespace

void add_learner_commands(CLI::App& app, Context& context) {
  add_learner_command(app, context, "train",
                      "learn a task (handkerchief, shirt, shorts) through the robot's topics from a dataset: nuno train "
                      "--demos DIR [--task shirt] --method ga-gail --out RUN [--resume] (runs nuno-learner; see nuno "
                      "train --help)");
  add_learner_command(app, context, "eval",
                      "try a trained policy: nuno eval RUN --init random,flat-green,crumpled --trials 5 (the success "
                      "table and image strips; runs nuno-learner; see nuno eval --help)");
  add_learner_command(app, context, "explain",
                      "where a trained policy looks: nuno explain RUN --image FRAME.png [--action N] (its Grad-CAM "
                      "heat map over the image as a PNG; runs nuno-learner; see nuno explain --help)");
}

}  // namespace nuno::cli
