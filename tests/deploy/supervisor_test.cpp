// nuno up's unit reader on our own units and on bad ones, and its supervisor on small shell
// services (readiness over $NOTIFY_SOCKET with systemd-notify, restarts, the watchdog, a
// unit that cannot start, nuno down): no DDS, a few seconds.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <set>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include <unistd.h>

#include "child_process.hpp"
#include "supervisor.hpp"
#include "units.hpp"

namespace nuno {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr const char* kNuno = NUNO_BIN_DIR "/nuno";

// Short: a notify socket's path must fit in 107 bytes.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("nst-" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

std::string error_of(const fs::path& dir, const std::string& unit) {
  try {
    cli::load_service_unit(dir, unit);
  } catch (const cli::UnitError& e) {
    return e.what();
  }
  return "";
}

TEST(UnitFileTest, ReadsOurHalUnitAsAnInstance) {
  const auto unit = cli::load_service_unit(NUNO_BUILD_UNIT_DIR, "nuno-hal@nextage.service");
  EXPECT_EQ(unit.type, cli::ServiceUnit::Type::kNotify);
  EXPECT_EQ(unit.restart, cli::ServiceUnit::Restart::kOnFailure);
  EXPECT_DOUBLE_EQ(unit.watchdog_s, 10);
  EXPECT_DOUBLE_EQ(unit.restart_s, 1);
  EXPECT_EQ(unit.state_directory, "nuno/nextage");
  EXPECT_EQ(unit.description, "nuno HAL of robot nextage (driver on DDS topics)");
  ASSERT_EQ(unit.environment.size(), 1u);
  EXPECT_EQ(unit.environment[0].first, "NUNO_CONFIG_DIR");
  EXPECT_EQ(fs::path(unit.environment[0].second).filename(), "nextage");
  const auto argv = cli::expand_command(unit, {{"NUNO_CONFIG_DIR", "/profiles/sim"}});
  ASSERT_EQ(argv.size(), 5u);
  EXPECT_EQ(argv[0], NUNO_BIN_DIR "/nuno-hal");
  EXPECT_EQ(argv[2], "/profiles/sim/hal.conf");
  EXPECT_EQ(argv[4], "nextage") << "--robot %i";

  const auto target = cli::load_target_unit(NUNO_BUILD_UNIT_DIR, "nuno@nextage.target");
  EXPECT_EQ(target.wants, (std::vector<std::string>{"nuno-hal@nextage.service", "nuno-perception@nextage.service",
                                                    "nuno-skills@nextage.service"}));
  const auto skills = cli::load_service_unit(NUNO_BUILD_UNIT_DIR, "nuno-skills@nextage.service");
  EXPECT_EQ(skills.after, std::vector<std::string>{"nuno-hal@nextage.service"});
  // The learner: not in the target; a setting to fix (exit 2) is not restarted.
  const auto learner = cli::load_service_unit(NUNO_BUILD_UNIT_DIR, "nuno-learner@nextage.service");
  EXPECT_EQ(learner.restart_prevent_exit_status, std::set<int>{2});
  EXPECT_EQ(learner.after.size(), 3u);
  EXPECT_NE(std::find(learner.exec_start.begin(), learner.exec_start.end(), "nextage"), learner.exec_start.end());
}

TEST(UnitFileTest, ABadUnitNamesTheFileLineAndKey) {
  const fs::path dir = fresh_dir("bad-units");
  write(dir / "a.service", "[Unit]\nDescription=a\n\n[Service]\nExecStart=/bin/true\nUser=robot\n");
  EXPECT_NE(error_of(dir, "a.service").find("a.service:6: User=: nuno up does not honour"), std::string::npos)
      << error_of(dir, "a.service");
  write(dir / "b.service", "[Service]\nExecStart=/bin/true\nRestart=on-abnormal\n");
  EXPECT_NE(error_of(dir, "b.service").find("b.service:3: Restart=: 'on-abnormal'"), std::string::npos);
  write(dir / "c.service", "[Service]\nExecStart=/bin/echo %q\n");
  EXPECT_NE(error_of(dir, "c.service").find("c.service:2: ExecStart=: specifier %q"), std::string::npos);
  write(dir / "d.service", "[Service]\nType=notify\n");
  EXPECT_NE(error_of(dir, "d.service").find("has no ExecStart="), std::string::npos);
  write(dir / "e.service", "[Service]\nExecStart=/bin/true\nExecStart=/bin/false\n");
  EXPECT_NE(error_of(dir, "e.service").find("e.service:3: ExecStart=: a second ExecStart="), std::string::npos);
  write(dir / "f.service", "[Service]\nExecStart=/bin/true\nRestartSec=5 parsecs\n");
  EXPECT_NE(error_of(dir, "f.service").find("f.service:3: RestartSec=: '5 parsecs': unknown time unit"),
            std::string::npos)
      << error_of(dir, "f.service");
  write(dir / "g.service", "[Service]\nExecStart=/bin/echo \"not closed\n");
  EXPECT_NE(error_of(dir, "g.service").find("quote is not closed"), std::string::npos);
  write(dir / "i.service", "[Service]\nExecStart=/bin/true\nRestartPreventExitStatus=2 SIGKILL\n");
  EXPECT_NE(error_of(dir, "i.service").find("i.service:3: RestartPreventExitStatus=: 'SIGKILL' is not an exit code"),
            std::string::npos)
      << error_of(dir, "i.service");
  write(dir / "j.service", "[Service]\nExecStart=/bin/true\nStateDirectory=../etc\n");
  EXPECT_NE(error_of(dir, "j.service").find("j.service:3: StateDirectory=: '../etc': StateDirectory= is a relative"),
            std::string::npos)
      << error_of(dir, "j.service");
  write(dir / "h.service", "[Servcie]\nExecStart=/bin/true\n");
  EXPECT_NE(error_of(dir, "h.service").find("h.service:2: [Servcie] is not a section"), std::string::npos);
  EXPECT_NE(error_of(dir, "x@y.service").find("no such unit"), std::string::npos);
}

TEST(UnitFileTest, TimeSpansAndVariablesAsSystemdReadsThem) {
  EXPECT_DOUBLE_EQ(cli::parse_time_span_s("90"), 90);
  EXPECT_DOUBLE_EQ(cli::parse_time_span_s("500ms"), 0.5);
  EXPECT_DOUBLE_EQ(cli::parse_time_span_s("1min 30s"), 90);
  EXPECT_TRUE(std::isinf(cli::parse_time_span_s("infinity")));
  EXPECT_THROW(cli::parse_time_span_s("soon"), std::invalid_argument);

  const fs::path dir = fresh_dir("variables");
  write(dir / "v.service",
        "[Service]\nEnvironment=\"GREETING=hello world\" ARGS=\"-a -b\"\n"
        "ExecStart=/bin/echo ${GREETING} $ARGS x${UNSET}y \"two words\" $$HOME 100%%\n");
  const auto unit = cli::load_service_unit(dir, "v.service");
  std::map<std::string, std::string> env(unit.environment.begin(), unit.environment.end());
  EXPECT_EQ(cli::expand_command(unit, env), (std::vector<std::string>{"/bin/echo", "hello world", "-a", "-b", "xy",
                                                                      "two words", "$HOME", "100%"}));
}

/// A stack of shell services under nuno up: a unit folder with nuno@t.target, a profile folder,
/// a state folder of its own.
class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int count = 0;
    const std::string name = std::to_string(++count);
    units_ = fresh_dir(name + "/units");
    profile_ = fresh_dir(name + "/profile");
    run_ = fresh_dir(name + "/run");
  }
  void TearDown() override { nuno({"down"}); }

  void unit(const std::string& name, const std::string& service_section) {
    write(units_ / name, "[Unit]\nDescription=" + name + "\n\n[Service]\n" + service_section);
  }
  void target(const std::string& wants) { write(units_ / "nuno@t.target", "[Unit]\nWants=" + wants + "\n"); }

  testing::RunResult nuno(std::vector<std::string> args) {
    args.insert(args.begin(), {"--robot", "t"});
    return testing::run(kNuno, args, {{"NUNO_UNIT_DIR", units_.string()}, {"NUNO_RUN_DIR", run_.string()}}, 60s);
  }
  cli::StackState state() {
    cli::StackState s;
    cli::read_stack_state(run_ / "t", s);
    return s;
  }
  /// Waits until `unit` is in `wanted` with at least `restarts` restarts; its status then.
  std::optional<cli::UnitStatus> wait_for(const std::string& unit, const std::string& wanted, int restarts,
                                          std::chrono::seconds timeout = 20s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      for (const auto& u : state().units)
        if (u.unit == unit && u.state == wanted && u.restarts >= restarts) return u;
      std::this_thread::sleep_for(50ms);
    }
    return std::nullopt;
  }

  fs::path units_, profile_, run_;
};

// A notify service: says READY=1 (from a child, which nuno up, like NotifyAccess=all, accepts).
constexpr const char* kReadySleeper =
    "Type=notify\nExecStart=/bin/sh -c \"systemd-notify --ready; exec sleep 600\"\nRestart=on-failure\nRestartSec=0.2\n";

TEST_F(SupervisorTest, UpWaitsForReadinessAndAKilledServiceIsRestarted) {
  unit("a@.service", kReadySleeper);
  write(units_ / "b@.service", "[Unit]\nAfter=a@t.service\n[Service]\n" + std::string(kReadySleeper));
  target("a@t.service b@t.service");
  const auto up = nuno({"up", profile_.string()});
  ASSERT_EQ(up.exit_code, 0) << up.out << up.err;
  EXPECT_NE(up.out.find("a@t.service"), std::string::npos) << up.out;
  EXPECT_NE(up.out.find("up in"), std::string::npos) << up.out;
  auto before = state();
  ASSERT_EQ(before.units.size(), 2u);
  EXPECT_EQ(before.units[0].state, "active");
  EXPECT_EQ(before.units[1].state, "active");
  // b comes after a: it started once a was ready.
  EXPECT_LE(before.units[0].since_ms, before.units[1].since_ms);

  const auto again = nuno({"up", profile_.string()});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("already up"), std::string::npos) << again.err;

  const int a_pid = before.units[0].pid;
  ASSERT_EQ(kill(a_pid, SIGKILL), 0);
  const auto restarted = wait_for("a@t.service", "active", 1);
  ASSERT_TRUE(restarted) << nuno({"status", "--no-topics"}).out;
  EXPECT_NE(restarted->pid, a_pid);
  EXPECT_EQ(state().units[1].pid, before.units[1].pid) << "the other service kept running";

  const auto status = nuno({"status", "--no-topics"});
  EXPECT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("a@t.service"), std::string::npos);

  const auto down = nuno({"down"});
  EXPECT_EQ(down.exit_code, 0) << down.out << down.err;
  EXPECT_NE(kill(restarted->pid, 0), 0) << "a's process still runs after nuno down";
  EXPECT_NE(kill(before.units[1].pid, 0), 0) << "b's process still runs after nuno down";
  EXPECT_EQ(nuno({"status", "--no-topics"}).exit_code, 3);
}

TEST_F(SupervisorTest, AServiceThatStopsPingingTheWatchdogIsRestarted) {
  unit("w@.service", std::string(kReadySleeper) + "WatchdogSec=1\nTimeoutStopSec=2\n");
  target("w@t.service");
  ASSERT_EQ(nuno({"up", profile_.string()}).exit_code, 0);
  const auto restarted = wait_for("w@t.service", "active", 1, 30s);
  ASSERT_TRUE(restarted) << nuno({"status", "--no-topics"}).out;
  std::ifstream log(restarted->log);
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("watchdog: no WATCHDOG=1 within WatchdogSec=; killed by SIGABRT"), std::string::npos) << text;
}

TEST_F(SupervisorTest, AServiceThatFailsToStartStopsTheRestAndShowsItsLog) {
  unit("ok@.service", kReadySleeper);
  write(units_ / "bad@.service",
        "[Unit]\nAfter=ok@t.service\n[Service]\nType=notify\nExecStart=/bin/sh -c \"echo no config here >&2; exit 1\"\n"
        "Restart=on-failure\n");
  target("ok@t.service bad@t.service");
  const auto up = nuno({"up", profile_.string()});
  EXPECT_EQ(up.exit_code, 1);
  EXPECT_NE(up.err.find("bad@t.service did not come up: exited with code 1"), std::string::npos) << up.err;
  EXPECT_NE(up.err.find("no config here"), std::string::npos) << up.err;
  EXPECT_EQ(nuno({"status", "--no-topics"}).exit_code, 3) << "nothing stays half up";
}

TEST_F(SupervisorTest, WithStartsAUnitOutsideTheTargetAndRestartPreventExitStatusHolds) {
  unit("ok@.service", kReadySleeper);
  target("ok@t.service");
  // A job that fails with the exit code its unit says a restart cannot mend.
  unit("nuno-job@.service",
       "Type=notify\nExecStart=/bin/sh -c \"systemd-notify --ready; sleep 2; exit 2\"\nRestart=on-failure\n"
       "RestartSec=0.2\nRestartPreventExitStatus=2\n");
  const auto up = nuno({"up", profile_.string(), "--with", "job"});
  ASSERT_EQ(up.exit_code, 0) << up.out << up.err;
  EXPECT_NE(up.out.find("1 units of nuno@t.target and 1 more"), std::string::npos) << up.out;
  const auto failed = wait_for("nuno-job@t.service", "failed", 0);
  ASSERT_TRUE(failed) << nuno({"status", "--no-topics"}).out;
  EXPECT_EQ(failed->restarts, 0);
  EXPECT_EQ(failed->detail, "exited with code 2");
  EXPECT_EQ(nuno({"down"}).exit_code, 0);

  const auto unknown = nuno({"up", profile_.string(), "--with", "nothing"});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.err.find("--with nothing: there is no unit nuno-nothing@t.service"), std::string::npos) << unknown.err;
}

TEST_F(SupervisorTest, UpRefusesAProfileOrUnitItCannotRun) {
  const auto no_profile = nuno({"up", "no-such-profile"});
  EXPECT_EQ(no_profile.exit_code, 1);
  EXPECT_NE(no_profile.err.find("no profile 'no-such-profile'"), std::string::npos) << no_profile.err;
  EXPECT_NE(no_profile.err.find("sim"), std::string::npos) << "lists the profiles there are: " << no_profile.err;

  unit("x@.service", "ExecStart=/no/such/program\n");
  target("x@t.service");
  const auto no_program = nuno({"up", profile_.string()});
  EXPECT_EQ(no_program.exit_code, 1);
  EXPECT_NE(no_program.err.find("/no/such/program is not an executable"), std::string::npos) << no_program.err;

  unit("x@.service", "ExecStart=/bin/true --config ${NUNO_CONFIG_DIR}/x.conf\n");
  const auto no_config = nuno({"up", profile_.string()});
  EXPECT_EQ(no_config.exit_code, 1);
  EXPECT_NE(no_config.err.find("has no x.conf"), std::string::npos) << no_config.err;
  EXPECT_EQ(nuno({"status", "--no-topics"}).exit_code, 3);
}

}  // namespace
}  // namespace nuno
