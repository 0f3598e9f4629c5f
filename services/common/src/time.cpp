#include "nuno/common/time.hpp"

#include <chrono>

namespace nuno::common {

double wall_time_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace nuno::common
