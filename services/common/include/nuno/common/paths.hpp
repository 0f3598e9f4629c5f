#pragma once
// Where nuno finds its shipped files (URDF, configs, QoS profiles): next to the installed
// binaries (<prefix>/share/nuno/...) or, when run from a build tree, in the source tree's deploy/.

#include <filesystem>
#include <string>

namespace nuno::common {

/// The deploy folder: $NUNO_DEPLOY_DIR, else <exe>/../share/nuno, else the source tree's deploy/.
std::filesystem::path deploy_dir();
/// deploy_dir() / relative.
std::filesystem::path deploy_path(const std::string& relative);
/// The folder holding this program's binary (to find sibling programs such as nuno-hal).
std::filesystem::path executable_dir();

}  // namespace nuno::common
