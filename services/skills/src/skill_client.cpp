#include "nuno/skills/skill_client.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "nuno/common/time.hpp"
#include "nuno/common/topics.hpp"

namespace nuno::skills {

nuno_msgs::msg::SkillRequest fold_request(const nuno_msgs::msg::FoldLine& line) {
  nuno_msgs::msg::SkillRequest request;
  request.skill(nuno_msgs::msg::SkillRequest_Constants::FOLD);
  for (std::size_t k = 0; k < line.picks().size() && k < line.drops().size(); ++k) {
    request.fold_picks().push_back(line.picks()[k].position());
    request.fold_drops().push_back(line.drops()[k].position());
  }
  return request;
}

namespace topics = common::topics;
using Clock = std::chrono::steady_clock;
constexpr auto kResend = std::chrono::milliseconds(1000);  // how often an unanswered request is sent again

SkillClient::SkillClient(common::DdsNode& node, std::string robot, common::ShutdownSignal* shutdown)
    : node_(node), robot_(std::move(robot)), shutdown_(shutdown) {
  requests_ = std::make_unique<decltype(requests_)::element_type>(node_, topics::skill_request(robot_),
                                                                  topics::kCommand);
  reader_ = std::make_unique<decltype(reader_)::element_type>(
      node_, topics::skill_result(robot_), topics::kCommand, [this](const nuno_msgs::msg::SkillResult& msg) {
        std::lock_guard lock(mutex_);
        results_.push_back(msg);
        if (results_.size() > 100) results_.erase(results_.begin());
        changed_.notify_all();
      });
}

SkillClient::~SkillClient() { reader_.reset(); }

std::uint64_t SkillClient::fresh_request_id() {
  const auto ns = static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  const std::uint64_t id = ns ^ (static_cast<std::uint64_t>(::getpid()) << 48);
  return id == 0 ? 1 : id;
}

SkillCall SkillClient::call(nuno_msgs::msg::SkillRequest request, std::chrono::milliseconds timeout) {
  SkillCall call;
  const auto deadline = Clock::now() + timeout;
  const auto interrupted = [&] { return shutdown_ && shutdown_->wait(std::chrono::milliseconds(0)); };
  // A volatile reliable sample reaches only readers matched when it is written.
  while (requests_->matched_readers() == 0 || reader_->matched_writers() == 0) {
    if (Clock::now() > deadline) {
      call.error = "nuno-skills does not serve " + topics::skill_request(robot_) + " on DDS domain " +
                   std::to_string(node_.domain_id()) + " (is it running? same --domain / ROS_DOMAIN_ID and --robot?)";
      return call;
    }
    if (interrupted()) {
      call.error = "interrupted";
      return call;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (request.request_id() == 0) request.request_id(fresh_request_id());
  if (request.header().stamp().sec() == 0 && request.header().stamp().nanosec() == 0)
    request.header().stamp(common::to_time_msg(common::wall_time_s()));
  const auto sent = Clock::now();
  requests_->write(request);
  // Re-sent until answered: just after discovery nuno-skills' reader may not yet know this
  // writer and drop the first sample (a volatile reliable writer's known race). nuno-skills
  // serves a request id once and answers a repeat with the same result.
  auto next_send = sent + kResend;
  std::unique_lock lock(mutex_);
  while (true) {
    const auto it = std::find_if(results_.begin(), results_.end(),
                                 [&](const auto& r) { return r.request_id() == request.request_id(); });
    if (it != results_.end()) {
      call.answered = true;
      call.result = *it;
      call.wall_s = std::chrono::duration<double>(Clock::now() - sent).count();
      results_.erase(it);
      return call;
    }
    if (Clock::now() > deadline) {
      char seconds[32];
      std::snprintf(seconds, sizeof seconds, "%.1f", timeout.count() / 1000.0);
      call.error = "no result for request " + std::to_string(request.request_id()) + " within " + seconds +
                   " s (is nuno-skills still running? a longer --timeout?)";
      return call;
    }
    if (Clock::now() >= next_send) {
      lock.unlock();
      requests_->write(request);
      lock.lock();
      next_send = Clock::now() + kResend;
    }
    changed_.wait_for(lock, std::chrono::milliseconds(20));
    if (shutdown_ && shutdown_->received()) {
      call.error = "interrupted";
      return call;
    }
    lock.unlock();
    const bool stop = interrupted();
    lock.lock();
    if (stop) {
      call.error = "interrupted";
      return call;
    }
  }
}

}  // namespace nuno::skills
