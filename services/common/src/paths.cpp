#include "nuno/common/paths.hpp"

#include <cstdlib>
#include <system_error>

namespace nuno::common {

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::current_path() : exe.parent_path();
}

std::filesystem::path deploy_dir() {
  if (const char* env = std::getenv("NUNO_DEPLOY_DIR"); env && *env) return env;
  const auto installed = executable_dir().parent_path() / "share" / "nuno";
  if (std::filesystem::exists(installed / "urdf")) return installed;
  return NUNO_SOURCE_DEPLOY_DIR;
}

std::filesystem::path deploy_path(const std::string& relative) { return deploy_dir() / relative; }

}  // namespace nuno::common
