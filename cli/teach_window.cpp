#include "teach_window.hpp"

#include <poll.h>
#include <unistd.h>

#include <cmath>
#include <iostream>
#include <sstream>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

namespace nuno::cli {
namespace {

constexpr const char* kWindowName = "nuno teach";
constexpr float kClickRadiusPx = 25;
const cv::Scalar kPickColour(230, 120, 30), kDropColour(200, 60, 170), kWhite(255, 255, 255), kBlack(0, 0, 0);

int nearest(const std::vector<cv::Point2f>& points, cv::Point2f at) {
  int best = -1;
  float best_d = kClickRadiusPx;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const float d = std::hypot(points[k].x - at.x, points[k].y - at.y);
    if (d <= best_d) best = static_cast<int>(k), best_d = d;
  }
  return best;
}

void numbered(cv::Mat& img, cv::Point2f at, int number, const cv::Scalar& colour, bool filled) {
  cv::circle(img, at, 9, colour, filled ? cv::FILLED : 2, cv::LINE_AA);
  cv::putText(img, std::to_string(number), at + cv::Point2f(10, -8), cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlack, 3,
              cv::LINE_AA);
  cv::putText(img, std::to_string(number), at + cv::Point2f(10, -8), cv::FONT_HERSHEY_SIMPLEX, 0.5, kWhite, 1,
              cv::LINE_AA);
}

struct MouseState {
  TeachWindow* window = nullptr;
  std::optional<Choice> choice;
  int action = 0;
};

void on_mouse(int event, int x, int y, int, void* user) {
  auto* state = static_cast<MouseState*>(user);
  if (event != cv::EVENT_LBUTTONDOWN || state->choice) return;
  state->choice = state->window->click(x, y, state->action);
}

}  // namespace

void TeachWindow::set_scene(const perception::PerceivedScene& scene) {
  cv::cvtColor(perception::rgb8_view(scene.image), image_bgr_, cv::COLOR_RGB2BGR);
  picks_.clear();
  drops_.clear();
  for (const auto& p : scene.candidates.picks()) picks_.emplace_back(p.u_px(), p.v_px());
  for (const auto& p : scene.candidates.drops()) drops_.emplace_back(p.u_px(), p.v_px());
  red_share_of_cloth_ = scene.candidates.red_share_of_cloth();
  selected_pick_ = -1;
}

std::optional<Choice> TeachWindow::click(int x_px, int y_px, int& action) {
  const cv::Point2f at(static_cast<float>(x_px), static_cast<float>(y_px));
  if (selected_pick_ < 0) {
    selected_pick_ = nearest(picks_, at);
    return std::nullopt;
  }
  const int drop = nearest(drops_, at);
  if (drop < 0) {
    // Another pick instead?
    if (const int pick = nearest(picks_, at); pick >= 0) selected_pick_ = pick;
    return std::nullopt;
  }
  action = actions_.action(selected_pick_, drop);
  selected_pick_ = -1;
  return Choice::kAction;
}

std::optional<Choice> TeachWindow::key(int code) {
  switch (code & 0xff) {
    case 'g': return Choice::kGoal;
    case 'e': return Choice::kEnd;
    case 'd': return Choice::kDiscard;
    case 'q': return Choice::kQuit;
    case 27: selected_pick_ = -1; return std::nullopt;
    default: return std::nullopt;
  }
}

std::string TeachWindow::prompt() const {
  char text[160];
  if (selected_pick_ < 0)
    std::snprintf(text, sizeof text, "red %.2f - click a pick (blue); g goal, e end, d discard, q quit",
                  red_share_of_cloth_);
  else
    std::snprintf(text, sizeof text, "pick %d - click a drop (purple); Esc: another pick", selected_pick_);
  return text;
}

cv::Mat TeachWindow::draw() const {
  cv::Mat img = image_bgr_.empty() ? cv::Mat(480, 640, CV_8UC3, cv::Scalar(60, 60, 60)) : image_bgr_.clone();
  for (std::size_t k = 0; k < drops_.size(); ++k) numbered(img, drops_[k], static_cast<int>(k), kDropColour, false);
  for (std::size_t k = 0; k < picks_.size(); ++k)
    numbered(img, picks_[k], static_cast<int>(k), kPickColour, static_cast<int>(k) == selected_pick_);
  cv::rectangle(img, {0, img.rows - 22}, {img.cols, img.rows}, kWhite, cv::FILLED);
  cv::putText(img, prompt(), {6, img.rows - 7}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
  return img;
}

std::optional<Choice> parse_typed_choice(const std::string& line, const learner::PickDropActions& actions, int& action) {
  std::istringstream in(line);
  std::string first;
  in >> first;
  if (first == "g") return Choice::kGoal;
  if (first == "e") return Choice::kEnd;
  if (first == "d") return Choice::kDiscard;
  if (first == "q") return Choice::kQuit;
  int pick = -1, drop = -1;
  std::istringstream numbers(line);
  if (numbers >> pick >> drop && pick >= 0 && pick < actions.pick_count && drop >= 0 && drop < actions.drop_count) {
    action = actions.action(pick, drop);
    return Choice::kAction;
  }
  return std::nullopt;
}

std::optional<Choice> ask_in_window(TeachWindow& window, int& action, common::ShutdownSignal* shutdown) {
  MouseState mouse;
  mouse.window = &window;
  cv::namedWindow(kWindowName, cv::WINDOW_AUTOSIZE);
  cv::setMouseCallback(kWindowName, on_mouse, &mouse);
  while (true) {
    cv::imshow(kWindowName, window.draw());
    const int code = cv::waitKey(30);
    if (mouse.choice) {
      action = mouse.action;
      return mouse.choice;
    }
    if (code >= 0)
      if (const auto choice = window.key(code)) return choice;
    pollfd fd{STDIN_FILENO, POLLIN, 0};
    if (::poll(&fd, 1, 0) > 0) {
      std::string line;
      if (!std::getline(std::cin, line)) return Choice::kQuit;
      if (const auto choice = parse_typed_choice(line, window.actions(), action)) return choice;
    }
    if (shutdown && shutdown->received()) return std::nullopt;
  }
}

}  // namespace nuno::cli
