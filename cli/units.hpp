#pragma once
// systemd unit files as `nuno up` reads them: the [Unit] and [Service] keys it honours, with
// systemd's meaning (systemd.unit(5), systemd.service(5)), for machines where systemd is not
// PID 1. A key nuno up cannot honour is an error naming the file, line and key, never
// silently ignored; a few that only matter under systemd are accepted and ignored (below).

#include <filesystem>
#include <map>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

namespace nuno::cli {

/// A unit file nuno up cannot use. what() reads "FILE:LINE: Key=: problem (fix)".
class UnitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ServiceUnit {
  enum class Type { kSimple, kExec, kNotify };
  enum class Restart { kNo, kOnFailure, kAlways };

  std::string name;  // "nuno-hal@nextage.service"
  std::filesystem::path file;  // the file it was read from (the template for an instance)
  std::string description;
  std::vector<std::string> after;  // units to be ready before this one starts
  Type type = Type::kSimple;
  /// KEY=VALUE pairs of Environment=, in order (later ones win).
  std::vector<std::pair<std::string, std::string>> environment;
  /// ExecStart= split into words, specifiers resolved; ${VAR} still to be expanded (expand_command).
  std::vector<std::string> exec_start;
  Restart restart = Restart::kNo;
  double restart_s = 0.1;  // RestartSec=
  std::set<int> restart_prevent_exit_status;  // RestartPreventExitStatus=: exit codes never restarted
  double timeout_start_s = 90;
  double timeout_stop_s = 90;
  double watchdog_s = 0;  // 0: no watchdog
  int limit_rtprio = -1;  // LimitRTPRIO=, the highest SCHED_FIFO priority allowed; -1: inherited
  /// StateDirectory=, relative: kept across restarts in /var/lib/<it> under systemd, in the
  /// run folder's lib/<it> under nuno up; its path is given as $STATE_DIRECTORY. "": none.
  std::string state_directory;
  double start_limit_interval_s = 10;  // at most start_limit_burst starts in this window
  int start_limit_burst = 5;
};

struct TargetUnit {
  std::string name;  // "nuno@nextage.target"
  std::filesystem::path file;
  std::string description;
  std::vector<std::string> wants;  // Wants= and Requires=, in order
};

/// Reads `name` ("nuno-hal@nextage.service") from `unit_dir`: the file of that name, or else the
/// template ("nuno-hal@.service") with %i = "nextage" (and %n, %p, %I, %%). Throws UnitError.
ServiceUnit load_service_unit(const std::filesystem::path& unit_dir, const std::string& name);
TargetUnit load_target_unit(const std::filesystem::path& unit_dir, const std::string& name);

/// ExecStart='s words with ${VAR} (and a whole-word $VAR) taken from `environment`, as systemd
/// does at start; an unset variable is empty. Throws UnitError for a program that is not an
/// absolute path.
std::vector<std::string> expand_command(const ServiceUnit& unit, const std::map<std::string, std::string>& environment);

/// systemd's time spans in seconds: "90", "1s", "500ms", "2min", "1min 30s"; "infinity" is
/// infinite. Throws std::invalid_argument naming the problem.
double parse_time_span_s(const std::string& text);

}  // namespace nuno::cli
