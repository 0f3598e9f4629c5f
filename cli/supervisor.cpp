#include "supervisor.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "nuno/learner/files.hpp"

extern char** environ;

namespace nuno::cli {
namespace {

namespace fs = std::filesystem;
using SteadyClock = std::chrono::steady_clock;

std::int64_t wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// One line, no tabs: the state file is tab-separated.
std::string one_line(std::string s) {
  std::replace_if(s.begin(), s.end(), [](char c) { return c == '\t' || c == '\n' || c == '\r'; }, ' ');
  return s;
}

SteadyClock::duration seconds(double s) {
  if (std::isinf(s)) return SteadyClock::duration::max() / 2;
  return std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s));
}

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

void write_stack_state(const fs::path& state_dir, const StackState& state) {
  // Readers see the old state or the new, whole.
  learner::write_file_whole(state_dir / "state", [&](std::ostream& out) {
    out << "nuno-stack 1\n"
        << "profile\t" << one_line(state.profile) << "\t" << state.profile_dir.string() << "\n"
        << "domain\t" << state.domain_id << "\n"
        << "supervisor\t" << state.supervisor_pid << "\n"
        << "stopping\t" << (state.stopping ? 1 : 0) << "\n";
    for (const UnitStatus& u : state.units)
      out << "unit\t" << u.unit << "\t" << u.state << "\t" << u.pid << "\t" << u.restarts << "\t" << u.since_ms << "\t"
          << u.log.string() << "\t" << one_line(u.detail) << "\n";
  });
}

/// A unit as the supervisor runs it.
struct Service {
  const ServiceUnit* unit = nullptr;
  UnitStatus status;
  int notify_fd = -1;
  fs::path notify_path;
  std::vector<std::string> argv;
  std::vector<std::string> environment;  // KEY=VALUE, without the per-process ones
  SteadyClock::time_point state_since{};
  SteadyClock::time_point last_watchdog{};
  SteadyClock::time_point restart_at{};
  SteadyClock::time_point kill_at{};  // SIGKILL if still running then (stopping)
  std::deque<SteadyClock::time_point> starts;  // within the start limit's window
  std::string kill_reason;  // why we killed it: its end then counts as a failure
  bool started_once = false;

  bool running() const { return status.pid > 0; }
};

class Supervisor {
 public:
  Supervisor(const SupervisorPlan& plan, std::FILE* log) : plan_(plan), log_(log) {}
  int run();

 private:
  void say(const char* format, ...) __attribute__((format(printf, 2, 3)));
  void unit_log(const Service& s, const std::string& line);
  void set_state(Service& s, const std::string& state, const std::string& detail);
  void save();
  bool start(Service& s);
  void on_exit(Service& s, int wait_status);
  void on_notify(Service& s);
  void tick();
  bool may_start(const Service& s) const;
  bool may_stop(const Service& s) const;

  const SupervisorPlan& plan_;
  std::FILE* log_;
  std::vector<Service> services_;
  bool stopping_ = false;
};

void Supervisor::say(const char* format, ...) {
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%F %T", std::localtime(&now));
  std::fprintf(log_, "[%s] nuno up: ", when);
  va_list args;
  va_start(args, format);
  std::vfprintf(log_, format, args);
  va_end(args);
  std::fputc('\n', log_);
  std::fflush(log_);
}

void Supervisor::unit_log(const Service& s, const std::string& line) {
  std::ofstream out(s.status.log, std::ios::app);
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%F %T", std::localtime(&now));
  out << "[" << when << "] nuno up: " << line << "\n";
}

void Supervisor::set_state(Service& s, const std::string& state, const std::string& detail) {
  if (s.status.state != state) {
    s.status.state = state;
    s.status.since_ms = wall_ms();
    s.state_since = SteadyClock::now();
    say("%s: %s%s%s", s.status.unit.c_str(), state.c_str(), detail.empty() ? "" : " (", detail.empty() ? "" : (detail + ")").c_str());
  }
  s.status.detail = detail;
  save();
}

void Supervisor::save() {
  StackState state;
  state.profile = plan_.profile;
  state.profile_dir = plan_.profile_dir;
  state.domain_id = plan_.domain_id;
  state.supervisor_pid = static_cast<int>(getpid());
  state.stopping = stopping_;
  for (const Service& s : services_) state.units.push_back(s.status);
  try {
    write_stack_state(plan_.state_dir, state);
  } catch (const std::exception& e) {
    say("cannot save the stack's state for nuno status, the units run on: %s", e.what());  // e.g. a full disk
  }
}

bool Supervisor::may_start(const Service& s) const {
  // After=: wait while a unit it comes after is still on its way up.
  for (const Service& other : services_)
    if (std::find(s.unit->after.begin(), s.unit->after.end(), other.status.unit) != s.unit->after.end() &&
        (other.status.state == "waiting" || other.status.state == "starting"))
      return false;
  return true;
}

bool Supervisor::may_stop(const Service& s) const {
  // The reverse: a unit stops once nothing that comes after it is still running.
  for (const Service& other : services_)
    if (other.running() &&
        std::find(other.unit->after.begin(), other.unit->after.end(), s.status.unit) != other.unit->after.end())
      return false;
  return true;
}

bool Supervisor::start(Service& s) {
  const auto now = SteadyClock::now();
  while (!s.starts.empty() && now - s.starts.front() > seconds(s.unit->start_limit_interval_s)) s.starts.pop_front();
  if (s.unit->start_limit_burst > 0 && static_cast<int>(s.starts.size()) >= s.unit->start_limit_burst) {
    set_state(s, "failed",
              "started " + std::to_string(s.starts.size()) + " times within " +
                  std::to_string(static_cast<int>(s.unit->start_limit_interval_s)) +
                  " s (StartLimitBurst=); its log says why; nuno down, fix, nuno up");
    return false;
  }
  s.starts.push_back(now);

  // Everything the child needs, made before fork().
  std::vector<std::string> env = s.environment;
  env.push_back("NOTIFY_SOCKET=" + s.notify_path.string());
  const bool watchdog = s.unit->watchdog_s > 0;
  if (watchdog) env.push_back("WATCHDOG_USEC=" + std::to_string(static_cast<long long>(s.unit->watchdog_s * 1e6)));
  std::vector<char*> argv, envp;
  for (auto& a : s.argv) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env) envp.push_back(e.data());
  std::string watchdog_pid = "WATCHDOG_PID=";
  envp.push_back(nullptr);  // the child puts WATCHDOG_PID here
  envp.push_back(nullptr);
  const std::string log_path = s.status.log.string();
  const int rtprio = s.unit->limit_rtprio;
  const pid_t supervisor = getpid();

  unit_log(s, "starting " + s.argv[0]);
  const pid_t pid = fork();
  if (pid < 0) {
    set_state(s, "failed", std::string("fork: ") + std::strerror(errno));
    return false;
  }
  if (pid == 0) {
    // The child: default signals, its own process group, dies with the supervisor.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    for (int sig : {SIGPIPE, SIGINT, SIGTERM, SIGCHLD}) std::signal(sig, SIG_DFL);
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != supervisor) _exit(1);
    if (chdir("/") != 0) _exit(200);  // systemd's WorkingDirectory= default (EXIT_CHDIR)
    const int out = open(log_path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    const int in = open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (out < 0 || in < 0) _exit(209);  // systemd's EXIT_STDOUT
    dup2(in, 0);
    dup2(out, 1);
    dup2(out, 2);
    if (rtprio >= 0) {
      const rlimit limit{static_cast<rlim_t>(rtprio), static_cast<rlim_t>(rtprio)};
      setrlimit(RLIMIT_RTPRIO, &limit);
    }
    if (watchdog) {
      watchdog_pid += std::to_string(getpid());
      envp[envp.size() - 2] = watchdog_pid.data();
    }
    execve(argv[0], argv.data(), envp.data());
    std::fprintf(stderr, "nuno up: cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(203);  // systemd's EXIT_EXEC
  }
  setpgid(pid, pid);  // also here, so that it holds before the child gets to it
  s.status.pid = static_cast<int>(pid);
  s.kill_reason.clear();
  s.last_watchdog = now;
  s.started_once = true;
  unit_log(s, "started pid " + std::to_string(pid));
  const bool notify = s.unit->type == ServiceUnit::Type::kNotify;
  set_state(s, notify ? "starting" : "active", notify ? "waiting for READY=1" : "");
  return true;
}

void Supervisor::on_exit(Service& s, int wait_status) {
  const int pid = s.status.pid;
  s.status.pid = 0;
  std::string how;
  bool failure = true;
  if (WIFEXITED(wait_status)) {
    how = "exited with code " + std::to_string(WEXITSTATUS(wait_status));
    failure = WEXITSTATUS(wait_status) != 0;
  } else if (WIFSIGNALED(wait_status)) {
    const int sig = WTERMSIG(wait_status);
    how = "killed by " + signal_name(sig);
    failure = !(sig == SIGHUP || sig == SIGINT || sig == SIGTERM || sig == SIGPIPE);  // systemd's clean signals
  }
  if (!s.kill_reason.empty()) {
    how = s.kill_reason + "; " + how;
    failure = true;
  }
  unit_log(s, "pid " + std::to_string(pid) + " " + how);
  if (stopping_) {
    set_state(s, "inactive", how);
    return;
  }
  const bool prevented = s.kill_reason.empty() && WIFEXITED(wait_status) &&
                         s.unit->restart_prevent_exit_status.count(WEXITSTATUS(wait_status)) > 0;
  const bool restart = !prevented && (s.unit->restart == ServiceUnit::Restart::kAlways ||
                                      (s.unit->restart == ServiceUnit::Restart::kOnFailure && failure));
  if (!restart) {
    set_state(s, failure ? "failed" : "inactive", how);
    return;
  }
  s.restart_at = SteadyClock::now() + seconds(s.unit->restart_s);
  char restarting[64];
  std::snprintf(restarting, sizeof restarting, "; restarting in %g s", s.unit->restart_s);
  set_state(s, "auto-restart", how + restarting);
}

void Supervisor::on_notify(Service& s) {
  char buffer[4096];
  for (;;) {
    const ssize_t n = recv(s.notify_fd, buffer, sizeof buffer - 1, MSG_DONTWAIT);
    if (n <= 0) return;
    if (!s.running()) continue;  // a straggler from a process that has ended
    std::istringstream lines(std::string(buffer, static_cast<std::size_t>(n)));
    for (std::string line; std::getline(lines, line);) {
      if (line == "READY=1") {
        s.last_watchdog = SteadyClock::now();
        if (s.status.state == "starting") {
          const double took = std::chrono::duration<double>(SteadyClock::now() - s.state_since).count();
          char detail[64];
          std::snprintf(detail, sizeof detail, "ready after %.1f s", took);
          set_state(s, "active", detail);
        }
      } else if (line == "WATCHDOG=1") {
        s.last_watchdog = SteadyClock::now();
      } else if (line.rfind("STATUS=", 0) == 0 && s.status.state == "active") {
        s.status.detail = line.substr(7);
        save();
      }
    }
  }
}

void Supervisor::tick() {
  const auto now = SteadyClock::now();
  for (Service& s : services_) {
    if (stopping_) {
      if (!s.running()) {
        if (s.status.state != "inactive" && s.status.state != "failed") set_state(s, "inactive", "stopped");
        continue;
      }
      if (s.status.state != "stopping" && may_stop(s)) {
        kill(-s.status.pid, SIGTERM);
        s.kill_at = now + seconds(s.unit->timeout_stop_s);
        set_state(s, "stopping", "SIGTERM sent");
      } else if (s.status.state == "stopping" && now >= s.kill_at) {
        kill(-s.status.pid, SIGKILL);
        s.kill_at = SteadyClock::time_point::max();
        unit_log(s, "did not stop within TimeoutStopSec=; SIGKILL");
      }
      continue;
    }
    if (s.status.state == "waiting" && may_start(s)) start(s);
    else if (s.status.state == "auto-restart" && now >= s.restart_at) {
      ++s.status.restarts;
      start(s);
    } else if (s.status.state == "starting" && s.kill_reason.empty() &&
               now - s.state_since > seconds(s.unit->timeout_start_s)) {
      s.kill_reason = "no READY=1 within TimeoutStartSec=";
      kill(-s.status.pid, SIGKILL);  // as systemd: SIGTERM first, but a hung start rarely listens
    } else if (s.status.state == "active" && s.unit->watchdog_s > 0 && s.kill_reason.empty() &&
               now - s.last_watchdog > seconds(s.unit->watchdog_s)) {
      s.kill_reason = "watchdog: no WATCHDOG=1 within WatchdogSec=";
      kill(-s.status.pid, SIGABRT);  // systemd's WatchdogSignal=
      kill(-s.status.pid, SIGCONT);  // a stopped process takes it too
      s.kill_at = now + seconds(s.unit->timeout_stop_s);
      set_state(s, "stopping", s.kill_reason + "; SIGABRT sent");
    } else if (s.status.state == "stopping" && s.running() && now >= s.kill_at) {  // the watchdog's
      kill(-s.status.pid, SIGKILL);
      s.kill_at = SteadyClock::time_point::max();
    }
  }
}

int Supervisor::run() {
  fs::create_directories(plan_.state_dir / "notify");
  fs::create_directories(plan_.state_dir / "logs");
  services_.resize(plan_.units.size());
  for (std::size_t k = 0; k < plan_.units.size(); ++k) {
    Service& s = services_[k];
    s.unit = &plan_.units[k];
    s.status.unit = s.unit->name;
    s.status.state = "waiting";
    s.status.since_ms = wall_ms();
    s.status.log = plan_.state_dir / "logs" / (s.unit->name + ".log");
    std::map<std::string, std::string> env = plan_.base_environment;
    for (const auto& [key, value] : s.unit->environment) env[key] = value;
    for (const auto& [key, value] : plan_.overrides) env[key] = value;
    env.erase("NOTIFY_SOCKET");
    env.erase("WATCHDOG_USEC");
    env.erase("WATCHDOG_PID");
    env.erase("STATE_DIRECTORY");
    if (!s.unit->state_directory.empty()) {  // as systemd does under /var/lib, here under the run folder
      const fs::path dir = plan_.state_dir / "lib" / s.unit->state_directory;
      fs::create_directories(dir);
      env["STATE_DIRECTORY"] = dir.string();
    }
    for (const auto& [key, value] : env) s.environment.push_back(key + "=" + value);
    s.argv = expand_command(*s.unit, env);

    s.notify_path = plan_.state_dir / "notify" / s.unit->name;
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (s.notify_path.string().size() >= sizeof address.sun_path) {
      say("the notify socket path %s is longer than %zu bytes: set NUNO_RUN_DIR to a shorter folder",
          s.notify_path.c_str(), sizeof address.sun_path - 1);
      return 1;
    }
    std::strcpy(address.sun_path, s.notify_path.c_str());
    fs::remove(s.notify_path);
    s.notify_fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (s.notify_fd < 0 || bind(s.notify_fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
      say("cannot make the notify socket %s: %s", s.notify_path.c_str(), std::strerror(errno));
      return 1;
    }
  }

  // SIGTERM/SIGINT (nuno down, Ctrl-C) and SIGCHLD arrive on a signalfd, with the sockets.
  sigset_t signals;
  sigemptyset(&signals);
  for (int sig : {SIGTERM, SIGINT, SIGCHLD}) sigaddset(&signals, sig);
  sigprocmask(SIG_BLOCK, &signals, nullptr);
  const int signal_fd = signalfd(-1, &signals, SFD_CLOEXEC | SFD_NONBLOCK);
  if (signal_fd < 0) {
    say("signalfd: %s", std::strerror(errno));
    return 1;
  }
  say("profile %s (%s), domain %u, %zu units, pid %d", plan_.profile.c_str(), plan_.profile_dir.c_str(),
      plan_.domain_id, services_.size(), static_cast<int>(getpid()));
  save();

  for (;;) {
    // Reap every child that ended.
    for (;;) {
      int wait_status = 0;
      const pid_t pid = waitpid(-1, &wait_status, WNOHANG);
      if (pid <= 0) break;
      for (Service& s : services_)
        if (s.status.pid == pid) on_exit(s, wait_status);
    }
    tick();
    if (stopping_ && std::none_of(services_.begin(), services_.end(), [](const Service& s) { return s.running(); }))
      break;

    std::vector<pollfd> fds{{signal_fd, POLLIN, 0}};
    for (const Service& s : services_) fds.push_back({s.notify_fd, POLLIN, 0});
    if (poll(fds.data(), fds.size(), 100) < 0 && errno != EINTR) {
      say("poll: %s", std::strerror(errno));
      break;
    }
    if (fds[0].revents & POLLIN) {
      signalfd_siginfo info{};
      while (read(signal_fd, &info, sizeof info) == sizeof info) {
        if ((info.ssi_signo == SIGTERM || info.ssi_signo == SIGINT) && !stopping_) {
          say("%s: stopping every unit", signal_name(static_cast<int>(info.ssi_signo)).c_str());
          stopping_ = true;
          save();
        }
      }
    }
    for (std::size_t k = 0; k < services_.size(); ++k)
      if (fds[k + 1].revents & POLLIN) on_notify(services_[k]);
  }

  for (Service& s : services_) {
    close(s.notify_fd);
    fs::remove(s.notify_path);
  }
  close(signal_fd);
  fs::remove(plan_.state_dir / "state");
  say("down");
  return 0;
}

}  // namespace

bool read_stack_state(const fs::path& state_dir, StackState& state) {
  std::ifstream in(state_dir / "state");
  std::string line;
  if (!in || !std::getline(in, line) || line != "nuno-stack 1") return false;
  state = StackState{};
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, '\t');) f.push_back(field);
    if (f.empty()) continue;
    try {
      if (f[0] == "profile" && f.size() >= 3) {
        state.profile = f[1];
        state.profile_dir = f[2];
      } else if (f[0] == "domain" && f.size() >= 2) {
        state.domain_id = static_cast<std::uint32_t>(std::stoul(f[1]));
      } else if (f[0] == "supervisor" && f.size() >= 2) {
        state.supervisor_pid = std::stoi(f[1]);
      } else if (f[0] == "stopping" && f.size() >= 2) {
        state.stopping = f[1] == "1";
      } else if (f[0] == "unit" && f.size() >= 7) {
        UnitStatus u;
        u.unit = f[1];
        u.state = f[2];
        u.pid = std::stoi(f[3]);
        u.restarts = std::stoi(f[4]);
        u.since_ms = std::stoll(f[5]);
        u.log = f[6];
        if (f.size() >= 8) u.detail = f[7];
        state.units.push_back(u);
      }
    } catch (const std::exception&) {
      return false;
    }
  }
  return state.supervisor_pid > 0;
}

fs::path stack_state_dir(const std::string& robot) {
  fs::path base;
  if (const char* run = std::getenv("NUNO_RUN_DIR"); run && *run) base = run;
  else if (const char* xdg = std::getenv("XDG_RUNTIME_DIR"); xdg && *xdg) base = fs::path(xdg) / "nuno";
  else base = fs::path("/tmp") / ("nuno-" + std::to_string(getuid()));
  return base / robot;
}

int run_supervisor(const SupervisorPlan& plan, std::FILE* log) {
  Supervisor supervisor(plan, log);
  try {
    return supervisor.run();
  } catch (const std::exception& e) {
    std::fprintf(log, "nuno up: %s\n", e.what());
    return 1;
  }
}

}  // namespace nuno::cli
