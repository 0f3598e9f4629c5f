#include "nuno/learner/dataset.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nuno/learner/files.hpp"

namespace nuno::learner {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kFormat = "nuno-dataset";
constexpr const char* kInfoFile = "dataset.json";
constexpr const char* kEpisodeFile = "episode.json";
constexpr const char* kPartialPrefix = ".partial-";

std::string number(int value, int width) {
  char text[32];
  std::snprintf(text, sizeof text, "%0*d", width, value);
  return text;
}

fs::path episodes_dir(const fs::path& dir) { return dir / "episodes"; }
fs::path episode_dir(const fs::path& dir, int index) { return episodes_dir(dir) / ("episode-" + number(index, 6)); }
std::string image_name(std::size_t frame) { return "frame-" + number(static_cast<int>(frame), 3) + ".png"; }
std::string observation_name(std::size_t frame) { return "frame-" + number(static_cast<int>(frame), 3) + "-84.png"; }

json read_json(const fs::path& path, const std::string& fix) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + " does not exist or cannot be read; " + fix);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(path.string() + " is not valid JSON (" + e.what() + "); " + fix);
  }
}

// A field of `j`, with an error naming the file and the field.
template <typename T>
T field(const json& j, const char* name, const fs::path& file) {
  if (!j.contains(name)) throw std::runtime_error(file.string() + ": field \"" + name + "\" is missing");
  try {
    return j.at(name).get<T>();
  } catch (const json::exception& e) {
    throw std::runtime_error(file.string() + ": field \"" + name + "\" has the wrong type (" + e.what() + ")");
  }
}

json point_json(const DatasetPoint& p) {
  return {{"u_px", p.u_px}, {"v_px", p.v_px}, {"x_m", p.x_m}, {"y_m", p.y_m}, {"z_m", p.z_m}};
}

DatasetPoint point_from(const json& j, const fs::path& file) {
  return {field<float>(j, "u_px", file), field<float>(j, "v_px", file), field<double>(j, "x_m", file),
          field<double>(j, "y_m", file), field<double>(j, "z_m", file)};
}

json info_json(const DatasetInfo& info) {
  const auto& c = info.camera;
  json actions = info.fold_lines() ? json{{"kind", kFoldLinesKind},
                                          {"count", info.fold_line_count},
                                          {"numbering", "action = the fold line's index in nuno-perception's FoldLines"}}
                                   : json{{"kind", kPickDropKind},
                                          {"pick_count", info.actions.pick_count},
                                          {"drop_count", info.actions.drop_count},
                                          {"count", info.actions.size()},
                                          {"numbering", "action = pick * drop_count + drop"}};
  json j = {{"format", kFormat},
            {"schema_version", info.schema_version},
            {"task", info.task},
            {"actions", actions},
            {"camera",
             {{"width_px", c.width_px},
              {"height_px", c.height_px},
              {"frame_id", c.frame_id},
              {"distortion_model", c.distortion_model},
              {"d", c.d},
              {"k", c.k}}},
            {"observation", {{"width_px", kObservationWidth_px}, {"height_px", kObservationHeight_px}, {"encoding", "rgb8"}}}};
  if (!info.fold_lines()) j["goal_red_share_of_cloth"] = info.goal_red_share_of_cloth;
  return j;
}

void check_info(const DatasetInfo& info, const std::string& what) {
  if (info.task.empty()) throw std::invalid_argument(what + ": task is empty; name the task (handkerchief, shirt, shorts)");
  if (info.action_kind != kPickDropKind && info.action_kind != kFoldLinesKind) {
    throw std::invalid_argument(what + ": actions.kind is \"" + info.action_kind + "\"; it must be \"" + kPickDropKind +
                                "\" or \"" + kFoldLinesKind + "\"");
  }
  if (info.fold_lines() && info.fold_line_count < 1) throw std::invalid_argument(what + ": fold_line_count must be >= 1");
  if (!info.fold_lines() && (info.actions.pick_count < 1 || info.actions.drop_count < 1)) {
    throw std::invalid_argument(what + ": pick_count and drop_count must be >= 1");
  }
  if (info.camera.width_px < 1 || info.camera.height_px < 1) {
    throw std::invalid_argument(what + ": the camera size is unknown; take it from camera_info");
  }
}

// An RGB image as PNG (OpenCV writes BGR).
void write_png(const fs::path& path, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path.string(), bgr)) throw std::runtime_error("cannot write " + path.string());
}

cv::Mat read_png(const fs::path& path) {
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) {
    throw std::runtime_error(path.string() + (fs::exists(path) ? " is not a readable PNG (corrupt?)" : " is missing") +
                             "; run nuno dataset check on the dataset");
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

json points_json(const std::vector<DatasetPoint>& points) {
  json out = json::array();
  for (const auto& p : points) out.push_back(point_json(p));
  return out;
}

json frame_json(const DatasetFrame& f, std::size_t index, bool fold_lines) {
  json picks = points_json(f.picks), drops = points_json(f.drops);
  json j = {{"image", image_name(index)},
          {"observation", observation_name(index)},
          {"stamp_s", f.stamp_s},
          {"joint_state", {{"name", f.joint_names}, {"position_rad", f.joint_positions_rad}}},
          {"picks", picks},
          {"drops", drops},
          {"red_share_of_cloth", f.red_share_of_cloth},
          {"red_share_of_image", f.red_share_of_image},
          {"goal_label", f.goal_label}};
  if (fold_lines) {
    json lines = json::array();
    for (const auto& l : f.fold_lines)
      lines.push_back({{"name", l.name}, {"valid", l.valid}, {"picks", points_json(l.picks)}, {"drops", points_json(l.drops)}});
    j["fold_lines"] = lines;
  }
  return j;
}

json episode_json(int index, const std::string& demonstrator, const std::vector<DatasetFrame>& frames,
                  const std::vector<int>& actions, const DatasetInfo& info) {
  json steps = json::array(), fs_json = json::array();
  for (std::size_t t = 0; t < actions.size(); ++t) {
    const int a = actions[t];
    if (info.fold_lines()) {
      const auto& lines = frames[t].fold_lines;
      steps.push_back({{"action", a}, {"line", a < static_cast<int>(lines.size()) ? lines[a].name : std::string()}});
    } else {
      steps.push_back({{"action", a}, {"pick", info.actions.pick_of(a)}, {"drop", info.actions.drop_of(a)}});
    }
  }
  for (std::size_t i = 0; i < frames.size(); ++i) fs_json.push_back(frame_json(frames[i], i, info.fold_lines()));
  return {{"episode", index}, {"demonstrator", demonstrator}, {"steps", steps}, {"frames", fs_json}};
}

// Frames and actions of an episode.json (without images), checked against the action space.
DatasetEpisode episode_from(const json& j, const fs::path& file, const DatasetInfo& info) {
  const int action_count = info.action_count();
  DatasetEpisode e;
  e.index = field<int>(j, "episode", file);
  e.demonstrator = field<std::string>(j, "demonstrator", file);
  const auto steps = field<json>(j, "steps", file);
  const auto frames = field<json>(j, "frames", file);
  if (!steps.is_array() || !frames.is_array()) throw std::runtime_error(file.string() + ": steps and frames must be arrays");
  for (const auto& s : steps) {
    const int a = field<int>(s, "action", file);
    if (a < 0 || a >= action_count) {
      throw std::runtime_error(file.string() + ": action " + std::to_string(a) + " is outside the dataset's " +
                               std::to_string(action_count) + " actions");
    }
    e.actions.push_back(a);
  }
  if (frames.size() != e.actions.size() + 1) {
    throw std::runtime_error(file.string() + ": " + std::to_string(frames.size()) + " frames for " +
                             std::to_string(e.actions.size()) + " steps; an episode has one frame more than steps");
  }
  for (const auto& f : frames) {
    DatasetFrame frame;
    frame.stamp_s = field<double>(f, "stamp_s", file);
    const auto joints = field<json>(f, "joint_state", file);
    frame.joint_names = field<std::vector<std::string>>(joints, "name", file);
    frame.joint_positions_rad = field<std::vector<double>>(joints, "position_rad", file);
    for (const auto& p : field<json>(f, "picks", file)) frame.picks.push_back(point_from(p, file));
    for (const auto& p : field<json>(f, "drops", file)) frame.drops.push_back(point_from(p, file));
    frame.red_share_of_cloth = field<double>(f, "red_share_of_cloth", file);
    frame.red_share_of_image = field<double>(f, "red_share_of_image", file);
    frame.goal_label = field<bool>(f, "goal_label", file);
    if (info.fold_lines()) {
      for (const auto& l : field<json>(f, "fold_lines", file)) {
        DatasetFoldLine line;
        line.name = field<std::string>(l, "name", file);
        line.valid = field<bool>(l, "valid", file);
        for (const auto& p : field<json>(l, "picks", file)) line.picks.push_back(point_from(p, file));
        for (const auto& p : field<json>(l, "drops", file)) line.drops.push_back(point_from(p, file));
        frame.fold_lines.push_back(std::move(line));
      }
    }
    e.frames.push_back(std::move(frame));
  }
  for (std::size_t i = 0; i + 1 < e.frames.size(); ++i) {
    if (info.fold_lines() ? e.frames[i].fold_lines.empty() : e.frames[i].picks.empty()) {
      throw std::runtime_error(file.string() + ": frame " + std::to_string(i) + " has no " +
                               (info.fold_lines() ? "fold lines" : "pick candidates") + " but an action follows it");
    }
  }
  return e;
}

void check_frame(const DatasetFrame& f, const DatasetInfo& info, const std::string& what, bool images = true) {
  if (images) {
    if (f.image.type() != CV_8UC3 || f.image.cols != info.camera.width_px || f.image.rows != info.camera.height_px) {
      throw std::invalid_argument(what + ": the image must be " + std::to_string(info.camera.width_px) + "x" +
                                  std::to_string(info.camera.height_px) + " RGB (CV_8UC3), the camera's size, not " +
                                  std::to_string(f.image.cols) + "x" + std::to_string(f.image.rows) + " with " +
                                  std::to_string(f.image.channels()) + " channels");
    }
    if (f.observation.type() != CV_8UC3 || f.observation.cols != kObservationWidth_px ||
        f.observation.rows != kObservationHeight_px) {
      throw std::invalid_argument(what + ": the observation must be 84x84 RGB (CV_8UC3); make it with observation_from_image()");
    }
  }
  if (info.fold_lines()) {
    // No lines: no garment in view; such a frame can only end an episode.
    if (!f.fold_lines.empty() && static_cast<int>(f.fold_lines.size()) != info.fold_line_count) {
      throw std::invalid_argument(what + ": " + std::to_string(f.fold_lines.size()) + " fold lines, but the dataset's " +
                                  "actions need " + std::to_string(info.fold_line_count));
    }
    for (const auto& l : f.fold_lines)
      if (l.picks.size() != l.drops.size() || l.picks.size() > 2)
        throw std::invalid_argument(what + ": fold line " + l.name + " has " + std::to_string(l.picks.size()) +
                                    " grasps and " + std::to_string(l.drops.size()) + " put-downs (one each per hand, at most 2)");
  } else if ((!f.picks.empty() && static_cast<int>(f.picks.size()) != info.actions.pick_count) ||
             static_cast<int>(f.drops.size()) != info.actions.drop_count) {
    // (No picks: the cloth is not in view; such a frame can only end an episode.)
    throw std::invalid_argument(what + ": " + std::to_string(f.picks.size()) + " picks and " +
                                std::to_string(f.drops.size()) + " drops, but the dataset's actions need " +
                                std::to_string(info.actions.pick_count) + " and " +
                                std::to_string(info.actions.drop_count));
  }
  if (f.joint_names.size() != f.joint_positions_rad.size()) {
    throw std::invalid_argument(what + ": " + std::to_string(f.joint_names.size()) + " joint names for " +
                                std::to_string(f.joint_positions_rad.size()) + " positions");
  }
}

DatasetInfo info_from(const json& j, const fs::path& file) {
  if (!j.is_object() || j.value("format", "") != kFormat) {
    throw std::runtime_error(file.string() + " is not a nuno dataset description (no \"format\": \"" + kFormat + "\")");
  }
  DatasetInfo info;
  info.schema_version = field<int>(j, "schema_version", file);
  if (info.schema_version != kDatasetSchemaVersion) {
    throw std::runtime_error(file.string() + ": schema_version " + std::to_string(info.schema_version) +
                             "; this nuno reads version " + std::to_string(kDatasetSchemaVersion) +
                             " (record the dataset again, or use the nuno that wrote it)");
  }
  info.task = field<std::string>(j, "task", file);
  const auto actions = field<json>(j, "actions", file);
  info.action_kind = field<std::string>(actions, "kind", file);
  if (info.action_kind == kFoldLinesKind) {
    info.fold_line_count = field<int>(actions, "count", file);
  } else if (info.action_kind == kPickDropKind) {
    info.actions.pick_count = field<int>(actions, "pick_count", file);
    info.actions.drop_count = field<int>(actions, "drop_count", file);
    if (field<int>(actions, "count", file) != info.actions.size()) {
      throw std::runtime_error(file.string() + ": actions.count is not pick_count x drop_count");
    }
  } else {
    throw std::runtime_error(file.string() + ": actions.kind must be \"" + kPickDropKind + "\" or \"" + kFoldLinesKind + "\"");
  }
  const auto camera = field<json>(j, "camera", file);
  info.camera.width_px = field<int>(camera, "width_px", file);
  info.camera.height_px = field<int>(camera, "height_px", file);
  info.camera.frame_id = field<std::string>(camera, "frame_id", file);
  info.camera.distortion_model = field<std::string>(camera, "distortion_model", file);
  info.camera.d = field<std::vector<double>>(camera, "d", file);
  info.camera.k = field<std::array<double, 9>>(camera, "k", file);
  if (!info.fold_lines()) info.goal_red_share_of_cloth = field<double>(j, "goal_red_share_of_cloth", file);
  try {
    check_info(info, file.string());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
  return info;
}

}  // namespace

cv::Mat observation_from_image(const cv::Mat& rgb) {
  if (rgb.empty() || rgb.type() != CV_8UC3) {
    throw std::invalid_argument("observation_from_image: the image must be a non-empty RGB image (CV_8UC3)");
  }
  cv::Mat out;
  cv::resize(rgb, out, cv::Size(kObservationWidth_px, kObservationHeight_px), 0, 0, cv::INTER_AREA);
  return out;
}

// ---- writing ---------------------------------------------------------------------------

DatasetWriter::DatasetWriter(fs::path dir, DatasetInfo info, int next_index)
    : dir_(std::move(dir)), info_(std::move(info)), next_index_(next_index) {}

DatasetWriter DatasetWriter::create(const fs::path& dir, const DatasetInfo& info) {
  check_info(info, "dataset " + dir.string());
  if (info.schema_version != kDatasetSchemaVersion) {
    throw std::invalid_argument("dataset " + dir.string() + ": schema_version must be " +
                                std::to_string(kDatasetSchemaVersion));
  }
  if (fs::exists(dir / kInfoFile)) {
    throw std::runtime_error(dir.string() + " already holds a dataset; add to it with --resume or choose another folder");
  }
  if (fs::exists(dir) && !fs::is_empty(dir)) {
    throw std::runtime_error(dir.string() + " is not empty and holds no dataset; choose a new or empty folder");
  }
  fs::create_directories(episodes_dir(dir));
  write_file_whole(dir / kInfoFile, info_json(info).dump(2) + "\n");
  return DatasetWriter(dir, info, 0);
}

DatasetWriter DatasetWriter::open_for_append(const fs::path& dir, const DatasetInfo& expected) {
  DatasetInfo info = read_dataset_info(dir);
  if (info.task != expected.task) {
    throw std::runtime_error(dir.string() + " holds task \"" + info.task + "\", not \"" + expected.task +
                             "\"; record into another folder");
  }
  if (info.action_kind != expected.action_kind || (info.fold_lines() && info.action_count() != expected.action_count())) {
    throw std::runtime_error(dir.string() + " has " + std::to_string(info.action_count()) + " " + info.action_kind +
                             " actions, not " + std::to_string(expected.action_count()) + " " + expected.action_kind +
                             " actions; record into another folder");
  }
  if (!info.fold_lines() && !(info.actions == expected.actions)) {
    throw std::runtime_error(dir.string() + " has " + std::to_string(info.actions.pick_count) + " x " +
                             std::to_string(info.actions.drop_count) + " actions, not " +
                             std::to_string(expected.actions.pick_count) + " x " +
                             std::to_string(expected.actions.drop_count) + "; record into another folder");
  }
  // Whatever a crashed recording left: it was never part of the dataset.
  for (const auto& entry : fs::directory_iterator(episodes_dir(dir))) {
    if (entry.path().filename().string().rfind(kPartialPrefix, 0) == 0) fs::remove_all(entry.path());
  }
  const auto indices = dataset_episode_indices(dir);
  return DatasetWriter(dir, std::move(info), indices.empty() ? 0 : indices.back() + 1);
}

DatasetWriter::Episode DatasetWriter::begin_episode(const std::string& demonstrator) {
  if (recording_) throw std::logic_error("DatasetWriter::begin_episode: an episode is being recorded; commit or discard it first");
  return Episode(*this, next_index_, demonstrator);
}

DatasetWriter::Episode::Episode(DatasetWriter& writer, int index, std::string demonstrator)
    : writer_(&writer), index_(index), demonstrator_(std::move(demonstrator)) {
  partial_ = episodes_dir(writer.dir_) / (kPartialPrefix + number(index, 6));
  fs::remove_all(partial_);
  fs::create_directories(partial_);
  writer.recording_ = true;
}

DatasetWriter::Episode::Episode(Episode&& other) noexcept
    : writer_(other.writer_),
      index_(other.index_),
      demonstrator_(std::move(other.demonstrator_)),
      partial_(std::move(other.partial_)),
      frames_(std::move(other.frames_)),
      actions_(std::move(other.actions_)),
      open_(other.open_) {
  other.open_ = false;
}

DatasetWriter::Episode::~Episode() {
  if (!open_) return;
  try {
    discard();
  } catch (...) {
    // Destructors do not throw; the next writer removes the partial folder.
  }
}

void DatasetWriter::Episode::add_frame(const DatasetFrame& frame) {
  if (!open_) throw std::logic_error("episode " + std::to_string(index_) + " is already committed or discarded");
  const std::string what = "episode " + std::to_string(index_) + " frame " + std::to_string(frames_.size());
  if (frames_.size() != actions_.size()) {
    throw std::invalid_argument(what + ": an action is due before the next frame (add_action)");
  }
  check_frame(frame, writer_->info_, what);
  write_png(partial_ / image_name(frames_.size()), frame.image);
  write_png(partial_ / observation_name(frames_.size()), frame.observation);
  DatasetFrame kept = frame;
  kept.image = cv::Mat();
  kept.observation = cv::Mat();
  frames_.push_back(std::move(kept));
}

void DatasetWriter::Episode::add_action(int action) {
  if (!open_) throw std::logic_error("episode " + std::to_string(index_) + " is already committed or discarded");
  if (frames_.size() != actions_.size() + 1) {
    throw std::invalid_argument("episode " + std::to_string(index_) + ": no frame awaits an action (add_frame first)");
  }
  const DatasetInfo& info = writer_->info_;
  if (info.fold_lines() ? frames_.back().fold_lines.empty() : frames_.back().picks.empty()) {
    throw std::invalid_argument("episode " + std::to_string(index_) + ": frame " + std::to_string(frames_.size() - 1) +
                                (info.fold_lines() ? " has no fold lines (no garment in view)"
                                                   : " has no pick candidates (the cloth is not in view)") +
                                "; the episode must end there");
  }
  if (action < 0 || action >= info.action_count()) {
    throw std::invalid_argument("episode " + std::to_string(index_) + ": action " + std::to_string(action) +
                                " is outside the dataset's " + std::to_string(info.action_count()) + " actions");
  }
  actions_.push_back(action);
}

void DatasetWriter::Episode::set_goal_label(std::size_t frame, bool goal) {
  if (frame >= frames_.size()) {
    throw std::out_of_range("episode " + std::to_string(index_) + ": no frame " + std::to_string(frame) + " (it has " +
                            std::to_string(frames_.size()) + ")");
  }
  frames_[frame].goal_label = goal;
}

void DatasetWriter::Episode::commit() {
  if (!open_) throw std::logic_error("episode " + std::to_string(index_) + " is already committed or discarded");
  if (actions_.empty() || frames_.size() != actions_.size() + 1) {
    throw std::logic_error("episode " + std::to_string(index_) + ": needs at least one step and a frame after the last action (" +
                           std::to_string(frames_.size()) + " frames, " + std::to_string(actions_.size()) + " actions)");
  }
  write_file_whole(partial_ / kEpisodeFile,
                        episode_json(index_, demonstrator_, frames_, actions_, writer_->info_).dump(1) + "\n");
  // The folder's rename is the moment the episode joins the dataset.
  std::error_code ec;
  fs::rename(partial_, episode_dir(writer_->dir_, index_), ec);
  if (ec) throw std::runtime_error("cannot move episode " + std::to_string(index_) + " into place: " + ec.message());
  open_ = false;
  writer_->recording_ = false;
  writer_->next_index_ = index_ + 1;
}

void DatasetWriter::Episode::discard() {
  if (!open_) return;
  open_ = false;
  writer_->recording_ = false;
  fs::remove_all(partial_);
}

// ---- reading ---------------------------------------------------------------------------

DatasetInfo read_dataset_info(const fs::path& dir) {
  if (!fs::is_directory(dir)) {
    throw std::runtime_error("dataset folder " + dir.string() + " does not exist; record one with nuno teach or fix the path");
  }
  const fs::path file = dir / kInfoFile;
  if (!fs::exists(file)) {
    throw std::runtime_error(dir.string() + " holds no dataset (no " + kInfoFile + "); record one with nuno teach");
  }
  return info_from(read_json(file, "restore it or record the dataset again"), file);
}

std::vector<int> dataset_episode_indices(const fs::path& dir) {
  std::vector<int> out;
  if (!fs::is_directory(episodes_dir(dir))) return out;
  for (const auto& entry : fs::directory_iterator(episodes_dir(dir))) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("episode-", 0) != 0 || name.size() != 14) continue;
    if (!std::all_of(name.begin() + 8, name.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    out.push_back(std::stoi(name.substr(8)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

DatasetEpisode read_dataset_episode(const fs::path& dir, int index, bool images) {
  const DatasetInfo info = read_dataset_info(dir);
  const fs::path folder = episode_dir(dir, index);
  const fs::path file = folder / kEpisodeFile;
  DatasetEpisode e =
      episode_from(read_json(file, "remove the episode's folder or record it again"), file, info);
  if (e.index != index) throw std::runtime_error(file.string() + ": says episode " + std::to_string(e.index));
  for (std::size_t i = 0; i < e.frames.size(); ++i) {
    auto& f = e.frames[i];
    if (images) {
      f.image = read_png(folder / image_name(i));
      f.observation = read_png(folder / observation_name(i));
    }
    try {
      check_frame(f, info, file.string() + " frame " + std::to_string(i), images);
    } catch (const std::invalid_argument& err) {
      throw std::runtime_error(err.what());
    }
  }
  return e;
}

DatasetCheck check_dataset(const fs::path& dir) {
  DatasetCheck report;
  DatasetInfo info;
  try {
    info = read_dataset_info(dir);
  } catch (const std::exception& e) {
    report.problems.push_back(e.what());
    return report;
  }
  if (!fs::is_directory(episodes_dir(dir))) {
    report.problems.push_back(episodes_dir(dir).string() + " is missing; the dataset holds no episodes folder");
    return report;
  }
  for (const auto& entry : fs::directory_iterator(episodes_dir(dir))) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kPartialPrefix, 0) == 0) {
      report.notes.push_back(entry.path().string() +
                             ": an unfinished recording (a crash or kill); not part of the dataset, removed by the next nuno teach --resume");
    }
  }
  for (int index : dataset_episode_indices(dir)) {
    try {
      const DatasetEpisode e = read_dataset_episode(dir, index, true);
      ++report.episodes;
      report.steps += static_cast<int>(e.actions.size());
      const auto labels = std::count_if(e.frames.begin(), e.frames.end(), [](const auto& f) { return f.goal_label; });
      report.goal_labels += static_cast<int>(labels);
      if (labels == 0) report.notes.push_back("episode " + std::to_string(index) + ": no frame is labelled a goal state");
    } catch (const std::exception& e) {
      report.problems.push_back(e.what());
    }
  }
  if (report.episodes == 0 && report.problems.empty()) {
    report.problems.push_back(dir.string() + " holds no finished episode; record some with nuno teach");
  }
  return report;
}

Demonstrations dataset_demonstrations(const fs::path& dir) {
  const DatasetInfo info = read_dataset_info(dir);
  Demonstrations out;
  for (int index : dataset_episode_indices(dir)) {
    const DatasetEpisode e = read_dataset_episode(dir, index, true);
    Trajectory t;
    for (const auto& f : e.frames) {
      Observation o;
      std::memcpy(o.data(), f.observation.data, kObservationBytes);  // read_png gives a continuous Mat
      t.states.push_back(o);
      if (info.fold_lines()) {
        t.goal.push_back(f.goal_label ? 1 : 0);
        t.evaluation_reward.push_back(0.0);
      } else {
        t.goal.push_back(f.red_share_of_cloth > info.goal_red_share_of_cloth ? 1 : 0);
        t.evaluation_reward.push_back(f.red_share_of_image);
      }
    }
    t.actions = e.actions;
    out.trajectories.push_back(std::move(t));
  }
  if (out.trajectories.empty()) {
    throw std::runtime_error(dir.string() + " holds no finished episode; record some with nuno teach");
  }
  return out;
}

std::vector<Observation> dataset_goal_labels(const fs::path& dir) {
  std::vector<Observation> out;
  for (int index : dataset_episode_indices(dir)) {
    const DatasetEpisode e = read_dataset_episode(dir, index, true);
    for (const auto& f : e.frames) {
      if (!f.goal_label) continue;
      Observation o;
      std::memcpy(o.data(), f.observation.data, kObservationBytes);
      out.push_back(o);
    }
  }
  return out;
}

void write_dataset_goal_labels(const fs::path& dir, int index, const std::vector<bool>& labels) {
  const DatasetInfo info = read_dataset_info(dir);
  const fs::path file = episode_dir(dir, index) / kEpisodeFile;
  json j = read_json(file, "remove the episode's folder or record it again");
  episode_from(j, file, info);  // refuses a corrupt episode before changing it
  auto& frames = j.at("frames");
  if (frames.size() != labels.size()) {
    throw std::invalid_argument("episode " + std::to_string(index) + " has " + std::to_string(frames.size()) +
                                " frames, not " + std::to_string(labels.size()));
  }
  for (std::size_t i = 0; i < labels.size(); ++i) frames[i]["goal_label"] = static_cast<bool>(labels[i]);
  write_file_whole(file, j.dump(1) + "\n");
}

}  // namespace nuno::learner
