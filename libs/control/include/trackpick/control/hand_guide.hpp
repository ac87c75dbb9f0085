#pragma once
/// @file Teaching by touching (thesis §4.4.1): the operator pushes the arm; the push is detected
/// from the encoder error δq = q - q_ref mapped to the tool, δx = J(q) δq (eq. 4-2), with gravity
/// compensation (the core's feed-forward) and static-friction compensation. Above a threshold the
/// reference follows the push through the OTG: in translation mode the position follows and the
/// orientation is held (IK with the held orientation); in rotation mode the orientation follows
/// and the position is held. When the push ends the reference comes smoothly to rest.
/// Poses are recorded by name into a TeachDb (YAML file) by the application.
#include <map>
#include <string>

#include "trackpick/control/motion_skills.hpp"

namespace trackpick::control {

/// Which part of the tool pose the operator guides.
enum class GuideMode : std::uint8_t { translation, rotation };

/// Settings of hand guiding. Numbers assumed (no thesis values): see each field.
struct HandGuideConfig {
  GuideMode mode = GuideMode::translation;
  double threshold_m = 0.001;     ///< |δx| position threshold [m] (assumed: above encoder and
                                  ///< tracking noise, below what a light push gives)
  double threshold_rad = 0.01;    ///< |δx| rotation threshold [rad] (assumed, as above)
  double v_max = 0.15;            ///< guided tool speed [m/s] (assumed: a third of table 4-1's
                                  ///< 0.5 m/s, for an operator at the arm)
  double a_max = 0.5, j_max = 5;  ///< [m/s^2], [m/s^3] (assumed)
  double w_max = 0.5, dw_max = 1.5, jw_max = 15;  ///< rotation limits (assumed)
  JointVector friction = JointVector::Zero();  ///< static friction compensation [N m] (robot model)
  double friction_speed = 0.01;  ///< joint reference speed below which the push gets static
                                 ///< friction help [rad/s] (assumed)
  /// Joint stiffness while guiding [N m/rad], per joint (0: as stiff as the core's gains; see
  /// JointController::update_compliant). Only the joints that carry the guided part are
  /// softened: the first four (shoulder, elbow: the tool position) in translation mode, the
  /// wrist (5-7: the orientation) in rotation mode; the others stay stiff so that the held part
  /// is not deflected (with every joint soft a 15 N push tilts the light wrist by ~3 deg).
  /// (The stiff joints of rotation mode are given explicitly: at the core's stiffness a torque-
  /// level PD excites the light counter-rotation of the coaxial joints 1 and 3 at 1 kHz.)
  /// Assumed values: soft enough that a 30 N push (18 N m at the shoulder) or a 2.5 N m twist
  /// deflects the tool beyond the thresholds, stiff enough that the joints' static friction
  /// (table in data/robot, up to 3 N m) cannot hold a released joint deflected beyond them.
  JointVector translation_stiffness = (JointVector() << 5000, 5000, 3000, 3000, 0, 0, 0).finished();
  JointVector rotation_stiffness =
      (JointVector() << 5000, 5000, 3000, 3000, 150, 150, 100).finished();
};

/// The hand-guiding skill; runs until stopped.
class HandGuide final : public ActiveSkill {
 public:
  explicit HandGuide(const HandGuideConfig& config);
  /// Application thread, before start(): guiding mode.
  void set_mode(GuideMode mode) noexcept { config_.mode = mode; }
  SkillId id() const noexcept override { return SkillId::hand_guide; }
  bool start(const SkillContext& ctx) noexcept override;
  SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept override;
  const char* error() const noexcept override { return error_; }
  /// The push is above the threshold (atomic; for tools and tests).
  bool pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }
  /// Tool displacement δx of the last cycle (position part) [m].
  double push_magnitude() const noexcept { return push_.load(std::memory_order_relaxed); }

 private:
  HandGuideConfig config_;
  Eigen::Matrix3d R_ref_ = Eigen::Matrix3d::Identity();
  Vector6d held_ = Vector6d::Zero();  // held coordinates (orientation or position part)
  const char* error_ = "";
  std::atomic<bool> pushed_{false};
  std::atomic<double> push_{0};
  motion::Otg<6> otg_;
  motion::OtgInput<6> in_;
  motion::OtgOutput<6> out_;
};

/// A taught pose.
struct TaughtPose {
  Pose T_base_tool = Pose::Identity();
  JointVector q = JointVector::Zero();
};

/// Named taught poses stored in a YAML file: `poses: {name: {position: [x,y,z] (m),
/// rotvec: [rx,ry,rz] (rad), q: [7 x rad]}}`. Not real-time (setup/application thread).
class TeachDb {
 public:
  /// Record (or overwrite) `name`.
  void record(const std::string& name, const TaughtPose& pose);
  bool has(const std::string& name) const { return poses_.count(name) != 0; }
  /// @throws Error naming the pose when absent.
  const TaughtPose& at(const std::string& name) const;
  const std::map<std::string, TaughtPose>& poses() const noexcept { return poses_; }
  /// @throws Error naming the file on I/O failure.
  void save(const std::string& path) const;
  /// @throws ConfigError naming file and field on malformed content.
  static TeachDb load(const std::string& path);

 private:
  std::map<std::string, TaughtPose> poses_;
};

}  // namespace trackpick::control
