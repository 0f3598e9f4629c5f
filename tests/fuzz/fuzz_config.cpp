// libFuzzer target: any text as a service config (common::ConfigFile) read the way services
// read theirs — every entry asked for as a number, a whole number, a boolean, a name, a choice
// — and as a systemd unit file by nuno up's reader (cli/units.cpp). A ConfigError or UnitError
// is the expected answer to bad input; any other exception, a crash or a sanitizer report is
// a finding. Built and run by tests/fuzz/run_fuzzers.sh.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "nuno/common/config.hpp"
#include "units.hpp"

namespace {

void read_as_service_config(const std::string& text) {
  try {
    auto file = nuno::common::ConfigFile::parse(text, "fuzz.conf");
    std::vector<std::string> names;
    for (const char* name : {"hal", "sim", "perception", "skills", "planner"}) names.push_back(name);
    for (const std::string& name : names) {
      if (!file.has_section(name)) continue;
      auto& section = file.section(name);
      std::vector<std::string> keys;
      for (const auto& entry : section.entries()) keys.push_back(entry.key);
      for (std::size_t k = 0; k < keys.size(); ++k) {
        try {
          switch (k % 5) {
            case 0: section.take_double(keys[k], 1.0, -1e6, 1e6); break;
            case 1: section.take_int(keys[k], 1, -1000, 1000); break;
            case 2: section.take_bool(keys[k], false); break;
            case 3: section.take_name(keys[k], "nextage"); break;
            case 4: section.take_choice(keys[k], "a", {"a", "b"}); break;
          }
        } catch (const nuno::common::ConfigError&) {
        }
      }
      section.finish();
    }
    file.check_sections(names);
  } catch (const nuno::common::ConfigError&) {
  }
}

void read_as_unit(const std::string& text) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("nuno-fuzz-units-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  { std::ofstream(dir / "f@.service", std::ios::trunc) << text; }
  try {
    const auto unit = nuno::cli::load_service_unit(dir, "f@x.service");
    nuno::cli::expand_command(unit, {{"A", "a b"}});
  } catch (const nuno::cli::UnitError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  read_as_service_config(text);
  read_as_unit(text);
  return 0;
}
