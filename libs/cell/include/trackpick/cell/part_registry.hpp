#pragma once
/// @file Every part the line has seen, with its record and its state: what the cell's tasks
/// (the light-sensor watch, the recognition, the interception, the place) read and update, so
/// that each part on the belt has a state even while the arm serves another, and several parts
/// can be in flight. Owned by the line; the tasks refer to a part by its id.
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "trackpick/cell/run_summary.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::cell {

/// The final state of a part that ended with `o` (placed, missed, dropped; passed otherwise).
PartState final_state(PartOutcome o) noexcept;

/// One part on the line.
struct PartEntry {
  int id = 0;                       ///< 1, 2, ... in light-sensor order
  double arrival_s = 0.0;           ///< light-sensor edge [s]
  std::int64_t arrival_counts = 0;  ///< encoder counts when the edge was seen
  std::string type;                 ///< once recognized ("" before)
  bool has_pose = false;
  Pose T_base_part = Pose::Identity();  ///< recognized pose (base frame) ...
  std::int64_t pose_counts = 0;         ///< ... at this encoder count (the belt carries it on)
  PartState state = PartState::arrived;
  PartOutcome outcome = PartOutcome::pending;
  FailureCause cause = FailureCause::none;
  std::string detail;                    ///< the cause's detail text
  std::vector<PartTransition> timeline;  ///< every state, from `arrived`
  bool finished() const noexcept { return is_final(state); }
};

/// The line's parts. Ids are never reused; a record stays after its part finished (the summary
/// reads it), except an edge that turned out to be no part (forget()).
class PartRegistry {
 public:
  /// Told of every change after it is made: a part arrived, changed state (its timeline's last
  /// entry), finished, or was forgotten (`forgotten`; the registry still holds it then).
  using Observer = std::function<void(const PartRegistry&, const PartEntry&, bool forgotten)>;
  void set_observer(Observer observer) { observer_ = std::move(observer); }
  /// A new part seen at the light sensor at `t_s` with the encoder at `counts`.
  /// @return its id.
  int arrive(double t_s, std::int64_t counts);
  /// Move part `id` to `s` at `t_s` (a repeat of its current state is kept once).
  /// @throws Error for an unknown id, a part already in a final state, or `arrived` again.
  void set_state(int id, PartState s, double t_s);
  /// Its recognized type and pose, stamped with the encoder count; the state `recognized`.
  void recognized(int id, const std::string& type, const Pose& T_base_part, std::int64_t counts,
                  double t_s);
  /// The final state `s` (placed, passed, missed, dropped) with the outcome and its cause.
  /// @throws Error when `s` is not final (or as set_state).
  void finish(int id, PartState s, PartOutcome outcome, FailureCause cause,
              const std::string& detail, double t_s);
  /// Drop the record of `id` (a light-sensor edge of the previous part itself, not a part).
  void forget(int id);
  /// @throws Error for an unknown id.
  const PartEntry& at(int id) const;
  bool contains(int id) const noexcept { return find(id) != nullptr; }
  /// Every part kept, in arrival order.
  const std::deque<PartEntry>& parts() const noexcept { return parts_; }
  /// Parts not in a final state.
  int in_flight() const noexcept;

 private:
  const PartEntry* find(int id) const noexcept;
  PartEntry& entry(int id);
  bool change(int id, PartState s, double t_s);  // set_state without telling the observer
  void notify(const PartEntry& e, bool forgotten = false) const {
    if (observer_) observer_(*this, e, forgotten);
  }
  std::deque<PartEntry> parts_;
  Observer observer_;
  int next_id_ = 1;
};

/// A part the line knows lying on the belt.
struct PartOnBelt {
  int id = 0;
  std::string type;
  Pose T_base_part = Pose::Identity();  ///< carried along the belt to the given count
};

/// The parts of `registry` still on the belt besides part `except`: recognized, neither taken
/// off it (placed, dropped, or in the hand: lift, verify, place) nor carried past `s_max` along
/// `belt`; their poses carried from their stamps to the encoder count `counts_now`
/// (`counts_per_metre`, > 0; else none).
std::vector<PartOnBelt> parts_on_belt(const PartRegistry& registry, int except,
                                      const tracking::BeltFrame& belt, std::int64_t counts_now,
                                      double counts_per_metre, double s_max);

}  // namespace trackpick::cell
