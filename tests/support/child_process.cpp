#include "child_process.hpp"

#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

namespace nuno::testing {
namespace {

std::filesystem::path fresh_path(const std::string& stem) {
  static int counter = 0;
  return std::filesystem::temp_directory_path() /
         ("nuno-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + "-" + stem);
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

ChildProcess::ChildProcess(const std::string& program, const std::vector<std::string>& args,
                           const std::map<std::string, std::string>& env, const std::string& input)
    : out_path_(fresh_path("stdout")), err_path_(fresh_path("stderr")), in_path_(fresh_path("stdin")) {
  std::ofstream(in_path_) << input;
  pid_ = fork();
  if (pid_ != 0) return;
  sigset_t all;
  sigfillset(&all);
  sigprocmask(SIG_UNBLOCK, &all, nullptr);
  for (const auto& [key, value] : env) setenv(key.c_str(), value.c_str(), 1);
  const int out = open(out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = open(err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int in = open(in_path_.c_str(), O_RDONLY);
  dup2(in, 0);
  dup2(out, 1);
  dup2(err, 2);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  execv(program.c_str(), argv.data());
  _exit(127);
}

ChildProcess::~ChildProcess() {
  stop();
  std::error_code ec;
  std::filesystem::remove(out_path_, ec);
  std::filesystem::remove(err_path_, ec);
  std::filesystem::remove(in_path_, ec);
}

std::optional<int> ChildProcess::wait(std::chrono::milliseconds timeout) {
  if (exit_code_) return exit_code_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  do {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return exit_code_;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (std::chrono::steady_clock::now() < deadline);
  return std::nullopt;
}

bool ChildProcess::running() { return !wait(std::chrono::milliseconds(0)).has_value(); }

int ChildProcess::stop(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  if (!exit_code_) {
    kill(pid_, SIGTERM);
    if (!wait(timeout)) {
      kill(pid_, SIGKILL);
      wait(std::chrono::milliseconds(5000));
    }
  }
  return exit_code_.value_or(-1);
}

std::string ChildProcess::stdout_text() const { return read_file(out_path_); }
std::string ChildProcess::stderr_text() const { return read_file(err_path_); }

RunResult run(const std::string& program, const std::vector<std::string>& args,
              const std::map<std::string, std::string>& env, std::chrono::milliseconds timeout,
              const std::string& input) {
  ChildProcess child(program, args, env, input);
  RunResult result;
  const auto code = child.wait(timeout);
  result.exit_code = code ? *code : child.stop();
  result.out = child.stdout_text();
  result.err = child.stderr_text();
  return result;
}

std::uint32_t test_domain(std::uint32_t offset) {
  const char* base = std::getenv("NUNO_TEST_DOMAIN_BASE");
  return static_cast<std::uint32_t>((base ? std::atoi(base) : 150) + offset) % 233;
}

std::filesystem::path write_temp_file(const std::string& name, const std::string& text) {
  const auto path = fresh_path(name);
  std::ofstream(path) << text;
  return path;
}


std::uint16_t free_loopback_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  const bool ok = fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
                  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0;
  if (fd >= 0) close(fd);
  if (!ok) throw std::runtime_error("no free TCP port on loopback");
  return ntohs(address.sin_port);
}

}  // namespace nuno::testing
