#pragma once
// Service configs in the INI style of systemd's own files:
//
//   # comment
//   [hal]
//   driver = sim
//   joint_states_rate_hz = 200
//
// Every value remembers where it came from, so an unknown key or a bad value is an error
// that names the file, the line, the key and the fix. A service takes the keys it knows
// from each section and then calls finish(), which refuses whatever is left.

#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nuno/hal/driver.hpp"

namespace nuno::common {

/// A config that cannot be used. what() reads "FILE:LINE: key 'k': problem (fix)".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One [section] of a config file: key = value entries in file order.
class ConfigSection {
 public:
  struct Entry {
    std::string key;
    std::string value;
    std::string source;  // "FILE:LINE"
    bool taken = false;
  };

  ConfigSection(std::string name, std::string source) : name_(std::move(name)), source_(std::move(source)) {}
  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }

  /// The value of `key` (marking it used), or nullopt when absent.
  std::optional<std::string> take(const std::string& key);
  std::string take_string(const std::string& key, const std::string& fallback);
  /// One topic-name segment (a robot, a camera): non-empty, without '/' or whitespace.
  std::string take_name(const std::string& key, const std::string& fallback);
  /// `key` parsed as a number in [min, max]; a bad or out-of-range value is a ConfigError.
  double take_double(const std::string& key, double fallback, double min, double max);
  std::int64_t take_int(const std::string& key, std::int64_t fallback, std::int64_t min, std::int64_t max);
  /// true/false, yes/no, on/off, 1/0 (systemd's spellings).
  bool take_bool(const std::string& key, bool fallback);
  /// One of `allowed`.
  std::string take_choice(const std::string& key, const std::string& fallback,
                          const std::vector<std::string>& allowed);

  /// The entries no take_*() asked for, as a driver config (the driver checks them).
  hal::DriverConfig take_rest_as_driver_config();
  /// Throws a ConfigError for the first key that no take_*() asked for.
  void finish() const;

  void add(Entry entry) { entries_.push_back(std::move(entry)); }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  Entry* find(const std::string& key);
  [[noreturn]] void fail(const Entry& entry, const std::string& problem) const;

  std::string name_;
  std::string source_;  // where the [section] header is
  std::vector<Entry> entries_;
};

/// A parsed config file.
class ConfigFile {
 public:
  /// Reads and parses `path`; throws ConfigError naming the file (missing, unreadable,
  /// a line that is neither a section, a key = value, a comment nor blank, a duplicate key).
  static ConfigFile load(const std::filesystem::path& path);
  static ConfigFile parse(const std::string& text, const std::string& file_name);

  const std::filesystem::path& path() const { return path_; }
  /// The named section; an empty one (with no entries) when the file has none.
  ConfigSection& section(const std::string& name);
  bool has_section(const std::string& name) const;
  /// Throws for any section not in `known` (a misspelt [section] would otherwise be ignored).
  void check_sections(const std::vector<std::string>& known) const;

 private:
  std::filesystem::path path_;
  std::string file_name_;
  std::deque<ConfigSection> sections_;  // deque: section() references stay valid
};

/// A number as a config line writes it: the shortest text that reads back as the same
/// double (0.25, 1e+06; not std::to_string's 0.250000, which also drops digits).
std::string config_number(double value);

}  // namespace nuno::common
