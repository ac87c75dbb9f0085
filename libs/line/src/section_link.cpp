#include "trackpick/line/section_link.hpp"

#include <fmt/format.h>

#include <chrono>

#include "trackpick/common/error.hpp"

namespace trackpick::line {

namespace {
constexpr double kLiftedM = 0.02;       // a held part this far above where it rode: picked
constexpr double kStuckS = 10.0;        // on the running belt, not 5 cm further in this long: stuck
constexpr double kHeldTooLongS = 30.0;  // held this long: left in the gripper
}  // namespace

SectionLink::SectionLink(int section, const LineGeometry& geometry,
                         std::function<void(const dds::SectionFlow&)> publish,
                         const std::atomic<bool>* ended)
    : section_(section), g_(geometry), publish_(std::move(publish)), ended_(ended) {
  out_.section = section;
}

void SectionLink::on_flow(const dds::SectionFlow& flow) {
  if (flow.section != section_ - 1) return;
  {
    std::lock_guard<std::mutex> lock(m_);
    for (const dds::LinePart& p : flow.exits) incoming_.push_back(p);
    upstream_progress_ = std::max(upstream_progress_, flow.progress_s);
  }
  cv_.notify_all();
}

int SectionLink::feed_number(int slot, double t_s) const {
  std::lock_guard<std::mutex> lock(m_);
  int feed = -1;
  for (const History& h : history_)
    if (h.slot == slot && h.since_s <= t_s + 1e-9) feed = h.feed;
  return feed;
}

void SectionLink::flush(double t, bool done) {
  out_.progress_s = done ? kDone : t;
  if (publish_) publish_(out_);
  out_.exits.clear();
  out_.events.clear();
}

void SectionLink::before_step(sim::World& w) {
  const double t = w.time_s();
  const double lag = g_.lag_s();
  if (slots_.empty()) slots_.resize(w.parts().size());
  std::vector<dds::LinePart> due;
  {
    std::unique_lock<std::mutex> lock(m_);
    if (upstream_progress_ < t - lag) {
      // downstream must not wait on this section while it waits
      lock.unlock();
      flush(t, false);
      next_flush_s_ = t + 0.05;
      lock.lock();
      const auto w0 = std::chrono::steady_clock::now();
      while (upstream_progress_ < t - lag && !(ended_ && ended_->load()))
        cv_.wait_for(lock, std::chrono::milliseconds(50));
      wait_wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    }
    while (!incoming_.empty() && incoming_.front().t_s + lag <= t + 1e-9) {
      due.push_back(std::move(incoming_.front()));
      incoming_.pop_front();
    }
  }
  for (const dds::LinePart& p : due) {
    const int type = w.part_type_index(p.type);
    if (type < 0)
      throw Error(
          fmt::format("line section {}: part {} of unknown type '{}'", section_, p.part, p.type));
    int slot = -1;
    if (!p.has_pose) {
      slot = w.spawn_part(type, g_.entry_x_m, p.lateral_m, p.yaw_rad, p.stable_pose);
    } else {
      slot = w.spawn_part(type, g_.entry_x_m, 0.0, 0.0, 0);
      if (slot >= 0) {
        Pose T = p.T_belt_part;
        T.translation().x() += g_.entry_x_m;
        w.place_part(slot, w.T_world_belt() * T);
      }
    }
    if (slot < 0)
      throw Error(fmt::format(
          "line section {}: no free body of type '{}' for part {} (the world's pool is exhausted)",
          section_, p.type, p.part));
    slots_[static_cast<std::size_t>(slot)] = {p.part, sim::PartPhase::kOnBelt, false, t};
    {
      std::lock_guard<std::mutex> lock(m_);
      history_.push_back({slot, p.part, t});
    }
    ++parts_in_;
  }
  // what the world did with the parts since the last step
  const auto& parts = w.parts();
  const Pose T_belt_world = w.T_world_belt().inverse();
  for (std::size_t s = 0; s < parts.size(); ++s) {
    Slot& sl = slots_[s];
    if (sl.feed < 0 || sl.since_s >= t) continue;  // none, or its state not yet stepped
    const sim::PartState& ps = parts[s];
    const Pose T_bp = T_belt_world * ps.T_world_part;
    if (sl.z_rest < 0) {
      sl.z_rest = T_bp.translation().z();
      sl.moved_x = T_bp.translation().x();
      sl.moved_t = t;
    }
    // picked: held by the gripper and lifted off the belt (a hand passing close by a part while
    // it holds another is not a pick)
    if (ps.phase == sim::PartPhase::kHeld && !sl.held &&
        T_bp.translation().z() > sl.z_rest + kLiftedM) {
      sl.held = true;
      out_.events.push_back({sl.feed, "held", "", t});
    }
    // left in the gripper (a cycle holds a part a few seconds)
    if (ps.phase == sim::PartPhase::kHeld) {
      if (sl.held_since < 0) sl.held_since = t;
      if (!sl.stuck && t - sl.held_since > kHeldTooLongS) {
        sl.stuck = true;
        out_.events.push_back({sl.feed, "kept", "", t});
      }
    } else {
      sl.held_since = -1;
    }
    // stuck: left on the conveyor's frame or against something, no longer carried
    if (ps.phase == sim::PartPhase::kOnBelt && !sl.stuck) {
      if (T_bp.translation().x() > sl.moved_x + 0.05 || w.belt_speed() < 0.5 * g_.belt_speed_mps) {
        sl.moved_x = T_bp.translation().x();
        sl.moved_t = t;
      } else if (t - sl.moved_t > kStuckS) {
        sl.stuck = true;
        out_.events.push_back({sl.feed, "stuck", "", t});
      }
    }
    if (ps.phase == sim::PartPhase::kMissed && sl.phase != sim::PartPhase::kMissed)
      out_.events.push_back({sl.feed, "fell", "", t});
    sl.phase = ps.phase;
    if (ps.phase == sim::PartPhase::kParked) {  // taken off a platform, or recycled off the floor
      sl.feed = -1;
      continue;
    }
    if (ps.phase != sim::PartPhase::kOnBelt) continue;
    Pose T = T_bp;
    if (T.translation().x() < g_.exit_x_m) continue;
    T.translation().x() -= g_.exit_x_m;
    dds::LinePart e;
    e.part = sl.feed;
    e.type = w.part_types()[static_cast<std::size_t>(ps.type)].name;
    e.has_pose = true;
    e.T_belt_part = T;
    e.t_s = t;
    out_.exits.push_back(std::move(e));
    w.park_part(static_cast<int>(s));
    sl = Slot{};
    ++parts_out_;
  }
  const auto& placements = w.placements();
  for (; placements_seen_ < placements.size(); ++placements_seen_) {
    const sim::PlacementEvent& e = placements[placements_seen_];
    const int feed = e.part >= 0 && e.part < static_cast<int>(slots_.size())
                         ? slots_[static_cast<std::size_t>(e.part)].feed
                         : -1;
    if (feed < 0) continue;
    const auto& platforms = w.config().platforms;
    out_.events.push_back({feed, "placed",
                           e.platform >= 0 && e.platform < static_cast<int>(platforms.size())
                               ? platforms[static_cast<std::size_t>(e.platform)].name
                               : "",
                           e.time_s});
  }
  if (t >= next_flush_s_) {
    next_flush_s_ = t + 0.05;
    flush(t, false);
  }
}

void SectionLink::finish() {
  if (finished_) return;
  finished_ = true;
  flush(0, true);
}

}  // namespace trackpick::line
