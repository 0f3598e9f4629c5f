// nuno experiment ...: the paper's comparisons on its simulation tasks. The work is done by
// nuno-experiment (sim/tasks/apps/), which links torch; this command only execs it from the
// folder nuno itself is in, as git runs its subcommands, passing every argument through.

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

// Replaces this process with nuno-experiment; returns only when that fails (with the exit code).
int exec_experiment(const std::vector<std::string>& arguments) {
  const std::filesystem::path binary = common::executable_dir() / "nuno-experiment";
  if (!std::filesystem::exists(binary)) {
    std::fprintf(stderr,
                 "nuno experiment: %s is missing (fix: build it beside nuno with "
                 "cmake --build <build-dir> --target nuno-experiment, or install it)\n",
                 binary.c_str());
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
  std::fprintf(stderr, "nuno experiment: cannot run %s: %s\n", binary.c_str(), std::strerror(errno));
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
  experiment->callback([experiment, &context] { context.exit_code = exec_experiment(experiment->remaining()); });
}

}  // namespace nuno::cli
