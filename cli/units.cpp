#include "units.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace nuno::cli {
namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

struct Assignment {
  std::string section;
  std::string key;
  std::string value;
  std::string where;  // "FILE:LINE"
};

[[noreturn]] void fail(const Assignment& a, const std::string& problem) {
  throw UnitError(a.where + ": " + a.key + "=: " + problem);
}

/// The unit's name parts for its specifiers: "nuno-hal@nextage.service" -> prefix "nuno-hal",
/// instance "nextage".
struct UnitName {
  std::string full;
  std::string prefix;
  std::string instance;
  std::string suffix;  // ".service"
};

UnitName split_name(const std::string& name) {
  UnitName n;
  n.full = name;
  const auto dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0) throw UnitError("'" + name + "': a unit name ends in .service or .target");
  n.suffix = name.substr(dot);
  const std::string stem = name.substr(0, dot);
  const auto at = stem.find('@');
  n.prefix = stem.substr(0, at);
  if (at != std::string::npos) n.instance = stem.substr(at + 1);
  return n;
}

std::string resolve_specifiers(const Assignment& a, const UnitName& n) {
  std::string out;
  for (std::size_t k = 0; k < a.value.size(); ++k) {
    if (a.value[k] != '%') {
      out += a.value[k];
      continue;
    }
    if (++k == a.value.size()) fail(a, "a '%' at the end (write %% for a percent sign)");
    switch (a.value[k]) {
      case '%': out += '%'; break;
      case 'i':
      case 'I': out += n.instance; break;
      case 'n': out += n.full; break;
      case 'N': out += n.full.substr(0, n.full.size() - n.suffix.size()); break;
      case 'p':
      case 'P': out += n.prefix; break;
      default: fail(a, std::string("specifier %") + a.value[k] + " is not one nuno up knows (%i %I %n %N %p %P %%)");
    }
  }
  return out;
}

/// The assignments of `file`, in order, with continuation lines joined.
std::vector<Assignment> read_assignments(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw UnitError(file.string() + ": cannot read the unit file");
  std::vector<Assignment> out;
  std::string section, line, pending;
  int line_number = 0, pending_line = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (pending.empty()) {
      const std::string t = trim(line);
      if (t.empty() || t[0] == '#' || t[0] == ';') continue;
      pending_line = line_number;
    }
    pending += line;
    if (!pending.empty() && pending.back() == '\\') {  // continued on the next line
      pending.back() = ' ';
      continue;
    }
    const std::string t = trim(pending);
    pending.clear();
    const std::string where = file.string() + ":" + std::to_string(pending_line);
    if (t.front() == '[') {
      if (t.back() != ']') throw UnitError(where + ": '" + t + "' is not a [Section] header");
      section = t.substr(1, t.size() - 2);
      continue;
    }
    const auto eq = t.find('=');
    if (eq == std::string::npos || eq == 0)
      throw UnitError(where + ": '" + t + "' is neither a [Section], a Key=value, a comment nor blank");
    if (section.empty()) throw UnitError(where + ": '" + t + "' comes before any [Section]");
    out.push_back({section, trim(t.substr(0, eq)), trim(t.substr(eq + 1)), where});
  }
  if (!pending.empty()) throw UnitError(file.string() + ":" + std::to_string(pending_line) + ": a line continued past the end of the file");
  return out;
}

/// Words as systemd splits them: whitespace between, "double" or 'single' quotes around, a
/// backslash escapes the next character.
std::vector<std::string> split_words(const Assignment& a, const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (c == '\\') {
      if (++k == text.size()) fail(a, "a backslash at the end of the value");
      word += text[k];
      in_word = true;
    } else if (quote) {
      if (c == quote) quote = 0;
      else word += c;
    } else if (c == '"' || c == '\'') {
      quote = c;
      in_word = true;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (quote) fail(a, std::string("a ") + quote + " quote is not closed");
  if (in_word) words.push_back(word);
  return words;
}

double time_span(const Assignment& a) {
  try {
    return parse_time_span_s(a.value);
  } catch (const std::invalid_argument& e) {
    fail(a, e.what());
  }
}

int positive_int(const Assignment& a) {
  std::size_t used = 0;
  int value = 0;
  try {
    value = std::stoi(a.value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != a.value.size() || value < 0) fail(a, "'" + a.value + "' is not a count (0, 1, 2, ...)");
  return value;
}

std::vector<std::string> unit_list(const Assignment& a) {
  auto words = split_words(a, a.value);
  for (const auto& w : words)
    if (w.find('.') == std::string::npos) fail(a, "'" + w + "' is not a unit name (name.service, name.target)");
  return words;
}

// Keys that only matter to systemd itself: accepted, and ignored by nuno up.
const std::set<std::string> kIgnoredUnitKeys{"Documentation", "PartOf", "Before"};
const std::set<std::string> kIgnoredServiceKeys{"NotifyAccess", "KillMode", "SyslogIdentifier"};

fs::path find_unit_file(const fs::path& unit_dir, const UnitName& n) {
  const fs::path exact = unit_dir / n.full;
  if (fs::exists(exact)) return exact;
  if (!n.instance.empty()) {
    const fs::path templ = unit_dir / (n.prefix + "@" + n.suffix);
    if (fs::exists(templ)) return templ;
  }
  throw UnitError(n.full + ": no such unit in " + unit_dir.string() + " (nor its template " + n.prefix + "@" +
                  n.suffix + ")");
}

/// The assignments of unit `name` (which must end in `suffix`) with its specifiers resolved;
/// `file` is where they came from.
std::vector<Assignment> read_unit(const fs::path& unit_dir, const std::string& name, const std::string& suffix,
                                  fs::path& file) {
  const UnitName n = split_name(name);
  if (n.suffix != suffix) throw UnitError("'" + name + "' is not a " + suffix + " unit");
  file = find_unit_file(unit_dir, n);
  auto assignments = read_assignments(file);
  for (Assignment& a : assignments) a.value = resolve_specifiers(a, n);
  return assignments;
}

}  // namespace

double parse_time_span_s(const std::string& text) {
  const std::string t = trim(text);
  if (t == "infinity") return std::numeric_limits<double>::infinity();
  if (t.empty()) throw std::invalid_argument("an empty time span (write 90s, 500ms, 2min)");
  static const std::map<std::string, double> kUnits{{"", 1},       {"us", 1e-6},   {"usec", 1e-6}, {"ms", 1e-3},
                                                     {"msec", 1e-3}, {"s", 1},       {"sec", 1},     {"second", 1},
                                                     {"seconds", 1}, {"m", 60},      {"min", 60},    {"minute", 60},
                                                     {"minutes", 60}, {"h", 3600},   {"hr", 3600},   {"hour", 3600},
                                                     {"hours", 3600}};
  double total = 0;
  std::size_t k = 0;
  while (k < t.size()) {
    while (k < t.size() && std::isspace(static_cast<unsigned char>(t[k]))) ++k;
    const std::size_t number_start = k;
    while (k < t.size() && (std::isdigit(static_cast<unsigned char>(t[k])) || t[k] == '.')) ++k;
    if (k == number_start) throw std::invalid_argument("'" + text + "' is not a time span (write 90s, 500ms, 2min)");
    double number = 0;
    try {
      number = std::stod(t.substr(number_start, k - number_start));
    } catch (const std::exception&) {  // "." alone, or beyond a double
      throw std::invalid_argument("'" + text + "' is not a time span (write 90s, 500ms, 2min)");
    }
    while (k < t.size() && std::isspace(static_cast<unsigned char>(t[k]))) ++k;
    const std::size_t unit_start = k;
    while (k < t.size() && std::isalpha(static_cast<unsigned char>(t[k]))) ++k;
    const auto unit = kUnits.find(t.substr(unit_start, k - unit_start));
    if (unit == kUnits.end())
      throw std::invalid_argument("'" + text + "': unknown time unit '" + t.substr(unit_start, k - unit_start) +
                                  "' (us, ms, s, min, h)");
    total += number * unit->second;
  }
  if (!std::isfinite(total)) throw std::invalid_argument("'" + text + "' is not a finite time span");
  return total;
}

ServiceUnit load_service_unit(const fs::path& unit_dir, const std::string& name) {
  ServiceUnit unit;
  unit.name = name;
  const auto assignments = read_unit(unit_dir, name, ".service", unit.file);
  bool has_exec_start = false;
  for (const Assignment& a : assignments) {
    if (a.section == "Unit") {
      if (a.key == "Description") unit.description = a.value;
      else if (a.key == "After") for (auto& u : unit_list(a)) unit.after.push_back(u);
      else if (a.key == "StartLimitIntervalSec") unit.start_limit_interval_s = time_span(a);
      else if (a.key == "StartLimitBurst") unit.start_limit_burst = positive_int(a);
      else if (kIgnoredUnitKeys.count(a.key) == 0)
        fail(a, "nuno up does not honour this [Unit] key (it knows Description, After, StartLimitIntervalSec, "
                "StartLimitBurst; Documentation, PartOf and Before it ignores)");
    } else if (a.section == "Service") {
      if (a.key == "Type") {
        if (a.value == "simple") unit.type = ServiceUnit::Type::kSimple;
        else if (a.value == "exec") unit.type = ServiceUnit::Type::kExec;
        else if (a.value == "notify") unit.type = ServiceUnit::Type::kNotify;
        else fail(a, "'" + a.value + "': nuno up runs Type=simple, exec or notify");
      } else if (a.key == "Environment") {
        for (const auto& word : split_words(a, a.value)) {
          const auto eq = word.find('=');
          if (eq == std::string::npos || eq == 0) fail(a, "'" + word + "' is not VAR=value");
          unit.environment.emplace_back(word.substr(0, eq), word.substr(eq + 1));
        }
      } else if (a.key == "ExecStart") {
        if (a.value.empty()) {  // an empty assignment resets, as in a drop-in
          unit.exec_start.clear();
          has_exec_start = false;
          continue;
        }
        if (has_exec_start) fail(a, "a second ExecStart= (a service has one command; reset with an empty ExecStart=)");
        if (std::string("-@:+!").find(a.value.front()) != std::string::npos)
          fail(a, std::string("the '") + a.value.front() + "' prefix is not one nuno up honours (remove it)");
        unit.exec_start = split_words(a, a.value);
        has_exec_start = !unit.exec_start.empty();
      } else if (a.key == "Restart") {
        if (a.value == "no") unit.restart = ServiceUnit::Restart::kNo;
        else if (a.value == "on-failure") unit.restart = ServiceUnit::Restart::kOnFailure;
        else if (a.value == "always") unit.restart = ServiceUnit::Restart::kAlways;
        else fail(a, "'" + a.value + "': nuno up knows Restart=no, on-failure and always");
      } else if (a.key == "RestartSec") unit.restart_s = time_span(a);
      else if (a.key == "RestartPreventExitStatus") {
        if (a.value.empty()) unit.restart_prevent_exit_status.clear();  // a reset, as in a drop-in
        for (const auto& word : split_words(a, a.value)) {
          if (word.empty() || word.size() > 3 || word.find_first_not_of("0123456789") != std::string::npos ||
              std::stoi(word) > 255)
            fail(a, "'" + word + "' is not an exit code (0 to 255; nuno up takes no signal names here)");
          unit.restart_prevent_exit_status.insert(std::stoi(word));
        }
      }
      else if (a.key == "TimeoutStartSec") unit.timeout_start_s = time_span(a);
      else if (a.key == "TimeoutStopSec") unit.timeout_stop_s = time_span(a);
      else if (a.key == "TimeoutSec") unit.timeout_start_s = unit.timeout_stop_s = time_span(a);
      else if (a.key == "WatchdogSec") {
        unit.watchdog_s = time_span(a);
        if (std::isinf(unit.watchdog_s)) unit.watchdog_s = 0;
      } else if (a.key == "LimitRTPRIO") {
        const int priority = positive_int(a);
        if (priority > 99) fail(a, "a real-time priority is 0 to 99");
        unit.limit_rtprio = priority;
      } else if (a.key == "StateDirectory") {
        const auto words = split_words(a, a.value);
        if (words.size() != 1) fail(a, "nuno up takes one folder in StateDirectory= (e.g. nuno/%i)");
        const std::filesystem::path dir(words[0]);
        if (dir.is_absolute() || words[0].find("..") != std::string::npos)
          fail(a, "'" + words[0] + "': StateDirectory= is a relative folder without '..' (e.g. nuno/%i)");
        unit.state_directory = words[0];
      } else if (kIgnoredServiceKeys.count(a.key) == 0)
        fail(a, "nuno up does not honour this [Service] key (it knows Type, Environment, ExecStart, Restart, "
                "RestartSec, RestartPreventExitStatus, TimeoutStartSec, TimeoutStopSec, TimeoutSec, WatchdogSec, "
                "LimitRTPRIO, StateDirectory)");
    } else if (a.section != "Install") {  // [Install] matters to systemctl enable only
      throw UnitError(a.where + ": [" + a.section + "] is not a section of a service unit ([Unit], [Service], [Install])");
    }
  }
  if (unit.exec_start.empty()) throw UnitError(unit.file.string() + ": " + name + " has no ExecStart= (the command to run)");
  return unit;
}

TargetUnit load_target_unit(const fs::path& unit_dir, const std::string& name) {
  TargetUnit target;
  target.name = name;
  for (const Assignment& a : read_unit(unit_dir, name, ".target", target.file)) {
    if (a.section == "Unit") {
      if (a.key == "Description") target.description = a.value;
      else if (a.key == "Wants" || a.key == "Requires") for (auto& u : unit_list(a)) target.wants.push_back(u);
      else if (kIgnoredUnitKeys.count(a.key) == 0 && a.key != "After")
        fail(a, "nuno up does not honour this [Unit] key of a target (it knows Description, Wants, Requires)");
    } else if (a.section != "Install") {
      throw UnitError(a.where + ": [" + a.section + "] is not a section of a target unit ([Unit], [Install])");
    }
  }
  if (target.wants.empty()) throw UnitError(target.file.string() + ": " + name + " wants no units (Wants=)");
  return target;
}

std::vector<std::string> expand_command(const ServiceUnit& unit, const std::map<std::string, std::string>& environment) {
  auto value_of = [&](const std::string& var) {
    const auto it = environment.find(var);
    return it == environment.end() ? std::string() : it->second;
  };
  auto is_name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::vector<std::string> argv;
  for (const std::string& word : unit.exec_start) {
    // A whole-word $VAR becomes the variable's words; ${VAR} is replaced in place.
    if (word.size() > 1 && word[0] == '$' && word[1] != '{' && word[1] != '$') {
      std::istringstream words(value_of(word.substr(1)));
      for (std::string w; words >> w;) argv.push_back(w);
      continue;
    }
    std::string out;
    for (std::size_t k = 0; k < word.size(); ++k) {
      if (word[k] == '$' && k + 1 < word.size() && word[k + 1] == '$') {
        out += '$';
        ++k;
      } else if (word[k] == '$' && k + 1 < word.size() && word[k + 1] == '{') {
        const auto close = word.find('}', k + 2);
        if (close == std::string::npos)
          throw UnitError(unit.file.string() + ": ExecStart=: '" + word + "' has a ${ without its }");
        const std::string var = word.substr(k + 2, close - k - 2);
        if (var.empty() || !std::all_of(var.begin(), var.end(), is_name_char))
          throw UnitError(unit.file.string() + ": ExecStart=: '${" + var + "}' is not a variable name");
        out += value_of(var);
        k = close;
      } else {
        out += word[k];
      }
    }
    argv.push_back(out);
  }
  if (argv.empty() || argv[0].empty() || argv[0][0] != '/')
    throw UnitError(unit.file.string() + ": ExecStart=: the program '" + (argv.empty() ? "" : argv[0]) +
                    "' is not an absolute path (nuno up, like a portable unit, needs one)");
  return argv;
}

}  // namespace nuno::cli
