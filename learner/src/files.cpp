#include "nuno/learner/files.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace nuno::learner {

namespace fs = std::filesystem;

namespace {

// Removes the partial files of `path` that processes no longer running left behind (killed
// while writing it); a running process's are its own business.
void remove_stale_partials(const fs::path& path) {
  const std::string prefix = path.filename().string() + ".partial-";
  std::error_code ec;
  for (fs::directory_iterator it(path.parent_path().empty() ? "." : path.parent_path(), ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string pid_text = name.substr(prefix.size());
    if (pid_text.find_first_not_of("0123456789") != std::string::npos || pid_text.size() > 9) continue;
    const auto pid = static_cast<pid_t>(std::stol(pid_text));
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove(it->path(), ignored);
    }
  }
}

}  // namespace

void write_file_whole(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  const fs::path partial = path.string() + ".partial-" + std::to_string(::getpid());
  std::error_code ignored;
  try {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out)
      throw std::runtime_error("cannot write " + partial.string() +
                               " (fix: check that the folder exists and is writable)");
    write(out);
    out.close();
    if (!out)
      throw std::runtime_error("writing " + partial.string() +
                               " failed (fix: check the disk's free space); " + path.string() + " is unchanged");
  } catch (...) {
    fs::remove(partial, ignored);
    throw;
  }
  std::error_code ec;
  fs::rename(partial, path, ec);
  if (ec) {
    fs::remove(partial, ignored);
    throw std::runtime_error("cannot replace " + path.string() + ": " + ec.message() +
                             " (fix: check that it is not a folder and that its folder is writable)");
  }
  remove_stale_partials(path);
}

void write_file_whole(const fs::path& path, std::string_view bytes) {
  write_file_whole(path, [bytes](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

}  // namespace nuno::learner
