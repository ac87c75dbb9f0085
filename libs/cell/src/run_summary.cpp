#include "trackpick/cell/run_summary.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <system_error>

#include "trackpick/common/error.hpp"

namespace trackpick::cell {

Eigen::Vector3d symmetric_equivalent_origin(const perception::Symmetry& sym,
                                            const Eigen::Vector3d& com_part, const Pose& T_est,
                                            const Pose& T_true) {
  // the estimate's origin in the true part frame; each equivalent's origin is com + S (0 - com)
  const Eigen::Vector3d p =
      T_true.linear().transpose() * (T_est.translation() - T_true.translation());
  const Eigen::Vector3d q = p - com_part;
  const Eigen::Vector3d a = sym.axis.normalized();
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_w = -com_part;
  auto consider = [&](const Eigen::Matrix3d& S) {
    Eigen::Vector3d w = S * -com_part;  // the equivalent's origin, from the COM
    if (sym.continuous) {
      // any rotation about the axis through the COM: the point of the origin's circle nearest
      // to the estimate (in the estimate's direction round the axis)
      const double w_ax = w.dot(a), w_r = (w - w_ax * a).norm();
      const Eigen::Vector3d q_rad = q - q.dot(a) * a;
      const Eigen::Vector3d w_rad = w - w_ax * a;
      const Eigen::Vector3d dir = q_rad.norm() > 1e-12   ? Eigen::Vector3d(q_rad.normalized())
                                  : w_rad.norm() > 1e-12 ? Eigen::Vector3d(w_rad.normalized())
                                                         : Eigen::Vector3d::Zero();
      w = w_ax * a + w_r * dir;
    }
    const double d = (q - w).norm();
    if (d < best) {
      best = d;
      best_w = w;
    }
  };
  consider(Eigen::Matrix3d::Identity());
  for (const Eigen::Matrix3d& S : sym.discrete) consider(S);
  return com_part + best_w;
}

double symmetric_translation_error(const perception::Symmetry& sym, const Eigen::Vector3d& com_part,
                                   const Pose& T_est, const Pose& T_true) {
  const Eigen::Vector3d p =
      T_true.linear().transpose() * (T_est.translation() - T_true.translation());
  return (p - symmetric_equivalent_origin(sym, com_part, T_est, T_true)).norm();
}

Scenario parse_scenario(const std::string& text) {
  if (text == "static") return Scenario::static_fetch;
  if (text == "eye-to-hand") return Scenario::eye_to_hand;
  if (text == "eye-in-hand") return Scenario::eye_in_hand;
  throw Error("unknown scenario '" + text + "' (valid: static, eye-to-hand, eye-in-hand)");
}

const char* to_string(Scenario s) noexcept {
  switch (s) {
    case Scenario::static_fetch:
      return "static";
    case Scenario::eye_to_hand:
      return "eye-to-hand";
    case Scenario::eye_in_hand:
      return "eye-in-hand";
  }
  return "?";
}

const char* to_string(PartOutcome o) noexcept {
  switch (o) {
    case PartOutcome::placed_correct:
      return "placed_correct";
    case PartOutcome::placed_wrong:
      return "placed_wrong";
    case PartOutcome::passed:
      return "passed";
    case PartOutcome::dropped:
      return "dropped";
    case PartOutcome::missed:
      return "missed";
    case PartOutcome::pending:
      return "pending";
  }
  return "?";
}

const char* to_string(FailureCause c) noexcept {
  switch (c) {
    case FailureCause::none:
      return "none";
    case FailureCause::no_kinect_frame:
      return "no_kinect_frame";
    case FailureCause::not_recognized:
      return "not_recognized";
    case FailureCause::no_grasp:
      return "no_grasp";
    case FailureCause::no_place:
      return "no_place";
    case FailureCause::unreachable:
      return "unreachable";
    case FailureCause::outside_window:
      return "outside_window";
    case FailureCause::window_too_short:
      return "window_too_short";
    case FailureCause::passed_exit:
      return "passed_exit";
    case FailureCause::part_lost:
      return "part_lost";
    case FailureCause::device_unavailable:
      return "device_unavailable";
    case FailureCause::motion_failed:
      return "motion_failed";
    case FailureCause::timed_out:
      return "timed_out";
    case FailureCause::safety_stop:
      return "safety_stop";
    case FailureCause::gripper_failed:
      return "gripper_failed";
    case FailureCause::closed_on_nothing:
      return "closed_on_nothing";
    case FailureCause::regrasp:
      return "regrasp";
    case FailureCause::object_lost:
      return "object_lost";
    case FailureCause::placed_wrong:
      return "placed_wrong";
    case FailureCause::not_on_platform:
      return "not_on_platform";
    case FailureCause::no_webcam_frame:
      return "no_webcam_frame";
    case FailureCause::beam_blocked:
      return "beam_blocked";
    case FailureCause::not_arrived:
      return "not_arrived";
    case FailureCause::for_another_robot:
      return "for_another_robot";
    case FailureCause::paused:
      return "paused";
  }
  return "?";
}

bool is_missed(FailureCause c) noexcept {
  return c == FailureCause::window_too_short || c == FailureCause::passed_exit ||
         c == FailureCause::paused;
}

void record_failure(RunSummary& summary, PartRecord& rec, FailureCause cause,
                    const std::string& detail) {
  rec.cause = cause;
  rec.failure = detail.empty() ? to_string(cause) : detail;
  ++summary.failures[cause];
}

void finalize_counts(RunSummary& s) {
  s.parts_placed_correct = s.parts_placed_wrong = s.parts_missed = s.parts_dropped = 0;
  double cycle_sum = 0;
  int cycles = 0;
  for (const auto& p : s.parts) {
    switch (p.outcome) {
      case PartOutcome::placed_correct:
        ++s.parts_placed_correct;
        cycle_sum += p.cycle_s;
        ++cycles;
        break;
      case PartOutcome::placed_wrong:
        ++s.parts_placed_wrong;
        break;
      case PartOutcome::passed:
      case PartOutcome::missed:
        ++s.parts_missed;
        break;
      case PartOutcome::dropped:
        ++s.parts_dropped;
        break;
      case PartOutcome::pending:
        break;
    }
  }
  s.mean_cycle_s = cycles > 0 ? cycle_sum / cycles : 0.0;
  // placed correctly per minute of cell time, the first arrival to the last outcome
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
  for (const auto& p : s.parts) {
    if (p.outcome == PartOutcome::pending || p.cause == FailureCause::not_arrived) continue;
    t0 = std::min(t0, p.arrival_s);
    t1 = std::max(t1, p.arrival_s + p.cycle_s);
  }
  s.parts_per_minute = t1 > t0 ? 60.0 * s.parts_placed_correct / (t1 - t0) : 0.0;
}

namespace {

nlohmann::json optional_number(double v) {
  return v < 0 ? nlohmann::json(nullptr) : nlohmann::json(v);
}

}  // namespace

namespace {

// one part's record as summary.json's parts[] holds it
nlohmann::json part_json(const PartRecord& p, Scenario scenario) {
  const bool tracking = scenario != Scenario::static_fetch;
  nlohmann::json j =
      nlohmann::json({{"index", p.index},
                      {"true_type", p.true_type},
                      {"recognized_type", p.recognized_type},
                      {"stable_pose", p.stable_pose},
                      {"confidence", p.confidence},
                      {"translation_error_mm", optional_number(p.translation_error_mm)},
                      {"rotation_error_deg", optional_number(p.rotation_error_deg)},
                      {"recognition_attempts", p.recognition_attempts},
                      {"grasp_attempts", p.grasp_attempts},
                      {"outcome", to_string(p.outcome)},
                      {"cause", p.cause == FailureCause::none ? nlohmann::json(nullptr)
                                                              : nlohmann::json(to_string(p.cause))},
                      {"failure", p.failure},
                      {"arrival_s", p.arrival_s},
                      {"cycle_s", p.cycle_s},
                      {"recognition_ms", p.recognition_ms},
                      {"verification", p.verification},
                      {"verification_skew_deg", std::isfinite(p.verification_skew_deg)
                                                    ? nlohmann::json(p.verification_skew_deg)
                                                    : nlohmann::json(nullptr)},
                      {"corrected", p.corrected},
                      {"part_contacts", p.part_contacts}});
  if (!p.states.empty()) {
    auto& states = j["states"] = nlohmann::json::array();
    for (const PartTransition& x : p.states)
      states.push_back({{"state", to_string(x.state)}, {"t_s", x.t_s}});
  }
  if (tracking) {
    j["peak_tool_speed_mps"] = optional_number(p.peak_tool_speed_mps);
    j["grasp_travel_m"] = optional_number(p.grasp_travel_m);
    j["track_s"] = optional_number(p.track_s);
    j["belt_travel_lifting_m"] = optional_number(p.belt_travel_lifting_m);
  }
  if (scenario == Scenario::eye_in_hand) {
    j["webcam_updates"] = p.webcam_updates;
    j["belt_yaw_correction_deg"] = std::isfinite(p.belt_yaw_correction_deg)
                                       ? nlohmann::json(p.belt_yaw_correction_deg)
                                       : nlohmann::json(nullptr);
  }
  return j;
}

}  // namespace

std::string summary_json(const RunSummary& s) {
  nlohmann::json j;
  j["scenario"] = to_string(s.scenario);
  j["seed"] = s.seed;
  j["parts_requested"] = s.parts_requested;
  j["parts_fed"] = s.parts_fed;
  j["parts_picked"] = s.parts_picked;
  j["parts_placed_correct"] = s.parts_placed_correct;
  j["parts_placed_wrong"] = s.parts_placed_wrong;
  j["parts_missed"] = s.parts_missed;
  if (s.parts_passed_on > 0) j["parts_passed_on"] = s.parts_passed_on;
  j["parts_dropped"] = s.parts_dropped;
  j["grasp_retries"] = s.grasp_retries;
  j["recognition_retries"] = s.recognition_retries;
  j["safety_stops"] = s.safety_stops;
  j["collisions"] = s.collisions;
  j["part_contacts"] = s.part_contacts;
  j["mean_cycle_s"] = s.mean_cycle_s;
  j["parts_per_minute"] = s.parts_per_minute;
  j["belt_stops"] = s.belt_stops;
  j["pauses"] = s.pauses;
  j["paused_s"] = s.paused_s;
  j["continuous"] = s.continuous;
  j["sim_time_s"] = s.sim_time_s;
  j["wall_time_s"] = s.wall_time_s;
  j["interrupted"] = s.interrupted;
  j["stop_reason"] = s.stop_reason;
  j["failures"] = nlohmann::json::object();
  for (const auto& [cause, n] : s.failures) j["failures"][to_string(cause)] = n;
  j["verified_correct"] = s.verified_correct;
  j["verified_skewed"] = s.verified_skewed;
  j["corrected"] = s.corrected;
  const bool tracking = s.scenario != Scenario::static_fetch;
  if (tracking) {
    j["belt_speed_mps"] = s.belt_speed_mps;
    j["velocity_ratio"] = s.velocity_ratio;
    j["velocity_ratio_cap"] = s.velocity_ratio_cap;
    j["strategy"] = s.strategy;
  }
  {
    const FaultRecord& f = s.faults;
    j["faults"] = {{"spec", f.spec},
                   {"drop_fraction", f.drop_fraction},
                   {"latency_s", f.latency_s},
                   {"belt_speed_change", f.belt_speed_change},
                   {"extrinsic_translation_m", f.extrinsic_translation_m},
                   {"extrinsic_rotation_deg", f.extrinsic_rotation_deg},
                   {"seed", f.seed},
                   {"kinect_frames", f.kinect_frames},
                   {"kinect_dropped", f.kinect_dropped},
                   {"webcam_frames", f.webcam_frames},
                   {"webcam_dropped", f.webcam_dropped},
                   {"belt_factor_min", f.belt_factor_min},
                   {"belt_factor_max", f.belt_factor_max},
                   {"extrinsic_applied_mm", f.extrinsic_applied_mm},
                   {"extrinsic_applied_deg", f.extrinsic_applied_deg}};
  }
  auto& parts = j["parts"] = nlohmann::json::array();
  for (const auto& p : s.parts) parts.push_back(part_json(p, s.scenario));
  return j.dump(2) + "\n";
}

void write_summary(const std::filesystem::path& path, const RunSummary& s) {
  const std::string text = summary_json(s);
  const std::filesystem::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error("cannot write " + tmp.string());
    out << text;
    out.flush();
    if (!out) throw Error("cannot write " + tmp.string() + " (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error("cannot replace " + path.string() + ": " + ec.message());
  }
}

PartLog::PartLog(std::filesystem::path path) : path_(std::move(path)) {
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error("cannot write " + path_.string());
}

void PartLog::append(const PartRecord& p, Scenario scenario) {
  out_ << part_json(p, scenario).dump() << '\n';
  out_.flush();
  if (!out_) throw Error("cannot write " + path_.string() + " (disk full?)");
  ++lines_;
}

}  // namespace trackpick::cell
