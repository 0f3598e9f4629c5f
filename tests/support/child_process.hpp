#pragma once
// Runs a program of ours as a real child process for the cross-process tests: arguments,
// extra environment, stdout and stderr captured to files, stopped with SIGTERM.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace nuno::testing {

class ChildProcess {
 public:
  /// Starts `program` with `args`; `env` entries are added to (or replace) the environment;
  /// `input` is what it reads on stdin (then end of input).
  ChildProcess(const std::string& program, const std::vector<std::string>& args,
               const std::map<std::string, std::string>& env = {}, const std::string& input = "");
  ~ChildProcess();  // SIGTERM, then SIGKILL after 5 s

  /// Exit code once it ended within `timeout`; nullopt if still running.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  /// SIGTERM and wait; returns the exit code (128 + signal when killed by one).
  int stop(std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  bool running();
  pid_t pid() const { return pid_; }
  std::string stdout_text() const;
  std::string stderr_text() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::filesystem::path out_path_;
  std::filesystem::path err_path_;
  std::filesystem::path in_path_;
};

/// Runs to completion (or kills after `timeout`) and returns {exit code, stdout, stderr}.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
RunResult run(const std::string& program, const std::vector<std::string>& args,
              const std::map<std::string, std::string>& env = {},
              std::chrono::milliseconds timeout = std::chrono::milliseconds(60000), const std::string& input = "");

/// A DDS domain for one test binary: $NUNO_TEST_DOMAIN_BASE (default 150) + offset, so that
/// test binaries running in parallel, and a stack running on the machine, never meet.
std::uint32_t test_domain(std::uint32_t offset);

/// A TCP port free now on loopback, for a server a test starts (a rosmaster, say): ctest
/// runs test cases as parallel processes, and each needs a port of its own.
std::uint16_t free_loopback_port();

/// Writes `text` to a fresh file under the system temp folder and returns its path.
std::filesystem::path write_temp_file(const std::string& name, const std::string& text);

}  // namespace nuno::testing
