// nuno up PROFILE / nuno down / nuno status: the stack on a machine where systemd is not
// PID 1 (a laptop, CI, a container), from the same unit files systemd would run
// (deploy/systemd/, docs/operations.md). `up` starts a supervisor (supervisor.hpp) in the
// background and returns once every unit is ready.

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "cli.hpp"
#include "discovery.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/paths.hpp"
#include "supervisor.hpp"
#include "units.hpp"

extern char** environ;

namespace nuno::cli {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct UpOptions {
  std::string profile;
  bool foreground = false;
  std::vector<std::string> with;  // more units than the target's: "learner" -> nuno-learner@ROBOT.service
};

struct StatusOptions {
  double wait_s = 3.0;  // discovery of the topics: Fast DDS now and then takes up to 3 s
  bool topics = true;
};

/// Where the unit files are: $NUNO_UNIT_DIR, an installed tree's lib/systemd/system, or the
/// build tree's units (which start the build tree's binaries).
fs::path unit_dir() {
  if (const char* env = std::getenv("NUNO_UNIT_DIR"); env && *env) return env;
  const fs::path installed = common::executable_dir().parent_path() / "lib" / "systemd" / "system";
  if (fs::exists(installed / "nuno@.target")) return installed;
  return NUNO_BUILD_UNIT_DIR;
}

/// A profile by name (a folder of deploy/profiles/) or by path.
fs::path profile_dir(const std::string& profile) {
  const fs::path as_path(profile);
  if (profile.find('/') != std::string::npos || profile == "." || profile == "..") {
    if (!fs::is_directory(as_path)) throw UnitError("profile folder " + profile + " does not exist");
    return fs::absolute(as_path).lexically_normal();
  }
  const fs::path profiles = common::deploy_path("profiles");
  const fs::path dir = profiles / profile;
  if (!fs::is_directory(dir)) {
    std::string known;
    if (fs::is_directory(profiles))
      for (const auto& entry : fs::directory_iterator(profiles))
        if (entry.is_directory()) known += (known.empty() ? "" : ", ") + entry.path().filename().string();
    throw UnitError("no profile '" + profile + "' in " + profiles.string() + " (there are: " + known +
                    "; or give a folder's path)");
  }
  return dir;
}

bool alive(int pid) {
  if (pid <= 0 || kill(pid, 0) != 0) return false;
  // A zombie (ended, not yet reaped by its new parent) is not alive.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  return close == std::string::npos || close + 2 >= text.size() || text[close + 2] != 'Z';
}

/// The state of what is up for `robot`, if a live supervisor keeps it.
bool stack_up(const std::string& robot, StackState& state) {
  return read_stack_state(stack_state_dir(robot), state) && alive(state.supervisor_pid);
}

std::string last_lines(const fs::path& file, std::size_t count) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::string out;
  for (std::size_t k = lines.size() > count ? lines.size() - count : 0; k < lines.size(); ++k)
    out += "    " + lines[k] + "\n";
  return out;
}

std::string ago(std::int64_t since_ms) {
  const auto now_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const double s = std::max<std::int64_t>(0, now_ms - since_ms) / 1000.0;
  char text[32];
  if (s < 120) std::snprintf(text, sizeof text, "%.0f s", s);
  else if (s < 7200) std::snprintf(text, sizeof text, "%.0f min", s / 60);
  else std::snprintf(text, sizeof text, "%.1f h", s / 3600);
  return text;
}

/// Waits for the supervisor `pid` to end (it removes the state file last).
bool wait_gone(int pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (alive(pid)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

SupervisorPlan make_plan(const UpOptions& options, const Context& context) {
  SupervisorPlan plan;
  plan.profile = options.profile;
  plan.profile_dir = profile_dir(options.profile);
  plan.domain_id = context.domain_id;
  plan.state_dir = stack_state_dir(context.robot);
  const fs::path units = unit_dir();
  const TargetUnit target = load_target_unit(units, "nuno@" + context.robot + ".target");
  for (const std::string& name : target.wants) plan.units.push_back(load_service_unit(units, name));
  for (const std::string& service : options.with) {
    const std::string name = "nuno-" + service + "@" + context.robot + ".service";
    if (!fs::exists(units / ("nuno-" + service + "@.service")) && !fs::exists(units / name))
      throw UnitError("--with " + service + ": there is no unit " + name + " in " + units.string() +
                      " (nuno's units outside nuno@.target: learner)");
    plan.units.push_back(load_service_unit(units, name));
  }
  for (char** e = environ; *e; ++e) {
    const std::string entry(*e);
    const auto eq = entry.find('=');
    if (eq != std::string::npos) plan.base_environment[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  plan.overrides["NUNO_CONFIG_DIR"] = plan.profile_dir.string();
  // The whole stack on nuno's domain (--domain, else $ROS_DOMAIN_ID, else 0), whatever its configs say.
  plan.overrides["ROS_DOMAIN_ID"] = std::to_string(context.domain_id);
  // Fail before starting anything when a command cannot be made or a config file is missing.
  for (const ServiceUnit& unit : plan.units) {
    std::map<std::string, std::string> env = plan.base_environment;
    for (const auto& [key, value] : unit.environment) env[key] = value;
    for (const auto& [key, value] : plan.overrides) env[key] = value;
    const auto argv = expand_command(unit, env);
    if (access(argv[0].c_str(), X_OK) != 0)
      throw UnitError(unit.file.string() + ": ExecStart=: " + argv[0] + " is not an executable (build it, or install)");
    for (std::size_t k = 1; k + 1 < argv.size(); ++k)
      if (argv[k] == "--config" && !fs::exists(argv[k + 1]))  // our services' option
        throw UnitError(unit.name + ": its config " + argv[k + 1] + " does not exist (profile " + plan.profile_dir.string() +
                        " has no " + fs::path(argv[k + 1]).filename().string() + ")");
  }
  return plan;
}

int up(const UpOptions& options, Context& context) {
  StackState running;
  if (stack_up(context.robot, running)) {
    std::fprintf(stderr, "nuno up: the stack of robot %s is already up (profile %s, supervisor pid %d); "
                 "`nuno status` shows it, `nuno down` stops it\n",
                 context.robot.c_str(), running.profile.c_str(), running.supervisor_pid);
    return 1;
  }
  SupervisorPlan plan;
  try {
    plan = make_plan(options, context);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno up: %s\n", e.what());
    return 1;
  }
  fs::create_directories(plan.state_dir);
  fs::remove(plan.state_dir / "state");  // a stale one of a supervisor that was killed
  std::printf("nuno up %s: %zu units of nuno@%s.target%s on DDS domain %u; logs in %s\n", plan.profile.c_str(),
              plan.units.size() - options.with.size(), context.robot.c_str(),
              options.with.empty() ? "" : (" and " + std::to_string(options.with.size()) + " more").c_str(),
              plan.domain_id, (plan.state_dir / "logs").c_str());
  std::fflush(stdout);
  if (options.foreground) return run_supervisor(plan, stderr);

  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("nuno up: fork");
    return 1;
  }
  if (pid == 0) {
    // The supervisor: its own session, so that it outlives this command and its terminal.
    setsid();
    const std::string log_path = (plan.state_dir / "supervisor.log").string();
    const int out = open(log_path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    const int in = open("/dev/null", O_RDONLY);
    if (out >= 0 && in >= 0) {
      dup2(in, 0);
      dup2(out, 1);
      dup2(out, 2);
      close(in);
      close(out);
    }
    std::FILE* log = fdopen(2, "a");
    _exit(run_supervisor(plan, log ? log : stderr));
  }

  // Follow the state file until every unit is active, or one could not get there.
  std::map<std::string, std::string> shown;
  std::map<std::string, std::int64_t> starting_ms;
  const auto started = std::chrono::steady_clock::now();
  for (;;) {
    if (context.shutdown->wait(100ms)) {  // Ctrl-C: nothing half up
      std::fprintf(stderr, "nuno up: interrupted; stopping what started\n");
      kill(pid, SIGTERM);
      wait_gone(pid, 60s);
      return 130;
    }
    StackState state;
    const bool have = read_stack_state(plan.state_dir, state);
    if (!alive(pid)) {
      std::fprintf(stderr, "nuno up: the supervisor ended; its log:\n%s",
                   last_lines(plan.state_dir / "supervisor.log", 10).c_str());
      return 1;
    }
    if (!have) continue;
    std::size_t active = 0;
    for (const UnitStatus& u : state.units) {
      if (shown[u.unit] != u.state) {
        shown[u.unit] = u.state;
        if (u.state == "starting") {
          starting_ms[u.unit] = u.since_ms;
          std::printf("  %-34s starting (pid %d)\n", u.unit.c_str(), u.pid);
        } else if (u.state == "active") {
          const auto from = starting_ms.find(u.unit);
          if (from != starting_ms.end())
            std::printf("  %-34s active (pid %d, ready after %.1f s)\n", u.unit.c_str(), u.pid,
                        (u.since_ms - from->second) / 1000.0);
          else
            std::printf("  %-34s active (pid %d)\n", u.unit.c_str(), u.pid);
        }
        std::fflush(stdout);
      }
      if (u.state == "active") ++active;
      if (u.state == "inactive" && u.detail == "exited with code 0") {  // a job already done (a learner's run)
        ++active;
        continue;
      }
      if (u.state == "failed" || u.state == "auto-restart" || u.state == "inactive") {
        const std::string why = u.detail.substr(0, u.detail.find("; restarting"));  // it will not be
        std::fprintf(stderr, "nuno up: %s did not come up: %s\n  the end of its log (%s):\n%s", u.unit.c_str(),
                     why.c_str(), u.log.c_str(), last_lines(u.log, 12).c_str());
        kill(pid, SIGTERM);  // nothing half-up: stop the rest
        wait_gone(pid, 60s);
        return 1;
      }
    }
    if (active == state.units.size() && !state.units.empty()) {
      const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      std::printf("nuno up: up in %.1f s (supervisor pid %d); `nuno status` shows it, `nuno down` stops it\n", took,
                  static_cast<int>(pid));
      return 0;
    }
  }
}

int down(Context& context) {
  StackState state;
  const fs::path dir = stack_state_dir(context.robot);
  if (!stack_up(context.robot, state)) {
    std::printf("nuno down: nothing is up for robot %s (state folder %s)\n", context.robot.c_str(), dir.c_str());
    return 0;
  }
  // The units stop one after another, each within its TimeoutStopSec= (10 s in ours).
  const double stop_s = 5 + 15.0 * static_cast<double>(state.units.size());
  kill(state.supervisor_pid, SIGTERM);
  std::printf("nuno down: stopping %zu units of robot %s (supervisor pid %d)\n", state.units.size(),
              context.robot.c_str(), state.supervisor_pid);
  std::fflush(stdout);
  if (!wait_gone(state.supervisor_pid, std::chrono::milliseconds(static_cast<int>(stop_s * 1000)))) {
    std::fprintf(stderr, "nuno down: the supervisor (pid %d) did not end within %.0f s; its log: %s\n",
                 state.supervisor_pid, stop_s, (dir / "supervisor.log").c_str());
    return 1;
  }
  std::printf("nuno down: down; logs kept in %s\n", (dir / "logs").c_str());
  return 0;
}

int status(const StatusOptions& options, Context& context) {
  StackState state;
  const fs::path dir = stack_state_dir(context.robot);
  if (!stack_up(context.robot, state)) {
    std::printf("nothing is up for robot %s (state folder %s); `nuno up sim` starts the simulated stack\n",
                context.robot.c_str(), dir.c_str());
    return 3;  // as systemctl's "not active"
  }
  // Each unit's writers, from DDS discovery on the stack's domain: the program's name is its
  // participant's name ("nuno-hal").
  std::map<std::string, std::set<std::string>> topics_of;
  auto program_of = [](const UnitStatus& u) { return u.unit.substr(0, u.unit.find('@')); };
  if (options.topics) {
    Discovery discovery;
    common::DdsNode node("nuno-cli", state.domain_id, common::default_qos_profiles_path(), &discovery);
    discovery.ignore_participant(node.participant().guid().guidPrefix);
    // Until every active unit's program has shown writers (then 0.5 s more for the rest of
    // its announcements), or --wait.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(options.wait_s * 1000));
    std::optional<std::chrono::steady_clock::time_point> settled;
    while (std::chrono::steady_clock::now() < deadline && !(settled && std::chrono::steady_clock::now() > *settled)) {
      if (context.shutdown->wait(100ms)) return 130;
      topics_of.clear();
      for (const EndpointInfo& e : discovery.endpoints())
        if (e.is_writer && !e.participant_name.empty()) topics_of[e.participant_name].insert(e.topic_name);
      const bool all_seen = std::all_of(state.units.begin(), state.units.end(), [&](const UnitStatus& u) {
        return u.state != "active" || topics_of.count(program_of(u)) > 0;
      });
      if (all_seen && !settled) settled = std::chrono::steady_clock::now() + 500ms;
    }
  }
  std::printf("robot %s, profile %s (%s), DDS domain %u, supervisor pid %d%s\n", context.robot.c_str(),
              state.profile.c_str(), state.profile_dir.c_str(), state.domain_id, state.supervisor_pid,
              state.stopping ? ", stopping" : "");
  std::printf("%-34s %-13s %7s %8s %8s  %s\n", "UNIT", "STATE", "PID", "RESTARTS", "SINCE", "DETAIL");
  bool all_active = true;
  for (const UnitStatus& u : state.units) {
    all_active = all_active && u.state == "active";
    std::printf("%-34s %-13s %7s %8d %8s  %s\n", u.unit.c_str(), u.state.c_str(),
                u.pid > 0 ? std::to_string(u.pid).c_str() : "-", u.restarts, ago(u.since_ms).c_str(), u.detail.c_str());
    if (!options.topics) continue;
    const auto it = topics_of.find(program_of(u));
    if (it == topics_of.end()) {
      std::printf("  writes no topic seen within %.1f s\n", options.wait_s);
      continue;
    }
    std::string line = "  writes " + std::to_string(it->second.size()) + ":";
    for (const std::string& t : it->second) {
      if (line.size() + t.size() > 100) {
        std::printf("%s\n", line.c_str());
        line = "   ";
      }
      line += " " + t;
    }
    std::printf("%s\n", line.c_str());
  }
  std::printf("logs: %s\n", (dir / "logs").c_str());
  return all_active ? 0 : 3;
}

}  // namespace

void add_up_commands(CLI::App& app, Context& context) {
  auto up_options = std::make_shared<UpOptions>();
  auto* up_command = app.add_subcommand(
      "up", "start the stack of a profile (sim, robot, or a folder of configs) from the systemd units, "
            "supervised, where systemd is not PID 1; returns once every service is ready");
  up_command->add_option("profile", up_options->profile, "sim (the simulation) or robot (the NEXTAGE), or a folder")
      ->required();
  up_command->add_option("--with", up_options->with,
                         "also start these units that the target leaves out: learner (nuno-learner@.service, the "
                         "training run of the profile's learner.conf, resumed after a restart)");
  up_command->add_flag("--foreground", up_options->foreground,
                       "supervise in this process until Ctrl-C (containers, debugging) instead of in the background");
  up_command->callback([up_options, &context] { context.exit_code = up(*up_options, context); });

  auto* down_command = app.add_subcommand("down", "stop the stack that nuno up started (the reverse of its start order)");
  down_command->callback([&context] { context.exit_code = down(context); });

  auto status_options = std::make_shared<StatusOptions>();
  auto* status_command = app.add_subcommand(
      "status", "each service's state, pid, restarts and the topics it writes; exit 0 when all are active, 3 otherwise");
  status_command->add_option("--wait", status_options->wait_s, "seconds of DDS discovery for the topics")
      ->capture_default_str();
  status_command->add_flag("!--no-topics", status_options->topics, "skip DDS discovery");
  status_command->callback([status_options, &context] { context.exit_code = status(*status_options, context); });
}

}  // namespace nuno::cli
