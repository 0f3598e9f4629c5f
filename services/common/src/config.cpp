#include "nuno/common/config.hpp"
#include "nuno/hal/text.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace nuno::common {
namespace {

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

using hal::text::join;

}  // namespace

ConfigSection::Entry* ConfigSection::find(const std::string& key) {
  for (auto& entry : entries_)
    if (entry.key == key) return &entry;
  return nullptr;
}

void ConfigSection::fail(const Entry& entry, const std::string& problem) const {
  throw ConfigError(entry.source + ": [" + name_ + "] key '" + entry.key + "': " + problem);
}

std::optional<std::string> ConfigSection::take(const std::string& key) {
  Entry* entry = find(key);
  if (!entry) return std::nullopt;
  entry->taken = true;
  return entry->value;
}

std::string ConfigSection::take_string(const std::string& key, const std::string& fallback) {
  return take(key).value_or(fallback);
}

std::string ConfigSection::take_name(const std::string& key, const std::string& fallback) {
  Entry* entry = find(key);
  if (!entry) return fallback;
  entry->taken = true;
  if (entry->value.empty() || entry->value.find_first_of("/ \t") != std::string::npos)
    fail(*entry, "'" + entry->value + "' must be one name without '/' or spaces (fix: e.g. " + key + " = " + fallback +
                     ")");
  return entry->value;
}

double ConfigSection::take_double(const std::string& key, double fallback, double min, double max) {
  Entry* entry = find(key);
  if (!entry) return fallback;
  entry->taken = true;
  double value = 0;
  const char* begin = entry->value.data();
  const char* end = begin + entry->value.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value))
    fail(*entry, "'" + entry->value + "' is not a number (fix: write e.g. " + key + " = " + config_number(fallback) + ")");
  if (value < min || value > max)
    fail(*entry, entry->value + " is outside [" + config_number(min) + ", " + config_number(max) +
                     "] (fix: choose a value in that range)");
  return value;
}

std::int64_t ConfigSection::take_int(const std::string& key, std::int64_t fallback, std::int64_t min,
                                     std::int64_t max) {
  Entry* entry = find(key);
  if (!entry) return fallback;
  entry->taken = true;
  std::int64_t value = 0;
  const char* begin = entry->value.data();
  const char* end = begin + entry->value.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end)
    fail(*entry, "'" + entry->value + "' is not a whole number (fix: write e.g. " + key + " = " +
                     std::to_string(fallback) + ")");
  if (value < min || value > max)
    fail(*entry, entry->value + " is outside [" + std::to_string(min) + ", " + std::to_string(max) +
                     "] (fix: choose a value in that range)");
  return value;
}

bool ConfigSection::take_bool(const std::string& key, bool fallback) {
  Entry* entry = find(key);
  if (!entry) return fallback;
  entry->taken = true;
  std::string v = entry->value;
  std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return std::tolower(c); });
  if (v == "true" || v == "yes" || v == "on" || v == "1") return true;
  if (v == "false" || v == "no" || v == "off" || v == "0") return false;
  fail(*entry, "'" + entry->value + "' is not a boolean (fix: write true or false)");
}

std::string ConfigSection::take_choice(const std::string& key, const std::string& fallback,
                                       const std::vector<std::string>& allowed) {
  Entry* entry = find(key);
  if (!entry) return fallback;
  entry->taken = true;
  if (std::find(allowed.begin(), allowed.end(), entry->value) == allowed.end())
    fail(*entry, "'" + entry->value + "' is not one of: " + join(allowed));
  return entry->value;
}

hal::DriverConfig ConfigSection::take_rest_as_driver_config() {
  hal::DriverConfig config;
  for (auto& entry : entries_) {
    if (entry.taken) continue;
    entry.taken = true;
    config.entries.push_back({entry.key, {entry.value, entry.source}});
  }
  return config;
}

void ConfigSection::finish() const {
  for (const auto& entry : entries_) {
    if (entry.taken) continue;
    fail(entry, "unknown key (fix: remove it or correct its spelling; see docs/configuration.md)");
  }
}

ConfigFile ConfigFile::load(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    throw ConfigError(path.string() + ": cannot read the config file (" + std::strerror(errno) +
                      "; fix: pass an existing file with --config)");
  std::stringstream text;
  text << in.rdbuf();
  ConfigFile file = parse(text.str(), path.string());
  file.path_ = path;
  return file;
}

ConfigFile ConfigFile::parse(const std::string& text, const std::string& file_name) {
  ConfigFile file;
  file.file_name_ = file_name;
  std::istringstream in(text);
  std::string raw;
  int line_number = 0;
  ConfigSection* current = nullptr;
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string where = file_name + ":" + std::to_string(line_number);
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line.front() == '[') {
      if (line.back() != ']' || line.size() < 3)
        throw ConfigError(where + ": '" + line + "' is not a section header (fix: write [name])");
      const std::string name = trim(line.substr(1, line.size() - 2));
      if (file.has_section(name))
        throw ConfigError(where + ": section [" + name + "] appears twice (fix: merge them)");
      file.sections_.emplace_back(name, where);
      current = &file.sections_.back();
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      throw ConfigError(where + ": '" + line + "' is not 'key = value' (fix: add '=' or a '#' to comment it out)");
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (key.empty()) throw ConfigError(where + ": a value without a key (fix: write key = value)");
    if (!current)
      throw ConfigError(where + ": key '" + key + "' before any [section] (fix: put it under a section such as [hal])");
    for (const auto& entry : current->entries())
      if (entry.key == key)
        throw ConfigError(where + ": key '" + key + "' is already set at " + entry.source +
                          " (fix: keep one of them)");
    current->add({key, value, where, false});
  }
  return file;
}

ConfigSection& ConfigFile::section(const std::string& name) {
  for (auto& section : sections_)
    if (section.name() == name) return section;
  sections_.emplace_back(name, file_name_);
  return sections_.back();
}

bool ConfigFile::has_section(const std::string& name) const {
  return std::any_of(sections_.begin(), sections_.end(),
                     [&](const ConfigSection& s) { return s.name() == name; });
}

void ConfigFile::check_sections(const std::vector<std::string>& known) const {
  for (const auto& section : sections_) {
    if (std::find(known.begin(), known.end(), section.name()) != known.end()) continue;
    throw ConfigError(section.source() + ": unknown section [" + section.name() + "] (fix: use one of: " +
                      join(known) + ")");
  }
}

std::string config_number(double value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  return std::string(text, end);
}

}  // namespace nuno::common
