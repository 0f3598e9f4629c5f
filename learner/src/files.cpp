#include "nuno/learner/files.hpp"

#include <unistd.h>

#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace nuno::learner {

namespace fs = std::filesystem;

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
}

void write_file_whole(const fs::path& path, std::string_view bytes) {
  write_file_whole(path, [bytes](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

}  // namespace nuno::learner
