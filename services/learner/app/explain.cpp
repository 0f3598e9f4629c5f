// nuno-learner explain: where a trained run's network looks in one image, as a Grad-CAM heat
// map (the paper's folding figure; nuno/learner/grad_cam.hpp). No robot: the trainer is built
// from the run's settings and dataset and its checkpoint loaded, as nuno eval does.

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "learner_app.hpp"
#include "nuno/learner/dataset.hpp"
#include "nuno/learner/files.hpp"
#include "nuno/learner/generators.hpp"
#include "nuno/learner/grad_cam.hpp"
#include "nuno/learner/runtime.hpp"
#include "nuno/perception/fold_lines.hpp"

namespace nuno::learner_app {

namespace fs = std::filesystem;

namespace {

// The trainer needs an environment for the task's action count only: explain runs no episodes.
class ActionsOnly final : public learner::Environment {
 public:
  explicit ActionsOnly(int actions) : actions_(actions) {}

 private:
  int do_action_count() const override { return actions_; }
  void do_reset(std::uint64_t) override { throw std::logic_error("nuno explain runs no episodes"); }
  learner::StepResult do_step(int) override { throw std::logic_error("nuno explain runs no episodes"); }
  const learner::Observation& do_observation() const override { return observation_; }
  bool do_is_goal() const override { return false; }
  double do_evaluation_reward() const override { return std::numeric_limits<double>::quiet_NaN(); }

  int actions_;
  learner::Observation observation_{};
};

// "action 13 (pick 2, drop 1)", or for a fold-line task "action 2 (fold line right-side)".
std::string describe_action(int action, const learner::DatasetInfo& task) {
  if (task.fold_lines())
    return "action " + std::to_string(action) + " (fold line " +
           std::string(perception::kFoldLineNames[static_cast<std::size_t>(action)]) + ")";
  return "action " + std::to_string(action) + " (pick " + std::to_string(task.actions.pick_of(action)) + ", drop " +
         std::to_string(task.actions.drop_of(action)) + ")";
}

std::string fixed3(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", x);
  return text;
}

// The image as the learner sees a camera image: read by OpenCV (BGR), turned RGB and made
// 84 x 84 by observation_from_image, the one conversion the robot's images go through.
learner::Observation read_observation(const std::string& file, cv::Mat& observation_rgb) {
  cv::Mat bgr;
  try {
    bgr = cv::imread(file, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    bgr.release();
  }
  if (bgr.empty()) {
    throw std::runtime_error("--image " + file + (fs::exists(file) ? ": OpenCV cannot read it as an image" : ": no such file") +
                             " (fix: give a PNG or JPEG file, e.g. a frame-NNN.png of a nuno teach dataset)");
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  observation_rgb = learner::observation_from_image(rgb);  // a fresh, continuous 84 x 84 x 3
  learner::Observation observation;
  std::memcpy(observation.data(), observation_rgb.data, learner::kObservationBytes);
  return observation;
}

// The picture: the observation as the network sees it and the same with the map over it in
// the JET colours (red high, blue low), both 4 x 84 px (nearest neighbour, so the network's
// pixels stay visible), a colour bar, and the caption's lines under them.
cv::Mat draw_explanation(const cv::Mat& observation_rgb, const learner::GradCam& cam,
                         const std::vector<std::string>& caption) {
  constexpr int kSide = 4 * learner::kObservationWidth_px, kMargin = 8, kBar = 16, kTop = 24, kLine = 18;
  const int bar_x = 3 * kMargin + 2 * kSide;
  const int width = bar_x + kBar + 44;
  const int height = kTop + kSide + kMargin + kLine * static_cast<int>(caption.size()) + kMargin;
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto text = [&](const std::string& line, int x, int y) {
    cv::putText(canvas, line, {x, y}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };

  cv::Mat bgr, seen;
  cv::cvtColor(observation_rgb, bgr, cv::COLOR_RGB2BGR);
  cv::resize(bgr, seen, {kSide, kSide}, 0, 0, cv::INTER_NEAREST);
  std::vector<float> on_image = learner::grad_cam_on_observation(cam);
  const cv::Mat map84(learner::kObservationHeight_px, learner::kObservationWidth_px, CV_32F, on_image.data());
  cv::Mat map, map8, heat, blend;
  cv::resize(map84, map, {kSide, kSide}, 0, 0, cv::INTER_LINEAR);
  map.convertTo(map8, CV_8U, 255.0);
  cv::applyColorMap(map8, heat, cv::COLORMAP_JET);
  cv::addWeighted(seen, 0.5, heat, 0.5, 0.0, blend);
  seen.copyTo(canvas(cv::Rect(kMargin, kTop, kSide, kSide)));
  blend.copyTo(canvas(cv::Rect(2 * kMargin + kSide, kTop, kSide, kSide)));
  text("the network's input (84 x 84)", kMargin, kTop - 8);
  text("Grad-CAM: red high, blue low attention", 2 * kMargin + kSide, kTop - 8);

  cv::Mat ramp(kSide, kBar, CV_8U), ramp_bgr;
  for (int row = 0; row < kSide; ++row) ramp.row(row).setTo(cv::Scalar(255 - 255 * row / (kSide - 1)));
  cv::applyColorMap(ramp, ramp_bgr, cv::COLORMAP_JET);
  ramp_bgr.copyTo(canvas(cv::Rect(bar_x, kTop, kBar, kSide)));
  text("1", bar_x + kBar + 4, kTop + 10);
  text("0", bar_x + kBar + 4, kTop + kSide);

  for (std::size_t i = 0; i < caption.size(); ++i)
    text(caption[i], kMargin, kTop + kSide + kMargin + kLine * static_cast<int>(i + 1) - 5);
  return canvas;
}

// Encodes `image` by the name's extension and writes it whole.
void write_image(const cv::Mat& image, const fs::path& out) {
  std::vector<unsigned char> bytes;
  const std::string extension = out.extension().string();
  bool encoded = false;
  try {
    encoded = !extension.empty() && cv::imencode(extension, image, bytes);
  } catch (const cv::Exception&) {
    encoded = false;
  }
  if (!encoded)
    throw std::runtime_error("--out " + out.string() + ": OpenCV cannot write a '" + extension +
                             "' image (fix: end the name in .png)");
  std::error_code ec;
  if (out.has_parent_path()) fs::create_directories(out.parent_path(), ec);
  learner::write_file_whole(out, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace

int explain_command(const fs::path& run, const ExplainOptions& o, const Connection& connection) {
  if (!fs::is_directory(run))
    throw std::runtime_error("run folder " + run.string() + " does not exist (fix: give the --out folder of a nuno train run)");
  const RunSpec spec = RunSpec::read(run);
  const fs::path checkpoint = run_checkpoint(run);
  const learner::Method method = learner::parse_method(spec.method);
  // The task's actions, as the run's dataset has them (train refuses a dataset whose actions are not the task's).
  const learner::DatasetInfo actions = learner::read_dataset_info(spec.demos);
  const int action_count = actions.action_count();

  // Everything the options can get wrong, before the slow part.
  const bool generator = o.network == "generator", goal = o.network == "goal-discriminator";
  if (!generator && !goal && o.network != "demonstration-discriminator")
    throw std::invalid_argument("--network " + o.network +
                                ": no such network (fix: generator, demonstration-discriminator or goal-discriminator)");
  const bool has_network = generator ||
                           (goal ? learner::uses_goal_discriminator(method) && method != learner::Method::kGaGailFixedDg
                                 : learner::uses_demonstration_discriminator(method));
  if (!has_network) {
    const std::string missing = goal && method == learner::Method::kGaGailFixedDg
                                    ? "D_G(s) explain can read (its D_G is the fixed one, trained once before iteration 1)"
                                    : (goal ? "D_G(s)" : "D_D");
    throw std::invalid_argument("--network " + o.network + ": a " + learner::method_key(method) + " run has no " +
                                missing + " (fix: --network generator" +
                                (goal && learner::uses_demonstration_discriminator(method) ? " or demonstration-discriminator)"
                                                                                            : ")"));
  }
  // Outputs per action: the policy's, and D_D(s,a)'s; D_D(s) and D_G(s) have one.
  const bool per_action = generator || (!goal && method == learner::Method::kGaGailStateActionDd);
  const std::string subject = generator ? "policy" : goal ? "D_G(s)" : per_action ? "D_D(s,a)" : "D_D(s)";
  if (!per_action && o.action >= 0)
    throw std::invalid_argument("--action " + std::to_string(o.action) + ": " + subject +
                                " has a single output, not one per action (fix: leave --action out)");
  if (per_action && o.action >= action_count)
    throw std::invalid_argument("--action " + std::to_string(o.action) + " is outside this run's actions 0.." +
                                std::to_string(action_count - 1) + " (fix: " +
                                (actions.fold_lines() ? "the fold lines' numbers"
                                                      : "pick p, drop d is action " +
                                                            std::to_string(actions.actions.drop_count) + " p + d") +
                                "; leave --action out for the best)");
  cv::Mat observation_rgb;
  const learner::Observation observation = read_observation(o.image, observation_rgb);

  learner::set_compute_threads(connection.threads, 1);
  learner::reuse_freed_memory();
  ActionsOnly env(action_count);
  std::unique_ptr<learner::GaGailTrainer> trainer;
  try {
    trainer = make_trainer(spec, {&env});
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("the run's dataset (explain builds the run's trainer from it, as eval does): ") +
                             e.what());
  }
  trainer->load_checkpoint(checkpoint);

  const int action = o.action >= 0 ? o.action : learner::kBestAction;
  learner::GradCam cam;
  std::string value;  // the action and its probability
  if (generator) {
    cam = learner::grad_cam(trainer->generator(), observation, action);
    value = describe_action(cam.action, actions) + ": pi " + fixed3(cam.probability) +
            (cam.action == cam.best_action ? " (its best action)"
                                           : ", its best is " + describe_action(cam.best_action, actions));
  } else {
    cam = learner::grad_cam(*trainer->discriminators(),
                            goal ? learner::DiscriminatorOutput::kGoal : learner::DiscriminatorOutput::kDemonstration,
                            observation, action);
    value = (per_action ? describe_action(cam.action, actions) + ": " : std::string()) + subject + " = " +
            fixed3(cam.probability) + (goal ? " (how like a goal state)" : " (how like a demonstration)");
  }
  const std::string who = std::string(learner::method_name(method)) + " " + subject + " after " +
                          std::to_string(trainer->iteration()) + " iterations";
  std::vector<std::string> caption{who, value};
  if (cam.peak == 0) caption.push_back("the map is all zero: no part of the image raises this output");
  caption.push_back(o.image);

  fs::path out = o.out;
  if (out.empty()) {
    const fs::path image(o.image);
    out = image.parent_path() / (image.stem().string() + "-gradcam.png");
  }
  write_image(draw_explanation(observation_rgb, cam, caption), out);
  std::printf("wrote %s: %s, %s%s\n", out.c_str(), who.c_str(), value.c_str(),
              cam.peak == 0 ? " (the map is all zero)" : "");
  return 0;
}

}  // namespace nuno::learner_app
