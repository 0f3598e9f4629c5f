#pragma once
// `nuno up`'s supervisor: runs a profile's service units as child processes the way systemd
// would — readiness and watchdog over the sd_notify protocol ($NOTIFY_SOCKET, one datagram
// socket per unit), Restart=, RestartSec=, the start limit, TimeoutStartSec=/TimeoutStopSec=,
// a log per unit — and keeps its state in a file that `nuno status` and `nuno down` read.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "units.hpp"

namespace nuno::cli {

/// One unit's line of the state file.
struct UnitStatus {
  std::string unit;   // "nuno-hal@nextage.service"
  std::string state;  // waiting, starting, active, stopping, auto-restart, failed, inactive
  int pid = 0;        // 0 when not running
  int restarts = 0;   // automatic restarts so far
  std::int64_t since_ms = 0;  // wall clock (ms since the epoch) when it entered `state`
  std::filesystem::path log;  // its stdout and stderr, appended across restarts
  std::string detail;         // its last STATUS=, or why it ended
};

/// What a supervisor writes to STATE_DIR/state, replaced whole on every change.
struct StackState {
  std::string profile;
  std::filesystem::path profile_dir;
  std::uint32_t domain_id = 0;
  int supervisor_pid = 0;
  bool stopping = false;  // nuno down asked, or a failed nuno up
  std::vector<UnitStatus> units;
};

/// Reads STATE_DIR/state; false when there is none (nothing up) or it is not one of ours.
bool read_stack_state(const std::filesystem::path& state_dir, StackState& state);

/// The state folder of robot instance `robot`: $NUNO_RUN_DIR, else $XDG_RUNTIME_DIR/nuno, else
/// /tmp/nuno-UID; then /ROBOT.
std::filesystem::path stack_state_dir(const std::string& robot);

struct SupervisorPlan {
  std::string profile;
  std::filesystem::path profile_dir;
  std::uint32_t domain_id = 0;
  std::filesystem::path state_dir;
  std::vector<ServiceUnit> units;  // in the target's order; After= orders their starts
  /// Every unit's environment: nuno up's own, then the unit's Environment=, then these, which
  /// win (as a drop-in's Environment= would): NUNO_CONFIG_DIR, ROS_DOMAIN_ID.
  std::map<std::string, std::string> base_environment;
  std::map<std::string, std::string> overrides;
};

/// Supervises `plan` until SIGTERM or SIGINT (blocked by the caller, as ShutdownSignal does),
/// then stops the units (the reverse of their start order) and removes the state file.
/// Logs what it does to `log` (stderr in the foreground). Returns the exit code.
int run_supervisor(const SupervisorPlan& plan, std::FILE* log);

}  // namespace nuno::cli
