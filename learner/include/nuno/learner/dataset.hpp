#pragma once
// Datasets of demonstrations on the robot: what `nuno teach` records and `nuno train`
// reads (docs/datasets.md). One folder per dataset:
//
//   DATASET/dataset.json                    schema version, task, action space, camera info
//   DATASET/episodes/episode-000000/        a finished episode, moved into place whole:
//     episode.json                          the demonstrator; per step the action; per frame
//                                           stamp, joint state, candidates, red shares, goal label
//     frame-000.png, frame-000-84.png, ...  each frame's camera image and 84 x 84 observation
//   DATASET/episodes/.partial-000001/       an episode being recorded: never read, and
//                                           removed by the next writer
//
// A frame is a settled state s_t; step t is the action a_t from frame t to frame t + 1.
// Writes go through a temporary name and a rename, so a crash (Ctrl-C, kill -9, power)
// loses at most the episode being recorded and never leaves a half-written file.
// Images are RGB in memory (the camera's rgb8), PNG on disk.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "nuno/learner/demonstrations.hpp"

namespace nuno::learner {

/// dataset.json's "schema_version" this code reads and writes.
inline constexpr int kDatasetSchemaVersion = 1;

/// The paper's handkerchief actions: a pick candidate and a drop point, numbered
/// action = pick * drop_count + drop (10 x 6 = 60).
struct PickDropActions {
  int pick_count = 10;  // grasp candidates per image, nuno-perception's picks
  int drop_count = 6;   // drop points, 2 rows x 3 columns
  int size() const { return pick_count * drop_count; }
  int action(int pick, int drop) const { return pick * drop_count + drop; }
  int pick_of(int action) const { return action / drop_count; }
  int drop_of(int action) const { return action % drop_count; }
  bool operator==(const PickDropActions&) const = default;
};

/// dataset.json's actions.kind: the handkerchief's pick-drop actions, or the folding task's
/// fold lines (action = the line's index in nuno-perception's FoldLines).
inline constexpr const char* kPickDropKind = "pick-drop";
inline constexpr const char* kFoldLinesKind = "fold-lines";

/// The head camera the images came from (sensor_msgs/CameraInfo's fields that matter here).
struct DatasetCamera {
  int width_px = 0;
  int height_px = 0;
  std::string frame_id;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};  // row-major intrinsics
  bool operator==(const DatasetCamera&) const = default;
};

/// What dataset.json holds.
struct DatasetInfo {
  int schema_version = kDatasetSchemaVersion;
  std::string task = "handkerchief";  // handkerchief (pick-drop); shirt or shorts (fold-lines)
  std::string action_kind = kPickDropKind;
  PickDropActions actions;  // pick-drop
  int fold_line_count = 6;  // fold-lines: nuno-perception's six lines
  DatasetCamera camera;
  /// pick-drop: the task's goal test on a frame, from the image (the paper: "red area
  /// finally exceeds 80 %"): red_share_of_cloth above this. fold-lines: goal states are the
  /// frames labelled so (the paper: "operator selected goal state from demonstration
  /// trajectories").
  double goal_red_share_of_cloth = 0.8;
  bool fold_lines() const { return action_kind == kFoldLinesKind; }
  int action_count() const { return fold_lines() ? fold_line_count : actions.size(); }
};

/// A point nuno-perception proposed: in the image and on the table (world frame).
struct DatasetPoint {
  float u_px = 0, v_px = 0;
  double x_m = 0, y_m = 0, z_m = 0;
};

/// A fold line nuno-perception proposed (fold-lines datasets).
struct DatasetFoldLine {
  std::string name;
  bool valid = false;               // false: the line misses the garment (the action moves nothing)
  std::vector<DatasetPoint> picks;  // its grasps, one per hand
  std::vector<DatasetPoint> drops;  // their put-downs
};

/// One settled state.
struct DatasetFrame {
  cv::Mat image;        // CV_8UC3 RGB, the camera's size
  cv::Mat observation;  // CV_8UC3 RGB, 84 x 84: what the learner sees (observation_from_image)
  double stamp_s = 0;   // the image's stamp (simulation or robot time)
  std::vector<std::string> joint_names;
  std::vector<double> joint_positions_rad;
  std::vector<DatasetPoint> picks;  // PickDropActions::pick_count of them, in action order; none when
                                    // the cloth is not in view (then the frame ends its episode)
  std::vector<DatasetPoint> drops;  // PickDropActions::drop_count of them
  double red_share_of_cloth = 0;    // both measured from the image by nuno-perception
  double red_share_of_image = 0;    // (the paper's evaluation reward)
  /// fold-lines datasets: the image's fold lines, fold_line_count of them in action order;
  /// none when no garment is in view (then the frame ends its episode). picks and drops stay empty.
  std::vector<DatasetFoldLine> fold_lines;
  bool goal_label = false;          // marked as a goal state: in M_G
};

/// One recorded episode: frames s_0 .. s_n and the actions a_0 .. a_{n-1} between them.
struct DatasetEpisode {
  int index = 0;                 // its folder's number
  std::string demonstrator;      // "human", or the scripted demonstrator and its settings
  std::vector<DatasetFrame> frames;
  std::vector<int> actions;
};

/// The 84 x 84 observation of a camera image (CV_8UC3 RGB, any size): the whole image
/// resized with area averaging. The learner, `nuno teach` and the DDS environment all use
/// this one conversion.
cv::Mat observation_from_image(const cv::Mat& rgb);

/// Records episodes into a dataset folder.
class DatasetWriter {
 public:
  /// Creates the dataset at `dir` (a new or empty folder). Throws std::runtime_error naming
  /// the folder if it already holds a dataset (use open_for_append) or anything else.
  static DatasetWriter create(const std::filesystem::path& dir, const DatasetInfo& info);
  /// Opens the dataset at `dir` to add episodes after its last one (`nuno teach --resume`).
  /// Throws std::runtime_error naming the field and the fix when its task or action space
  /// differs from `expected`'s. Removes leftover .partial-* folders of crashed recordings.
  static DatasetWriter open_for_append(const std::filesystem::path& dir, const DatasetInfo& expected);

  const DatasetInfo& info() const { return info_; }
  const std::filesystem::path& dir() const { return dir_; }
  /// The number the next episode gets.
  int next_episode_index() const { return next_index_; }

  /// An episode being recorded. Frames are written as they are added; commit() moves the
  /// episode into the dataset, discard() (or destruction without commit) removes it.
  class Episode {
   public:
    Episode(Episode&&) noexcept;
    Episode& operator=(Episode&&) = delete;
    ~Episode();

    int index() const { return index_; }
    std::size_t frame_count() const { return frames_.size(); }
    /// Adds s_0 (first call) or the frame an add_action() led to. Throws
    /// std::invalid_argument naming what is wrong (image type, observation size, candidate
    /// counts against the action space, a frame where an action is due) and writes nothing.
    void add_frame(const DatasetFrame& frame);
    /// The action taken from the last frame. Throws std::invalid_argument when it is out of
    /// the action space or no frame awaits one.
    void add_action(int action);
    /// Marks or unmarks frame `frame` (0-based) as a goal state.
    void set_goal_label(std::size_t frame, bool goal);
    /// Writes episode.json and moves the episode into the dataset. Needs at least one step
    /// (two frames) and a frame after the last action; throws std::logic_error otherwise.
    void commit();
    /// Removes what was written of the episode.
    void discard();

   private:
    friend class DatasetWriter;
    Episode(DatasetWriter& writer, int index, std::string demonstrator);
    DatasetWriter* writer_;
    int index_;
    std::string demonstrator_;
    std::filesystem::path partial_;
    std::vector<DatasetFrame> frames_;  // without their images (on disk already)
    std::vector<int> actions_;
    bool open_ = true;
  };

  /// Starts episode next_episode_index(); one at a time.
  Episode begin_episode(const std::string& demonstrator);

 private:
  DatasetWriter(std::filesystem::path dir, DatasetInfo info, int next_index);
  std::filesystem::path dir_;
  DatasetInfo info_;
  int next_index_;
  bool recording_ = false;
};

/// Reads dataset.json. Throws std::runtime_error naming the file and the fix when the
/// folder holds no dataset, the file is not valid JSON, or its schema version or fields
/// are not this code's.
DatasetInfo read_dataset_info(const std::filesystem::path& dir);
/// The indices of the finished episodes, ascending.
std::vector<int> dataset_episode_indices(const std::filesystem::path& dir);
/// Reads one episode; with `images` false the frames' images stay empty. Throws
/// std::runtime_error naming the file for a missing or corrupt episode.json or PNG.
DatasetEpisode read_dataset_episode(const std::filesystem::path& dir, int index, bool images = true);

/// What `nuno dataset check` finds: problems make the dataset unusable for training;
/// notes do not (a leftover partial recording, an episode without goal labels).
struct DatasetCheck {
  std::vector<std::string> problems;
  std::vector<std::string> notes;
  int episodes = 0;
  int steps = 0;
  int goal_labels = 0;
  bool ok() const { return problems.empty(); }
};
/// Reads everything, decodes every PNG and checks sizes, counts, ranges and the action
/// space against dataset.json. Never throws for a bad dataset: it reports.
DatasetCheck check_dataset(const std::filesystem::path& dir);

/// The episodes as the learner's demonstrations: observations, actions, the goal flags
/// (pick-drop: the task's goal test, DatasetInfo::goal_red_share_of_cloth; fold-lines: the
/// goal labels) and the evaluation reward (pick-drop: the red share of the image;
/// fold-lines: 0, no image measure). Throws what read_dataset_episode() throws.
Demonstrations dataset_demonstrations(const std::filesystem::path& dir);
/// The observations of every frame marked as a goal state (M_G).
std::vector<Observation> dataset_goal_labels(const std::filesystem::path& dir);

/// Sets episode `index`'s goal labels to `labels` (one per frame), rewriting its
/// episode.json through a temporary file. Throws std::invalid_argument when the count
/// differs from the episode's frames.
void write_dataset_goal_labels(const std::filesystem::path& dir, int index, const std::vector<bool>& labels);

}  // namespace nuno::learner
