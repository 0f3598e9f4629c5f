// nuno topic list|echo|hz|info: ros2 topic's look at the DDS domain, for any DDS program's
// topics. Discovery tells names, types and QoS; echo and hz read raw bytes (raw_type.hpp)
// with QoS matched to the writer, and echo decodes the types of idl/ (topic_printers.hpp).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cli.hpp"
#include "discovery.hpp"
#include "nuno/common/dds.hpp"
#include "nuno/common/topics.hpp"
#include "raw_type.hpp"
#include "topic_printers.hpp"
#include "nuno/hal/text.hpp"

namespace nuno::cli {
namespace {

using SteadyClock = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace topics = common::topics;

struct ListOptions {
  bool show_types = false;
  // Discovery has no end: we listen this long, then answer. Now and then Fast DDS takes up
  // to 3 s to discover a participant; scripts that must see everything pass --wait 3.5.
  double wait_s = 1.5;
};

struct EchoOptions {
  std::string topic;
  // Fast DDS now and then discovers a participant only at its next periodic announcement,
  // up to 3 s later; waiting ends as soon as a publisher is seen.
  double wait_s = 5.0;
  bool once = false;
  std::size_t count = 0;   // 0: until Ctrl-C
  double timeout_s = 0.0;  // 0: none
  PrintOptions print;
};

struct HzOptions {
  std::string topic;
  double wait_s = 5.0;  // as EchoOptions::wait_s
  std::size_t window = 100;  // samples
  double duration_s = 0.0;   // 0: until Ctrl-C
};

struct InfoOptions {
  std::string topic;
  bool verbose = false;
  double wait_s = 5.0;  // ends 0.5 s after the topic is first seen
};

/// Our participant on the domain, and what discovery tells it.
struct Session {
  explicit Session(const Context& context)
      : node("nuno-cli", context.domain_id, common::default_qos_profiles_path(), &discovery) {
    discovery.ignore_participant(node.participant().guid().guidPrefix);
  }
  Discovery discovery;  // before node: it must outlive the participant
  common::DdsNode node;
};

std::chrono::milliseconds to_ms(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::llround(seconds * 1000.0)));
}

/// Sleeps until `done()` or `seconds` have passed. False when Ctrl-C came first.
template <typename Done>
bool wait_until(Context& context, double seconds, Done&& done) {
  const auto deadline = SteadyClock::now() + to_ms(seconds);
  while (!done()) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - SteadyClock::now());
    if (left <= 0ms) return true;
    if (context.shutdown->wait(std::min<std::chrono::milliseconds>(50ms, left))) return false;
  }
  return true;
}

/// The DDS names `name` may mean: "rt/..." as is, a ROS name "/a/b" -> "rt/a/b", and a
/// relative name "joint_states" in the robot's namespace, else as a literal DDS name.
std::vector<std::string> candidate_names(const std::string& name, const Context& context) {
  if (name.empty() || name.rfind("rt/", 0) == 0 || name.front() == '/') return {to_dds_topic_name(name)};
  return {topics::ns(context.robot) + name, name};
}

void print_not_found(const std::string& name, const Context& context, double wait_s) {
  std::fprintf(stderr,
               "nuno: no publisher or subscription on topic %s seen on DDS domain %u within %.1f s.\n"
               "  Check: is nuno-hal (or the program that publishes it) running? Does ROS_DOMAIN_ID/--domain\n"
               "  match its domain? `nuno topic list` shows the topics there are; --wait waits longer.\n",
               name.c_str(), context.domain_id, wait_s);
}

/// Waits for `name` to show up (with a writer when `need_writer`) and returns its DDS
/// name; nullopt when it did not (the error is printed and `exit_code` set) or on Ctrl-C.
/// Once the topic is there it listens `settle_s` longer (within `wait_s`), so that the
/// other endpoints of a participant's burst of announcements are in too.
std::optional<std::string> find_topic(Session& session, Context& context, const std::string& name, double wait_s,
                                      bool need_writer, double settle_s, int& exit_code) {
  const auto candidates = candidate_names(name, context);
  std::optional<std::string> found;
  auto seen = [&](bool writer_needed) {
    for (const auto& candidate : candidates)
      if (writer_needed ? session.discovery.has_writer(candidate) : session.discovery.has_topic(candidate)) {
        found = candidate;
        return true;
      }
    return false;
  };
  exit_code = 0;
  std::optional<SteadyClock::time_point> first_seen;
  const auto settled = [&] {
    if (!seen(need_writer)) return false;
    if (!first_seen) first_seen = SteadyClock::now();
    return SteadyClock::now() - *first_seen >= to_ms(settle_s);
  };
  if (!wait_until(context, wait_s, settled)) return std::nullopt;
  if (seen(need_writer)) return found;
  exit_code = 1;
  if (need_writer && seen(false)) {
    std::fprintf(stderr,
                 "nuno: topic %s has subscriptions but no publisher on DDS domain %u (waited %.1f s).\n"
                 "  Check: is the program that publishes it running? --wait waits longer.\n",
                 found->c_str(), context.domain_id, wait_s);
    return std::nullopt;
  }
  print_not_found(candidates.front(), context, wait_s);
  return std::nullopt;
}

std::vector<EndpointInfo> writers_on(const Session& session, const std::string& topic) {
  std::vector<EndpointInfo> writers;
  for (auto& endpoint : session.discovery.endpoints_on(topic))
    if (endpoint.is_writer) writers.push_back(std::move(endpoint));
  return writers;
}

/// The reader profile that matches every writer and keeps what they offer: a best-effort
/// writer needs a best-effort reader; reliable transient-local writers (robot_description,
/// camera_info) are read "latched" so that their last sample reaches us too.
const char* reader_profile(const std::vector<EndpointInfo>& writers) {
  bool all_reliable = true, all_transient_local = true;
  for (const auto& writer : writers) {
    all_reliable = all_reliable && writer.reliable;
    all_transient_local = all_transient_local && writer.transient_local;
  }
  if (!all_reliable) return topics::kSensorData;
  return all_transient_local ? topics::kLatched : topics::kCommand;
}

/// The writers' type; a warning when they disagree (only the first one's is read).
std::string writers_type(const std::vector<EndpointInfo>& writers, const std::string& topic) {
  const std::string& type = writers.front().type_name;
  for (const auto& writer : writers)
    if (writer.type_name != type)
      std::fprintf(stderr, "nuno: warning: %s has writers of types %s and %s; reading %s\n", topic.c_str(),
                   type.c_str(), writer.type_name.c_str(), type.c_str());
  return type;
}

void write_stdout(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);  // a sample at a time, so that pipes and `head` see it when it comes
}

// ---- list ------------------------------------------------------------------------------

int run_list(Context& context, const ListOptions& options) {
  Session session(context);
  if (!wait_until(context, options.wait_s, [] { return false; })) return 0;
  std::map<std::string, std::set<std::string>> types_by_topic;
  for (const auto& endpoint : session.discovery.endpoints())
    types_by_topic[endpoint.topic_name].insert(ros_type_name(endpoint.type_name));
  std::string out;
  for (const auto& [topic, types] : types_by_topic) {
    out += topic;
    if (options.show_types) {
      out += " [";
      bool first = true;
      for (const auto& type : types) {
        out += (first ? "" : ", ") + type;
        first = false;
      }
      out += "]";
    }
    out += '\n';
  }
  write_stdout(out);
  if (types_by_topic.empty())
    std::fprintf(stderr,
                 "nuno: no topics seen on DDS domain %u within %.1f s (is nuno-hal running? ROS_DOMAIN_ID/--domain?)\n",
                 context.domain_id, options.wait_s);
  return 0;
}

// ---- info ------------------------------------------------------------------------------

int run_info(Context& context, const InfoOptions& options) {
  Session session(context);
  int exit_code = 0;
  const auto topic = find_topic(session, context, options.topic, options.wait_s, false, 0.5, exit_code);
  if (!topic) return exit_code;
  const auto endpoints = session.discovery.endpoints_on(*topic);
  std::set<std::string> types;
  for (const auto& endpoint : endpoints) types.insert(ros_type_name(endpoint.type_name));
  const std::string type_list = hal::text::join(types);

  const auto count = [&](bool writers) {
    return std::count_if(endpoints.begin(), endpoints.end(), [&](const auto& e) { return e.is_writer == writers; });
  };
  const auto describe = [&](bool writers) {
    std::string out;
    for (const auto& e : endpoints) {
      if (e.is_writer != writers) continue;
      out += "Participant name: " + (e.participant_name.empty() ? std::string("<unknown>") : e.participant_name) + "\n";
      if (!e.vendor.empty()) out += "Vendor: " + e.vendor + "\n";
      out += "Topic type: " + ros_type_name(e.type_name) + "\n";
      out += std::string("Endpoint type: ") + (writers ? "PUBLISHER" : "SUBSCRIPTION") + "\n";
      out += "GID: " + e.guid + "\n";
      out += "QoS profile:\n";
      out += std::string("  Reliability: ") + (e.reliable ? "RELIABLE" : "BEST_EFFORT") + "\n";
      out += std::string("  Durability: ") + (e.transient_local ? "TRANSIENT_LOCAL" : "VOLATILE") + "\n\n";
    }
    return out;
  };
  // Every publisher-subscription pair, matched or not by the announced QoS (another vendor's
  // refusal is not in Fast DDS's own match count; docs/interop.md).
  const auto name_of = [](const EndpointInfo& e) {
    return (e.participant_name.empty() ? std::string("<unknown>") : e.participant_name) +
           (e.vendor.empty() ? "" : " (" + e.vendor + ")");
  };
  std::size_t pairs = 0, matching = 0;
  std::string incompatible;
  for (const auto& w : endpoints) {
    if (!w.is_writer) continue;
    for (const auto& r : endpoints) {
      if (r.is_writer) continue;
      ++pairs;
      const auto why = incompatibilities(w, r);
      if (why.empty()) {
        ++matching;
        continue;
      }
      incompatible += "  " + name_of(r) + "'s subscription <- " + name_of(w) + "'s publisher: " + hal::text::join(why) + "\n";
    }
  }
  std::string matches = "Matching pairs: " + std::to_string(matching) + " of " + std::to_string(pairs) + "\n";
  if (!incompatible.empty()) matches += "Incompatible:\n" + incompatible;
  std::string out;
  if (!options.verbose) {
    out += "Type: " + type_list + "\n";
    out += "Publisher count: " + std::to_string(count(true)) + "\n";
    out += "Subscription count: " + std::to_string(count(false)) + "\n";
    out += matches;
  } else {
    out += "Type: " + type_list + "\n\n";
    out += "Publisher count: " + std::to_string(count(true)) + "\n\n" + describe(true);
    out += "Subscription count: " + std::to_string(count(false)) + "\n\n" + describe(false);
    out += matches;
  }
  write_stdout(out);
  return 0;
}

// ---- echo ------------------------------------------------------------------------------

int run_echo(Context& context, const EchoOptions& options) {
  Session session(context);
  int exit_code = 0;
  const auto topic = find_topic(session, context, options.topic, options.wait_s, true, 0.0, exit_code);
  if (!topic) return exit_code;
  const auto writers = writers_on(session, *topic);
  const std::string type = writers_type(writers, *topic);
  const Decoder decoder = find_decoder(type);
  if (!decoder) {
    const std::string known = hal::text::join(decodable_types(), [](const auto& name) { return ros_type_name(name); });
    std::fprintf(stderr,
                 "nuno: no decoder for type %s (%s) on %s: printing each sample's size only.\n"
                 "  nuno decodes: %s\n",
                 ros_type_name(type).c_str(), type.c_str(), topic->c_str(), known.c_str());
  }
  // A closed pipe (`| head`) should end the loop, not kill us before DDS shuts down.
  std::signal(SIGPIPE, SIG_IGN);
  RawReader reader(session.node, *topic, type, reader_profile(writers), /*keep_payload=*/true, /*queue=*/16);

  const std::size_t wanted = options.once ? 1 : options.count;
  const auto deadline = SteadyClock::now() + to_ms(options.timeout_s);
  std::size_t printed = 0, undecodable = 0;
  bool done = false;
  while (!done) {
    for (auto& sample : reader.drain()) {
      std::string yaml;
      if (!decoder) {
        yaml = "type: " + type + "\nserialized_size: " + std::to_string(sample.size_bytes) + "\n";
      } else if (!decoder(sample.bytes, options.print, yaml)) {
        if (undecodable++ < 3)
          std::fprintf(stderr, "nuno: a %zu-byte sample on %s does not decode as %s (a different layout?)\n",
                       sample.size_bytes, topic->c_str(), ros_type_name(type).c_str());
        continue;
      }
      write_stdout(yaml + "---\n");
      if (std::ferror(stdout)) return 0;  // the reader of our output went away
      if (++printed == wanted) {
        done = true;
        break;
      }
    }
    if (done) break;
    if (options.timeout_s > 0 && SteadyClock::now() >= deadline) break;
    if (context.shutdown->wait(20ms)) break;
  }
  if (reader.dropped() > 0)
    std::fprintf(stderr, "nuno: %llu samples skipped: printing could not keep up with %s\n",
                 static_cast<unsigned long long>(reader.dropped()), topic->c_str());
  if (printed == 0 && options.timeout_s > 0 && !context.shutdown->received()) {
    std::fprintf(stderr, "nuno: no sample on %s within %.1f s (a publisher is there: %zu matched)\n",
                 topic->c_str(), options.timeout_s, static_cast<std::size_t>(reader.matched_writers()));
    return 1;
  }
  return 0;
}

// ---- hz --------------------------------------------------------------------------------

std::string human_bytes(double bytes) {
  char text[32];
  if (bytes >= 1e6)
    std::snprintf(text, sizeof text, "%.2f MB", bytes / 1e6);
  else if (bytes >= 1e3)
    std::snprintf(text, sizeof text, "%.2f KB", bytes / 1e3);
  else
    std::snprintf(text, sizeof text, "%.0f B", bytes);
  return text;
}

/// The report of `ros2 topic hz` over the arrivals in `window`, plus the data rate.
std::string rate_report(const std::deque<ReceivedSample>& window) {
  const std::size_t n = window.size() - 1;  // intervals
  double sum = 0, min = INFINITY, max = 0, bytes = 0;
  for (std::size_t i = 1; i < window.size(); ++i) {
    const double dt = std::chrono::duration<double>(window[i].arrival - window[i - 1].arrival).count();
    sum += dt;
    min = std::min(min, dt);
    max = std::max(max, dt);
    bytes += static_cast<double>(window[i].size_bytes);
  }
  const double mean = sum / static_cast<double>(n);
  double variance = 0;
  for (std::size_t i = 1; i < window.size(); ++i) {
    const double dt = std::chrono::duration<double>(window[i].arrival - window[i - 1].arrival).count();
    variance += (dt - mean) * (dt - mean);
  }
  const double std_dev = std::sqrt(variance / static_cast<double>(n));
  char text[256];
  std::snprintf(text, sizeof text, "average rate: %.3f\n\tmin: %.3fs max: %.3fs std dev: %.5fs window: %zu\n",
                mean > 0 ? 1.0 / mean : 0.0, min, max, std_dev, window.size());
  std::string out = text;
  out += "\tbytes/s: " + human_bytes(sum > 0 ? bytes / sum : 0.0) + "/s  mean message: " +
         human_bytes(bytes / static_cast<double>(n)) + "\n";
  return out;
}

int run_hz(Context& context, const HzOptions& options) {
  Session session(context);
  int exit_code = 0;
  const auto topic = find_topic(session, context, options.topic, options.wait_s, true, 0.0, exit_code);
  if (!topic) return exit_code;
  const auto writers = writers_on(session, *topic);
  const std::string type = writers_type(writers, *topic);
  // Only arrival times and sizes are kept, so a deep queue costs little.
  RawReader reader(session.node, *topic, type, reader_profile(writers), /*keep_payload=*/false, /*queue=*/1 << 16);

  const auto start = SteadyClock::now();
  const auto end = start + to_ms(options.duration_s);
  auto next_report = start + 1s;
  std::deque<ReceivedSample> window;
  std::size_t new_samples = 0, total = 0;
  const auto report = [&] {
    if (new_samples == 0)
      write_stdout("no new messages\n");
    else if (window.size() >= 2)
      write_stdout(rate_report(window));
    new_samples = 0;
  };
  while (true) {
    for (auto& sample : reader.drain()) {
      window.push_back(std::move(sample));
      if (window.size() > options.window) window.pop_front();
      ++new_samples;
      ++total;
    }
    const auto now = SteadyClock::now();
    if (options.duration_s > 0 && now >= end) {
      if (new_samples > 0) report();
      break;
    }
    if (now >= next_report) {
      report();
      next_report += 1s;
    }
    if (context.shutdown->wait(20ms)) break;
  }
  if (total == 0)
    std::fprintf(stderr, "nuno: no messages on %s (%d publisher(s) matched)\n", topic->c_str(),
                 reader.matched_writers());
  return 0;
}

/// Runs a command, turning what it throws into a message and exit code 1: nothing may
/// leave a CLI11 callback.
template <typename Run>
void guarded(Context& context, Run&& run) {
  try {
    context.exit_code = run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nuno: %s\n", e.what());
    context.exit_code = 1;
  }
}

}  // namespace

void add_topic_commands(CLI::App& app, Context& context) {
  auto* topic = app.add_subcommand("topic", "look at DDS topics, as `ros2 topic` does");
  topic->require_subcommand(1);
  const std::string name_help =
      "topic: a DDS name (rt/nextage/joint_states), a ROS name (/nextage/joint_states) or a name in the "
      "robot namespace (joint_states)";

  auto list_options = std::make_shared<ListOptions>();
  auto* list = topic->add_subcommand("list", "the topics of every publisher and subscription on the domain");
  list->add_flag("-t,--show-types", list_options->show_types, "add each topic's type, [pkg/msg/Type]");
  list->add_option("--wait", list_options->wait_s,
                   "seconds to listen for discovery (a participant may take up to ~3 s to show up)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  list->callback([&context, list_options] { guarded(context, [&] { return run_list(context, *list_options); }); });

  auto echo_options = std::make_shared<EchoOptions>();
  auto* echo = topic->add_subcommand("echo", "print a topic's samples as YAML");
  echo->add_option("topic", echo_options->topic, name_help)->required();
  echo->add_flag("--once", echo_options->once, "print one sample, then exit");
  echo->add_option("--count", echo_options->count, "print this many samples, then exit (0: until Ctrl-C)")
      ->capture_default_str();
  echo->add_option("--timeout", echo_options->timeout_s,
                   "stop after this many seconds; exit 1 if no sample came (0: no limit)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  echo->add_option("--wait", echo_options->wait_s, "seconds to wait for a publisher to appear")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  echo->add_flag("--no-arr", echo_options->print.no_arr, "do not print arrays and sequences, only their sizes");
  echo->add_option("--max-items", echo_options->print.max_items, "items of an array printed (0: all)")
      ->capture_default_str();
  echo->add_flag("--full", echo_options->print.full, "print multi-line strings (the URDF) in full");
  echo->callback([&context, echo_options] { guarded(context, [&] { return run_echo(context, *echo_options); }); });

  auto hz_options = std::make_shared<HzOptions>();
  auto* hz = topic->add_subcommand("hz", "print a topic's publishing rate once a second");
  hz->add_option("topic", hz_options->topic, name_help)->required();
  hz->add_option("-w,--window", hz_options->window, "samples in the sliding window")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{2}, std::size_t{1000000}));
  hz->add_option("--duration", hz_options->duration_s, "stop after this many seconds (0: until Ctrl-C)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  hz->add_option("--wait", hz_options->wait_s, "seconds to wait for a publisher to appear")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  hz->callback([&context, hz_options] { guarded(context, [&] { return run_hz(context, *hz_options); }); });

  auto info_options = std::make_shared<InfoOptions>();
  auto* info = topic->add_subcommand("info", "a topic's type and its publishers and subscriptions");
  info->add_option("topic", info_options->topic, name_help)->required();
  info->add_flag("-v,--verbose", info_options->verbose, "each endpoint: participant, GUID, reliability, durability");
  info->add_option("--wait", info_options->wait_s, "seconds to wait for the topic to appear")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  info->callback([&context, info_options] { guarded(context, [&] { return run_info(context, *info_options); }); });
}

}  // namespace nuno::cli
