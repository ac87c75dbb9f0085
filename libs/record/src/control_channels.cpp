#include "trackpick/record/control_channels.hpp"

#include <time.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include "trackpick/common/error.hpp"
#include "trackpick/record/schemas.hpp"
#include "trackpick/robot/kinematics.hpp"

namespace trackpick::record {
namespace {

void put_array(fmt::memory_buffer& b, const char* key, const double* v, std::size_t n) {
  fmt::format_to(std::back_inserter(b), ",\"{}\":[", key);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) b.push_back(',');
    fmt::format_to(std::back_inserter(b), "{:.6g}", v[i]);
  }
  b.push_back(']');
}

std::string_view view(const fmt::memory_buffer& b) { return {b.data(), b.size()}; }

// one FrameTransform of a foxglove.FrameTransforms message
void put_transform(fmt::memory_buffer& b, const std::string& stamp, const std::string& parent,
                   const std::string& child, const Eigen::Isometry3d& T) {
  const Eigen::Vector3d p = T.translation();
  const Eigen::Quaterniond q(T.rotation());
  fmt::format_to(std::back_inserter(b),
                 "{{\"timestamp\":{},\"parent_frame_id\":\"{}\",\"child_frame_id\":\"{}\","
                 "\"translation\":{{\"x\":{:.6f},\"y\":{:.6f},\"z\":{:.6f}}},"
                 "\"rotation\":{{\"x\":{:.6f},\"y\":{:.6f},\"z\":{:.6f},\"w\":{:.6f}}}}}",
                 stamp, parent, child, p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
}

}  // namespace

ControlChannels::ControlChannels(Recorder& recorder, ControlChannelOptions options)
    : rec_(recorder), options_(std::move(options)) {
  if (!(options_.rate_hz >= 1.0 && options_.rate_hz <= 1000.0))
    throw Error(fmt::format("record rate {} Hz out of range 1..1000", options_.rate_hz));
  period_ns_ = std::llround(1e9 / options_.rate_hz);
  if (options_.arm) {
    const robot::RobotModel& arm = *options_.arm;
    if (arm.dof() < 1 || static_cast<std::size_t>(arm.dof()) > control::kDof)
      throw Error(fmt::format("record: the arm {} has {} joints; the control log holds up to {}",
                              arm.name, arm.dof(), control::kDof));
    if (options_.joint_names.empty())
      for (const auto& j : arm.joints) options_.joint_names.push_back(j.name);
  }
  if (options_.joint_names.empty())
    for (std::size_t i = 0; i < control::kDof; ++i)
      options_.joint_names.push_back(fmt::format("joint_{}", i + 1));
  if (options_.joint_names.size() > control::kDof)
    throw Error(fmt::format("record: {} joint names; the control log holds up to {} joints",
                            options_.joint_names.size(), control::kDof));
  // joint_states carry the arm's joints only (a 6-joint arm's inert slot stays out)
  n_ = options_.joint_names.size();
  if (options_.arm) {
    const robot::RobotModel& arm = *options_.arm;
    chain_ = std::make_unique<robot::ChainX>(arm);
    fk_ = std::make_unique<robot::ChainData<Eigen::Dynamic>>(*chain_);
    q_ = Eigen::VectorXd::Zero(arm.dof());
    frames_.push_back(options_.base_frame);
    for (int i = 1; i <= arm.dof(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      frames_.push_back(k < arm.link_names.size() && !arm.link_names[k].empty()
                            ? arm.link_names[k]
                            : fmt::format("link_{}", i));
    }
  }
  joints_ = rec_.add_channel(joint_state_channel());
  commands_ = rec_.add_channel(joint_state_channel(std::string(topics::kJointCommands)));
  pose_ = rec_.add_channel(pose_in_frame_channel(std::string(topics::kToolPose)));
  tf_ = rec_.add_channel(frame_transforms_channel());
  status_ = rec_.add_channel(control_status_channel());
  buf_.reserve(4096);
}

void ControlChannels::on_records(const control::LogRecord* records, std::size_t n) noexcept {
  timespec t0{}, t1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
  try {
    for (std::size_t i = 0; i < n; ++i) publish(records[i]);
  } catch (...) {
    // formatting failed (out of memory): the recording misses these records, the log has them
  }
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
  cpu_s_ += static_cast<double>(t1.tv_sec - t0.tv_sec) +
            1e-9 * static_cast<double>(t1.tv_nsec - t0.tv_nsec);
}

void ControlChannels::publish(const control::LogRecord& r) {
  // tool speed from consecutive cycles (every record counts, published or not)
  double speed = 0;
  if (have_prev_ && r.t_ns > prev_.t_ns) {
    const double dx = r.tool_pose[0] - prev_.tool_pose[0], dy = r.tool_pose[1] - prev_.tool_pose[1],
                 dz = r.tool_pose[2] - prev_.tool_pose[2];
    // the difference in unsigned arithmetic: it lies in [1, 2^64) even across the whole range
    const std::uint64_t dt_ns =
        static_cast<std::uint64_t>(r.t_ns) - static_cast<std::uint64_t>(prev_.t_ns);
    speed = std::sqrt(dx * dx + dy * dy + dz * dz) / (1e-9 * static_cast<double>(dt_ns));
  }
  prev_ = r;
  have_prev_ = true;
  if (have_next_ && r.t_ns < next_t_) return;
  // the next sample on the rate's grid (a gap does not bunch samples up); past the last grid
  // point of the 64-bit clock every later record is a sample
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  const std::int64_t slot = r.t_ns / period_ns_;
  next_t_ = slot < kMax / period_ns_ ? (slot + 1) * period_ns_ : kMax;
  have_next_ = true;
  const auto t = static_cast<std::uint64_t>(r.t_ns < 0 ? 0 : r.t_ns);
  const std::string stamp = json_time(t);
  auto names = [&] {
    buf_.append(std::string_view(",\"name\":["));
    for (std::size_t i = 0; i < options_.joint_names.size(); ++i) {
      if (i > 0) buf_.push_back(',');
      fmt::format_to(std::back_inserter(buf_), "\"{}\"", options_.joint_names[i]);
    }
    buf_.push_back(']');
  };
  buf_.clear();
  fmt::format_to(std::back_inserter(buf_), "{{\"timestamp\":{}", stamp);
  names();
  put_array(buf_, "position", r.q, n_);
  put_array(buf_, "velocity", r.qd, n_);
  put_array(buf_, "effort", r.tau, n_);
  buf_.push_back('}');
  rec_.write(joints_, t, view(buf_));

  buf_.clear();
  fmt::format_to(std::back_inserter(buf_), "{{\"timestamp\":{}", stamp);
  names();
  put_array(buf_, "position", r.q_cmd, n_);
  put_array(buf_, "velocity", r.qd_cmd, n_);
  put_array(buf_, "effort", r.tau_cmd, n_);
  buf_.push_back('}');
  rec_.write(commands_, t, view(buf_));

  const double* p = r.tool_pose;  // x y z, w x y z
  const std::string position =
      fmt::format("{{\"x\":{:.6f},\"y\":{:.6f},\"z\":{:.6f}}}", p[0], p[1], p[2]);
  const std::string orientation = fmt::format(
      "{{\"x\":{:.6f},\"y\":{:.6f},\"z\":{:.6f},\"w\":{:.6f}}}", p[4], p[5], p[6], p[3]);
  buf_.clear();
  fmt::format_to(std::back_inserter(buf_),
                 "{{\"timestamp\":{},\"frame_id\":\"{}\",\"pose\":{{\"position\":{},"
                 "\"orientation\":{}}}}}",
                 stamp, options_.base_frame, position, orientation);
  rec_.write(pose_, t, view(buf_));

  buf_.clear();
  buf_.append(std::string_view("{\"transforms\":["));
  if (chain_) {
    const Eigen::Isometry3d T_base_tool = Eigen::Translation3d(p[0], p[1], p[2]) *
                                          Eigen::Quaterniond(p[3], p[4], p[5], p[6]).normalized();
    for (int i = 0; i < chain_->dof(); ++i) q_[i] = r.q[i];
    robot::forward_kinematics(*chain_, *fk_, q_);
    const auto& T = fk_->T_base_link;
    for (std::size_t i = 1; i < frames_.size(); ++i) {
      put_transform(buf_, stamp, frames_[i - 1], frames_[i], T[i - 1].inverse() * T[i]);
      buf_.push_back(',');
    }
    // the tool from the record's measured pose, so the tree ends where /tool_pose says
    put_transform(buf_, stamp, frames_.back(), options_.tool_frame,
                  T[frames_.size() - 1].inverse() * T_base_tool);
  } else {
    fmt::format_to(std::back_inserter(buf_),
                   "{{\"timestamp\":{},\"parent_frame_id\":\"{}\",\"child_frame_id\":\"{}\","
                   "\"translation\":{},\"rotation\":{}}}",
                   stamp, options_.base_frame, options_.tool_frame, position, orientation);
  }
  buf_.append(std::string_view("]}"));
  rec_.write(tf_, t, view(buf_));

  buf_.clear();
  fmt::format_to(std::back_inserter(buf_),
                 "{{\"timestamp\":{},\"skill\":{},\"skill_status\":{},\"safety_flags\":{},"
                 "\"core_state\":{},\"following_error\":{:.6g},\"tool_speed\":{:.6g},"
                 "\"compute_us\":{:.3f},\"jitter_us\":{:.3f}}}",
                 stamp, r.skill_id, r.skill_status, r.safety_flags, r.core_state, r.following_error,
                 speed, 1e-3 * r.compute_ns, 1e-3 * r.jitter_ns);
  rec_.write(status_, t, view(buf_));
  ++published_;
}

ControlLogToMcap control_log_to_mcap(const std::string& in_path, const std::string& out_path,
                                     double rate_hz) {
  // decode_record copies sizeof(LogRecord) bytes per record: a file of another layout (a
  // shorter record size, say) would be read past its records, so the layout is checked first
  const control::LogFileInfo probe = control::read_log(in_path);
  bool same = probe.record_size == sizeof(control::LogRecord) && probe.dof == control::kDof &&
              probe.fields.size() == control::kLogFields.size();
  for (std::size_t i = 0; same && i < probe.fields.size(); ++i) {
    const control::FieldInfo& a = probe.fields[i];
    const control::FieldInfo& b = control::kLogFields[i];
    same = std::string_view(a.name) == b.name && a.type == b.type && a.count == b.count &&
           a.offset == b.offset;
  }
  if (!same)
    throw Error("log file " + in_path + ": record layout differs from this build's (record size " +
                std::to_string(probe.record_size) + ", " + std::to_string(probe.dof) +
                " joints); convert it with `trackpick log to-csv`");
  ControlLogToMcap result;
  RecordSession session;
  session.add_sink(std::make_shared<McapSink>(out_path));
  ControlChannelOptions o;
  o.rate_hz = rate_hz;
  ControlChannels channels(session, o);
  std::uint64_t n = 0;
  result.log = control::read_log(in_path, [&](const unsigned char* bytes) {
    channels.publish(control::decode_record(bytes));
    if (++n % 10000 == 0) session.flush();  // bounded queue: keep pace with the writer
  });
  session.close();
  result.published = channels.published();
  result.stats = session.stats();
  return result;
}

}  // namespace trackpick::record
