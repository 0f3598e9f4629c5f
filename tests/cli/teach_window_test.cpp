// nuno teach's window without a display: clicks and keys on a synthetic scene choose the
// actions and marks that terminal mode would, and the drawing shows the candidates.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "teach_window.hpp"

namespace nuno::cli {
namespace {

perception::PerceivedScene scene() {
  perception::PerceivedScene s;
  s.image.width(640);
  s.image.height(480);
  s.image.encoding("rgb8");
  s.image.step(640 * 3);
  s.image.data().assign(640 * 480 * 3, 90);
  std::vector<nuno_msgs::msg::GraspPoint> picks(10), drops(6);
  for (int k = 0; k < 10; ++k) picks[k].u_px(50.0f + 50 * k), picks[k].v_px(100);
  for (int k = 0; k < 6; ++k) drops[k].u_px(100.0f + 80 * k), drops[k].v_px(300);
  s.candidates.picks(picks);
  s.candidates.drops(drops);
  s.candidates.red_share_of_cloth(0.25f);
  return s;
}

TEST(TeachWindow, APickClickThenADropClickIsThePickAndDrop) {
  TeachWindow window(learner::PickDropActions{});
  window.set_scene(scene());
  int action = -1;
  EXPECT_EQ(window.click(203, 103, action), std::nullopt);  // pick 3
  EXPECT_NE(window.prompt().find("pick 3"), std::string::npos) << window.prompt();
  EXPECT_EQ(window.click(600, 50, action), std::nullopt);  // nothing there: still pick 3
  const auto choice = window.click(418, 298, action);      // drop 4
  ASSERT_EQ(choice, Choice::kAction);
  EXPECT_EQ(action, 3 * 6 + 4);
  EXPECT_NE(window.prompt().find("click a pick"), std::string::npos) << window.prompt();
}

TEST(TeachWindow, AnotherPickClickChangesThePickAndEscapeDropsIt) {
  TeachWindow window(learner::PickDropActions{});
  window.set_scene(scene());
  int action = -1;
  window.click(50, 100, action);   // pick 0
  window.click(500, 100, action);  // pick 9 instead
  ASSERT_EQ(window.click(100, 300, action), Choice::kAction);
  EXPECT_EQ(action, 9 * 6 + 0);
  window.click(50, 100, action);
  EXPECT_EQ(window.key(27), std::nullopt);
  EXPECT_EQ(window.click(100, 300, action), std::nullopt) << "after Escape a click selects a pick, not a drop";
}

TEST(TeachWindow, KeysMarkEndDiscardAndQuit) {
  TeachWindow window(learner::PickDropActions{});
  window.set_scene(scene());
  EXPECT_EQ(window.key('g'), Choice::kGoal);
  EXPECT_EQ(window.key('e'), Choice::kEnd);
  EXPECT_EQ(window.key('d'), Choice::kDiscard);
  EXPECT_EQ(window.key('q'), Choice::kQuit);
  EXPECT_EQ(window.key('x'), std::nullopt);
}

TEST(TeachWindow, DrawsTheNumberedCandidatesOnTheImage) {
  TeachWindow window(learner::PickDropActions{});
  window.set_scene(scene());
  const cv::Mat img = window.draw();
  ASSERT_EQ(img.size(), cv::Size(640, 480));
  // The ring of pick 0 (blue, BGR 230 120 30) 9 px right of its centre.
  EXPECT_EQ(img.at<cv::Vec3b>(100, 59), cv::Vec3b(230, 120, 30));
  EXPECT_EQ(img.at<cv::Vec3b>(300, 109), cv::Vec3b(200, 60, 170));  // drop 0, purple
  EXPECT_EQ(img.at<cv::Vec3b>(200, 320), cv::Vec3b(90, 90, 90));    // the image elsewhere
}

TEST(TeachWindow, TypedLinesParseAsInTheTerminalMode) {
  const learner::PickDropActions actions;
  int action = -1;
  EXPECT_EQ(parse_typed_choice("3 4", actions, action), Choice::kAction);
  EXPECT_EQ(action, 22);
  EXPECT_EQ(parse_typed_choice("g", actions, action), Choice::kGoal);
  EXPECT_EQ(parse_typed_choice("10 0", actions, action), std::nullopt);
  EXPECT_EQ(parse_typed_choice("3", actions, action), std::nullopt);
  EXPECT_EQ(parse_typed_choice("hello", actions, action), std::nullopt);
}

}  // namespace
}  // namespace nuno::cli
