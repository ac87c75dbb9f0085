#include "trackpick/control/hand_guide.hpp"

#include <cmath>
#include <fstream>

#include <yaml-cpp/yaml.h>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/arm_kinematics.hpp"

namespace trackpick::control {

HandGuide::HandGuide(const HandGuideConfig& config)
    : config_(config), otg_(1e-9 * static_cast<double>(kPeriodNs)) {
  if (!(config.threshold_m > 0 && config.threshold_rad > 0 && config.v_max > 0 &&
        config.a_max > 0 && config.j_max > 0 && config.w_max > 0 && config.dw_max > 0 &&
        config.jw_max > 0 && (config.translation_stiffness.array() >= 0).all() &&
        (config.rotation_stiffness.array() >= 0).all())) {
    throw Error("hand guide: thresholds and limits must be > 0 (stiffnesses >= 0)");
  }
}

bool HandGuide::start(const SkillContext& ctx) noexcept {
  Pose T0;
  Jacobian J;
  ctx.kinematics->tool_and_jacobian_at(ctx.last_ref->q, T0, J);
  R_ref_ = T0.linear();
  held_ = tool_coordinates(T0, R_ref_);
  const Vector6d xd = J * ctx.last_ref->qd;
  for (std::size_t k = 0; k < 6; ++k) {
    const int i = static_cast<int>(k);
    in_.current_position[k] = held_[i];
    in_.current_velocity[k] = xd[i];
    in_.current_acceleration[k] = 0;
    in_.target_position[k] = held_[i];
    in_.target_velocity[k] = 0;
    in_.target_acceleration[k] = 0;
    const bool lin = k < 3;
    in_.max_velocity[k] = (lin ? config_.v_max : config_.w_max) / std::sqrt(3.0);
    in_.max_acceleration[k] = (lin ? config_.a_max : config_.dw_max) / std::sqrt(3.0);
    in_.max_jerk[k] = (lin ? config_.j_max : config_.jw_max) / std::sqrt(3.0);
  }
  in_.control_interface = motion::Interface::Velocity;
  in_.synchronization = motion::Synchronization::Time;
  error_ = "";
  return true;
}

SkillStatus HandGuide::update(const SkillContext& ctx, SkillOutput& out) noexcept {
  // eq. 4-2: tool displacement from the encoder error at the current configuration
  const JointVector dq = ctx.meas->q - ctx.last_ref->q;
  const Vector6d dx = (*ctx.J) * dq;
  const bool translation = config_.mode == GuideMode::translation;
  const double mag = translation ? dx.head<3>().norm() : dx.tail<3>().norm();
  const double thr = translation ? config_.threshold_m : config_.threshold_rad;
  const bool pushed = mag > thr;
  pushed_.store(pushed, std::memory_order_relaxed);
  push_.store(dx.head<3>().norm(), std::memory_order_relaxed);

  const int moving = translation ? 0 : 3, held = translation ? 3 : 0;
  if (pushed) {
    // follow the push: the guided part goes where the operator pushed it (minus the threshold
    // dead band), the other part stays held
    in_.control_interface = motion::Interface::Position;
    Eigen::Vector3d d = (translation ? dx.head<3>() : dx.tail<3>()) * ((mag - thr) / mag);
    {
      // the joints' compliance is not isotropic at the tool: go along the push itself, the force
      // (translation) or torque (rotation) that the softened joints' torques K dq balance (least
      // squares of tau = J^T w on the guided rows; joints left at the core's stiffness are out)
      const JointVector& K =
          translation ? config_.translation_stiffness : config_.rotation_stiffness;
      Eigen::Matrix<double, 3, kDof> Jg =
          translation ? Eigen::Matrix<double, 3, kDof>(ctx.J->topRows<3>())
                      : Eigen::Matrix<double, 3, kDof>(ctx.J->bottomRows<3>());
      JointVector tau = JointVector::Zero();
      for (int i = 0; i < kDof; ++i) {
        if (K[i] > 0) {
          tau[i] = K[i] * dq[i];
        } else {
          Jg.col(i).setZero();
        }
      }
      const Eigen::Matrix3d A = Jg * Jg.transpose() + 1e-9 * Eigen::Matrix3d::Identity();
      const Eigen::Vector3d w = A.ldlt().solve(Jg * tau);
      const Eigen::Vector3d seen =
          translation ? Eigen::Vector3d(dx.head<3>()) : Eigen::Vector3d(dx.tail<3>());
      if (w.norm() > 1e-9 && w.dot(seen) > 0) d = w.normalized() * (mag - thr);
    }
    for (int i = 0; i < 3; ++i) {
      in_.target_position[static_cast<std::size_t>(moving + i)] =
          in_.current_position[static_cast<std::size_t>(moving + i)] + d[i];
      in_.target_velocity[static_cast<std::size_t>(moving + i)] = 0;
      in_.target_position[static_cast<std::size_t>(held + i)] = held_[held + i];
      in_.target_velocity[static_cast<std::size_t>(held + i)] = 0;
    }
  } else if (in_.control_interface == motion::Interface::Position) {
    // released: come to rest smoothly (velocity interface, no return to an older target)
    in_.control_interface = motion::Interface::Velocity;
    for (std::size_t k = 0; k < 6; ++k) in_.target_velocity[k] = 0;
  }
  const motion::Result r = otg_.update(in_, out_);
  if (motion::is_error(r)) {
    error_ = "trajectory generation failed";
    return SkillStatus::failed;
  }
  Vector6d x;
  for (std::size_t k = 0; k < 6; ++k) x[static_cast<int>(k)] = out_.new_position[k];
  if (!pushed && r == motion::Result::Finished) {
    // at rest: keep the guided part where it ended, the held part exactly held
    for (int i = 0; i < 3; ++i) x[held + i] = held_[held + i];
  }
  out.cartesian = true;
  out.compliant = true;
  out.compliant_stiffness =
      translation ? config_.translation_stiffness : config_.rotation_stiffness;
  out.cart.T_base_tool = tool_pose_from_coordinates(x, R_ref_);
  for (std::size_t k = 0; k < 6; ++k) out.cart.twist[static_cast<int>(k)] = out_.new_velocity[k];
  out_.pass_to_input(in_);
  // static friction compensation (§4.4.1): while pushed and the reference still near rest,
  // help each joint the way the operator pushes it (the core compensates friction along the
  // reference velocity once it moves)
  const JointVector& qd = ctx.last_ref->qd;
  for (int i = 0; i < kDof; ++i) {
    out.tau_extra[i] =
        (pushed && std::abs(qd[i]) < config_.friction_speed && std::abs(dq[i]) > 1e-4)
            ? std::copysign(config_.friction[i], dq[i])
            : 0.0;
  }
  return SkillStatus::running;
}

// ---------------------------------------------------------------- TeachDb

void TeachDb::record(const std::string& name, const TaughtPose& pose) {
  if (name.empty()) throw Error("teach db: a pose needs a name");
  poses_[name] = pose;
}

const TaughtPose& TeachDb::at(const std::string& name) const {
  const auto it = poses_.find(name);
  if (it == poses_.end()) throw Error("teach db: no pose named '" + name + "'");
  return it->second;
}

void TeachDb::save(const std::string& path) const {
  YAML::Emitter y;
  y << YAML::BeginMap << YAML::Key << "poses" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, p] : poses_) {
    const Eigen::Vector3d t = p.T_base_tool.translation();
    const Eigen::Vector3d r = rotation_vector(p.T_base_tool.linear());
    y << YAML::Key << name << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "position" << YAML::Value << YAML::Flow
      << std::vector<double>{t.x(), t.y(), t.z()};
    y << YAML::Key << "rotvec" << YAML::Value << YAML::Flow
      << std::vector<double>{r.x(), r.y(), r.z()};
    y << YAML::Key << "q" << YAML::Value << YAML::Flow
      << std::vector<double>(p.q.data(), p.q.data() + kDof);
    y << YAML::EndMap;
  }
  y << YAML::EndMap << YAML::EndMap;
  std::ofstream out(path);
  if (!out) throw Error("teach db " + path + ": cannot create");
  out << "# taught poses (trackpick teach): position [m], rotvec [rad] in the base frame, q [rad]\n"
      << y.c_str() << "\n";
  if (!out) throw Error("teach db " + path + ": write failed");
}

TeachDb TeachDb::load(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  root.allow_only({"poses"});
  TeachDb db;
  const ConfigNode poses = root.at("poses");
  if (poses.yaml().IsNull()) return db;
  for (const auto& [name, n] : poses.items()) {
    n.allow_only({"position", "rotvec", "q"});
    const auto p = n.at("position").as_doubles(3), r = n.at("rotvec").as_doubles(3),
               q = n.at("q").as_doubles(kDof);
    TaughtPose t;
    t.T_base_tool = make_pose(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(r[0], r[1], r[2]));
    for (int i = 0; i < kDof; ++i) t.q[i] = q[static_cast<std::size_t>(i)];
    db.poses_[name] = t;
  }
  return db;
}

}  // namespace trackpick::control
