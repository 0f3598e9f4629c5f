#pragma once
// nuno teach's window (OpenCV highgui): the head camera's image with the numbered pick
// candidates (blue) and drop points (purple), as in the paper's snapshots. Click a pick, then
// a drop; keys g (this frame is a goal state), e (end and keep the episode), d (discard it),
// q (quit). The input handling is here, apart from highgui, so that tests drive it.

#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "nuno/common/signals.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/perception/scene_watch.hpp"

namespace nuno::cli {

/// What the person chose for the current frame.
enum class Choice { kAction, kGoal, kEnd, kDiscard, kQuit };

class TeachWindow {
 public:
  explicit TeachWindow(learner::PickDropActions actions) : actions_(actions) {}
  const learner::PickDropActions& actions() const { return actions_; }

  /// The scene to choose in; clears a half-made choice.
  void set_scene(const perception::PerceivedScene& scene);
  /// A left click at image pixel (x, y): selects the nearest pick within 25 px, then the
  /// nearest drop; returns kAction (with `action`) when that completed a pick-and-drop.
  std::optional<Choice> click(int x_px, int y_px, int& action);
  /// A key press (highgui's code): g, e, d, q, or Escape to drop a selected pick.
  std::optional<Choice> key(int code);
  /// The image with the candidates, the selected pick and the help line (BGR, for imshow).
  cv::Mat draw() const;
  /// A line for the window's status bar: what to click next.
  std::string prompt() const;

 private:
  learner::PickDropActions actions_;
  cv::Mat image_bgr_;
  std::vector<cv::Point2f> picks_, drops_;
  double red_share_of_cloth_ = 0;
  int selected_pick_ = -1;
};

/// Shows `window` in a highgui window and waits for a choice: a click, a key, or a line
/// typed in the terminal as in terminal mode ("P D", g, e, d, q). nullopt on Ctrl-C.
/// Needs a display; headless, QT_QPA_PLATFORM=offscreen draws nowhere and only typed lines
/// answer.
std::optional<Choice> ask_in_window(TeachWindow& window, int& action, common::ShutdownSignal* shutdown);

/// Parses a terminal-mode line; nullopt when it is not understood.
std::optional<Choice> parse_typed_choice(const std::string& line, const learner::PickDropActions& actions, int& action);

}  // namespace nuno::cli
