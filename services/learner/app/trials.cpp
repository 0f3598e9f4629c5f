// A policy's trial on the handkerchief task and the simulation's initial states: shared by
// eval (the success table) and train (--test-trials, the paper's learning curves).

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "learner_app.hpp"
#include "nuno/common/paths.hpp"

namespace nuno::learner_app {

void lay_out_scene(const std::string& scene, unsigned long long seed, const Connection& connection) {
  const std::string nuno = (common::executable_dir() / "nuno").string();
  std::vector<std::string> args{nuno, "--domain", std::to_string(connection.domain), "--robot", connection.robot,
                                "sim", "reset", "--scene", scene, "--seed", std::to_string(seed % 4294967296ull)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    sigset_t all;
    sigfillset(&all);
    pthread_sigmask(SIG_UNBLOCK, &all, nullptr);
    // Its cloth-state lines would break up the trial lines; its errors still show.
    if (const int null = open("/dev/null", O_WRONLY); null >= 0) dup2(null, STDOUT_FILENO);
    execv(nuno.c_str(), argv.data());
    std::fprintf(stderr, "nuno-learner: cannot run %s: %s\n", nuno.c_str(), std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("initial state " + scene + ": `nuno sim reset --scene " + scene +
                             "` failed (above); the simulation lays these scenes out, a real robot cannot: use random");
  // Images in flight were taken before the cloth settled: the trial starts from a later one.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
}

Trial run_trial(learner_service::HandkerchiefEnvironment& env, std::uint64_t seed, const learner::Generator& policy,
                int steps, std::mt19937_64& rng) {
  env.reset(seed);
  Trial t;
  t.frames_rgb.push_back(perception::rgb8_view(env.scene().image).clone());
  t.red_share_of_cloth.push_back(env.scene().candidates.red_share_of_cloth());
  if (env.is_goal()) t.goal_reached_at_step = 0;
  for (; t.steps < steps; ++t.steps) {
    const learner::StepResult r = env.step(policy.sample_action(env.observation(), rng));
    if (r.aborted) {
      t.abort_reason = r.abort_reason;
      return t;
    }
    t.frames_rgb.push_back(perception::rgb8_view(env.scene().image).clone());
    t.red_share_of_cloth.push_back(env.scene().candidates.red_share_of_cloth());
    if (t.goal_reached_at_step < 0 && env.is_goal()) t.goal_reached_at_step = t.steps + 1;
  }
  t.success = env.is_goal();
  return t;
}

}  // namespace nuno::learner_app
