#pragma once
/// @file A robot cell as one of several along one belt (`trackpick line`, docs/line.md): the
/// line's coordinator decides which robot takes which part. The continuous line
/// (continuous_line.cpp) tells its member every part it recognized, takes only the parts the
/// member says are its own, and reports what became of them; the member (libs/line) carries that
/// to the coordinator. No transport here: the calls are the cell's thread's, and must not wait.
#include <string>

#include "trackpick/cell/run_summary.hpp"

namespace trackpick::cell {

/// Whose a part is.
enum class LineClaim : unsigned char {
  mine,       ///< assigned to this robot: the scheduler may take it
  other,      ///< assigned to another robot: it passes here
  undecided,  ///< no assignment yet
};

class LineMember {
 public:
  virtual ~LineMember() = default;
  /// The continuous line begins: its tracking window spans [s_start_m, s_exit_m] along the belt.
  virtual void begin(double s_start_m, double s_exit_m) = 0;
  /// The part of record `part` was recognized as `type` at belt coordinate `s_m` (its pose along
  /// the belt in this cell's frame, at the frame's capture `t_s`), when the belt had travelled
  /// `travel_m` since the run began.
  virtual void recognized(int part, const std::string& type, double s_m, double travel_m,
                          double t_s) = 0;
  /// Whose part `part` is now (cheap: called every scheduler tick).
  virtual LineClaim claim(int part) = 0;
  /// The arm begins to serve `part` at cell time `t_s`.
  virtual void serving(int part, double t_s) = 0;
  /// The record of `part` finished here (its outcome, cause and text as the summary has them);
  /// `true_id` the simulator's body of it (-1 on a real cell or when unknown).
  virtual void finished(int part, const PartRecord& rec, int true_id, double t_s) = 0;
  /// Cell time passes (the looker's tick): `travel_m` the belt's travel since the run began.
  virtual void tick(double t_s, double travel_m) = 0;
  /// The coordinator ended the line: the cell ends its run (its parts are all finished).
  virtual bool ended() const = 0;
};

}  // namespace trackpick::cell
