#include "trackpick/line/robot_member.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "trackpick/line/section_link.hpp"

namespace trackpick::line {

RobotMember::RobotMember(int robot, const LineGeometry& geometry) : robot_(robot), g_(geometry) {}

void RobotMember::begin(double s_start_m, double s_exit_m) {
  std::lock_guard<std::mutex> lock(m_);
  s_start_ = s_start_m;
  s_exit_ = s_exit_m;
  state_ = control_.paused() ? "paused" : "running";
}

RobotMember::~RobotMember() { stop_heartbeat(); }

void RobotMember::stop_heartbeat() {
  quit_.store(true);
  if (heartbeat_.joinable()) heartbeat_.join();
}

void RobotMember::attach(dds::LineBus* bus, const SectionLink* link) {
  bus_ = bus;
  link_ = link;
  heartbeat_ = std::thread([this] { heartbeat_loop(); });
}

void RobotMember::heartbeat_loop() {
  while (!quit_.load()) {
    dds::RobotStatus s;
    {
      std::lock_guard<std::mutex> lock(m_);
      s.robot = robot_;
      // commanded to pause but still finishing the part in hand: "pausing"
      s.state = state_ == "paused" && !control_.holding() ? "pausing" : state_;
      s.t_s = t_s_;
      s.travel_m = travel_m_;
      s.s_start_m = s_start_;
      s.s_exit_m = s_exit_;
      s.cycle_s = cycles_ > 0 ? cycle_sum_ / cycles_ : 0.0;
    }
    s.wall_ns = dds::monotonic_ns();
    try {
      if (bus_) bus_->publish(s);
    } catch (const std::exception& e) {
      spdlog::warn("line robot {}: heartbeat: {}", robot_, e.what());
    }
    for (int i = 0; i < 20 && !quit_.load(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void RobotMember::set_state(const std::string& state) {
  std::lock_guard<std::mutex> lock(m_);
  state_ = state;
}

void RobotMember::on_assignment(const dds::LineAssignment& a) {
  const std::int64_t now = dds::monotonic_ns();
  std::lock_guard<std::mutex> lock(m_);
  owner_[a.line_part] = a.robot;
  if (a.reporter == robot_) {
    answer_[a.reporter_local] = a.line_part;
    auto it = local_.find(a.reporter_local);
    if (it != local_.end() && it->second.line_part < 0) {
      it->second.line_part = a.line_part;
      if (it->second.report_ns == a.report_wall_ns)
        it->second.latency_ms = static_cast<double>(now - a.report_wall_ns) * 1e-6;
    }
  }
}

void RobotMember::on_command(const std::string& command, double value) {
  if (command == "end") {
    ended_.store(true);
    return;
  }
  std::lock_guard<std::mutex> lock(m_);
  if (command == "pause") {
    if (!control_.paused()) spdlog::info("line robot {}: pause command", robot_);
    control_.pause();
    if (state_ == "running") state_ = "paused";
  } else if (command == "resume" || command == "start") {
    if (control_.paused()) spdlog::info("line robot {}: {} command", robot_, command);
    control_.resume();
    if (state_ == "paused") state_ = "running";
  } else if (command == "speed") {
    // the line checked the value against the arm (relay_plant_command); its cell holds the cap to
    // the arm's own speed besides
    if (const std::string why = cell::speed_refusal(value, 0.0); !why.empty())
      spdlog::warn("line robot {}: speed command refused: {}", robot_, why);
    else if (value != control_.tool_speed() && control_.set_tool_speed(value))
      spdlog::info("line robot {}: speed command: transfers capped at {} m/s (0: the arm's own)",
                   robot_, value);
  } else {
    spdlog::warn("line robot {}: command '{}' refused", robot_, command);
  }
}

void RobotMember::publish(const dds::PartReport& r) {
  if (!bus_) return;
  try {
    bus_->publish(r);
  } catch (const std::exception& e) {
    spdlog::warn("line robot {}: report: {}", robot_, e.what());
  }
}

void RobotMember::recognized(int part, const std::string& type, double s_m, double travel_m,
                             double t_s) {
  dds::PartReport r;
  r.robot = robot_;
  r.local = part;
  r.event = "recognized";
  r.type = type;
  r.u_m = robot_ * g_.pitch_m + s_m - travel_m;
  r.travel_m = travel_m;
  r.t_s = t_s;
  r.wall_ns = dds::monotonic_ns();
  {
    std::lock_guard<std::mutex> lock(m_);
    Local& l = local_[part];
    l.u = r.u_m;
    l.type = type;
    l.report_ns = r.wall_ns;
  }
  publish(r);
}

cell::LineClaim RobotMember::claim(int part) {
  std::lock_guard<std::mutex> lock(m_);
  const auto a = answer_.find(part);
  if (a == answer_.end()) return cell::LineClaim::undecided;
  const auto o = owner_.find(a->second);
  if (o == owner_.end()) return cell::LineClaim::undecided;
  return o->second == robot_ ? cell::LineClaim::mine : cell::LineClaim::other;
}

void RobotMember::serving(int part, double t_s) {
  dds::PartReport r;
  r.robot = robot_;
  r.local = part;
  r.event = "serving";
  r.t_s = t_s;
  r.wall_ns = dds::monotonic_ns();
  {
    std::lock_guard<std::mutex> lock(m_);
    const auto it = local_.find(part);
    if (it != local_.end()) {
      r.type = it->second.type;
      r.u_m = it->second.u;
      r.line_part = it->second.line_part;
    }
  }
  publish(r);
}

void RobotMember::finished(int part, const cell::PartRecord& rec, int true_id, double t_s) {
  if (rec.cause == cell::FailureCause::for_another_robot) return;  // not this robot's
  dds::PartReport r;
  r.robot = robot_;
  r.local = part;
  r.event = "finished";
  r.t_s = t_s;
  r.type = rec.recognized_type;
  r.outcome = cell::to_string(rec.outcome);
  r.cause = rec.cause == cell::FailureCause::none ? "" : cell::to_string(rec.cause);
  r.reason = rec.failure;
  r.wall_ns = dds::monotonic_ns();
  if (link_ && true_id >= 0) r.true_part = link_->feed_number(true_id, rec.arrival_s);
  {
    std::lock_guard<std::mutex> lock(m_);
    const auto it = local_.find(part);
    if (it != local_.end()) {
      r.u_m = it->second.u;
      r.line_part = it->second.line_part;
      r.latency_ms = it->second.latency_ms;
      if (r.type.empty()) r.type = it->second.type;
    }
    if (rec.outcome == cell::PartOutcome::placed_correct && rec.cycle_s > 0) {
      cycle_sum_ += rec.cycle_s;
      ++cycles_;
    }
  }
  publish(r);
}

void RobotMember::tick(double t_s, double travel_m) {
  std::lock_guard<std::mutex> lock(m_);
  t_s_ = t_s;
  travel_m_ = travel_m;
}

std::vector<double> RobotMember::latencies_ms() const {
  std::lock_guard<std::mutex> lock(m_);
  std::vector<double> out;
  for (const auto& [id, l] : local_)
    if (l.latency_ms >= 0) out.push_back(l.latency_ms);
  return out;
}

}  // namespace trackpick::line
