#include "trackpick/cell/part_registry.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "trackpick/common/error.hpp"

namespace trackpick::cell {

const char* to_string(PartState s) noexcept {
  switch (s) {
    case PartState::arrived:
      return "arrived";
    case PartState::recognized:
      return "recognized";
    case PartState::planned:
      return "planned";
    case PartState::approach:
      return "approach";
    case PartState::track:
      return "track";
    case PartState::close:
      return "close";
    case PartState::lift:
      return "lift";
    case PartState::verify:
      return "verify";
    case PartState::place:
      return "place";
    case PartState::placed:
      return "placed";
    case PartState::passed:
      return "passed";
    case PartState::missed:
      return "missed";
    case PartState::dropped:
      return "dropped";
    case PartState::recover:
      return "recover";
  }
  return "?";
}

bool is_final(PartState s) noexcept {
  return s == PartState::placed || s == PartState::passed || s == PartState::missed ||
         s == PartState::dropped;
}

PartState final_state(PartOutcome o) noexcept {
  switch (o) {
    case PartOutcome::placed_correct:
    case PartOutcome::placed_wrong:
      return PartState::placed;
    case PartOutcome::missed:
      return PartState::missed;
    case PartOutcome::dropped:
      return PartState::dropped;
    case PartOutcome::passed:
    case PartOutcome::pending:
      break;
  }
  return PartState::passed;
}

int PartRegistry::arrive(double t_s, std::int64_t counts) {
  PartEntry e;
  e.id = next_id_++;
  e.arrival_s = t_s;
  e.arrival_counts = counts;
  e.timeline.push_back({PartState::arrived, t_s});
  parts_.push_back(std::move(e));
  notify(parts_.back());
  return parts_.back().id;
}

const PartEntry* PartRegistry::find(int id) const noexcept {
  const auto it =
      std::find_if(parts_.begin(), parts_.end(), [id](const PartEntry& e) { return e.id == id; });
  return it == parts_.end() ? nullptr : &*it;
}

PartEntry& PartRegistry::entry(int id) {
  const PartEntry* e = find(id);
  if (!e) throw Error(fmt::format("part registry: no part {}", id));
  return const_cast<PartEntry&>(*e);
}

const PartEntry& PartRegistry::at(int id) const {
  const PartEntry* e = find(id);
  if (!e) throw Error(fmt::format("part registry: no part {}", id));
  return *e;
}

void PartRegistry::set_state(int id, PartState s, double t_s) {
  if (change(id, s, t_s)) notify(at(id));
}

bool PartRegistry::change(int id, PartState s, double t_s) {
  PartEntry& e = entry(id);
  if (e.finished())
    throw Error(fmt::format("part registry: part {} is {} already; it cannot become {}", id,
                            to_string(e.state), to_string(s)));
  if (s == PartState::arrived)
    throw Error(fmt::format("part registry: part {} cannot arrive again", id));
  if (s == e.state) return false;
  e.state = s;
  e.timeline.push_back({s, t_s});
  return true;
}

void PartRegistry::recognized(int id, const std::string& type, const Pose& T_base_part,
                              std::int64_t counts, double t_s) {
  const bool changed = change(id, PartState::recognized, t_s);
  PartEntry& e = entry(id);
  e.type = type;
  e.has_pose = true;
  e.T_base_part = T_base_part;
  e.pose_counts = counts;
  if (changed) notify(e);
}

void PartRegistry::finish(int id, PartState s, PartOutcome outcome, FailureCause cause,
                          const std::string& detail, double t_s) {
  if (!is_final(s))
    throw Error(fmt::format("part registry: {} is no final state (part {})", to_string(s), id));
  const bool changed = change(id, s, t_s);
  PartEntry& e = entry(id);
  e.outcome = outcome;
  e.cause = cause;
  e.detail = detail;
  if (changed) notify(e);
}

void PartRegistry::forget(int id) {
  if (const PartEntry* e = find(id)) notify(*e, true);
  parts_.erase(
      std::remove_if(parts_.begin(), parts_.end(), [id](const PartEntry& e) { return e.id == id; }),
      parts_.end());
}

std::vector<PartOnBelt> parts_on_belt(const PartRegistry& registry, int except,
                                      const tracking::BeltFrame& belt, std::int64_t counts_now,
                                      double counts_per_metre, double s_max) {
  std::vector<PartOnBelt> out;
  if (!(counts_per_metre > 0)) return out;
  for (const PartEntry& e : registry.parts()) {
    if (e.id == except || !e.has_pose) continue;
    switch (e.state) {
      case PartState::placed:
      case PartState::dropped:
      case PartState::lift:
      case PartState::verify:
      case PartState::place:
        continue;
      default:
        break;
    }
    const double travel = static_cast<double>(counts_now - e.pose_counts) / counts_per_metre;
    Pose T = e.T_base_part;
    T.translation() += travel * belt.direction;
    if (belt.s_of(T.translation()) > s_max) continue;
    out.push_back(PartOnBelt{e.id, e.type, T});
  }
  return out;
}

int PartRegistry::in_flight() const noexcept {
  return static_cast<int>(std::count_if(parts_.begin(), parts_.end(),
                                        [](const PartEntry& e) { return !e.finished(); }));
}

}  // namespace trackpick::cell
