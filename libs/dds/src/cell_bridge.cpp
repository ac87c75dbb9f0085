#include "trackpick/dds/cell_bridge.hpp"

#include <dds/dds.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <vector>

#include "qos.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/hal/distortion.hpp"
#include "trackpick/robot/chain.hpp"
#include "trackpick/robot/kinematics.hpp"
#include "trackpick_dds.h"

namespace trackpick::dds {

namespace {

void check(dds_entity_t e, const std::string& what) {
  if (e < 0) throw Error(fmt::format("dds: {}: {}", what, dds_strretcode(-e)));
}

builtin_interfaces_msg_dds__Time_ ros_time(std::uint64_t t_ns) {
  builtin_interfaces_msg_dds__Time_ t{};
  t.sec = static_cast<std::int32_t>(t_ns / 1000000000ULL);
  t.nanosec = static_cast<std::uint32_t>(t_ns % 1000000000ULL);
  return t;
}

// a string the generated types point at (they take char*, write() only reads it)
char* text(const std::string& s) { return const_cast<char*>(s.c_str()); }

}  // namespace

struct CellBridge::Impl {
  BridgeOptions options;
  dds_entity_t domain = 0, participant = 0;
  dds_entity_t joint_topic = 0, det_topic = 0, state_topic = 0, cmd_topic = 0;
  dds_entity_t joint_writer = 0, det_writer = 0, state_writer = 0, cmd_reader = 0;
  dds_entity_t image_topic[3] = {}, image_writer[3] = {};  // kinect rgb, kinect depth, webcam rgb
  dds_entity_t tf_topic = 0, tf_writer = 0;
  dds_entity_t cloud_topic = 0, cloud_writer = 0;
  dds_entity_t info_topic[2] = {}, info_writer[2] = {};  // kinect, webcam
  std::vector<std::uint8_t> cloud;                       // rt/kinect/points' bytes
  // the arm's forward kinematics for rt/tf (the logger thread)
  std::unique_ptr<robot::ChainX> chain;
  std::unique_ptr<robot::ChainData<Eigen::Dynamic>> fk;
  Eigen::VectorXd q_arm;
  std::vector<std::string> frames;  // base, link 1 .. n, tool
  std::vector<geometry_msgs_msg_dds__TransformStamped_> tfs;

  void write_tf(const control::LogRecord& r, const builtin_interfaces_msg_dds__Time_& stamp) {
    for (int i = 0; i < chain->dof(); ++i) q_arm[i] = r.q[i];
    robot::forward_kinematics(*chain, *fk, q_arm);
    const auto& T = fk->T_base_link;
    const double* p = r.tool_pose;
    const Eigen::Isometry3d T_base_tool(Eigen::Translation3d(p[0], p[1], p[2]) *
                                        Eigen::Quaterniond(p[3], p[4], p[5], p[6]).normalized());
    const std::size_t n = frames.size() - 1;  // hops
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Isometry3d D = i + 1 < n ? Eigen::Isometry3d(T[i].inverse() * T[i + 1])
                                            : Eigen::Isometry3d(T[i].inverse() * T_base_tool);
      geometry_msgs_msg_dds__TransformStamped_& o = tfs[i];
      o.header.stamp = stamp;
      o.header.frame_id = text(frames[i]);
      o.child_frame_id = text(frames[i + 1]);
      const Eigen::Quaterniond qd(D.rotation());
      o.transform.translation = {D.translation().x(), D.translation().y(), D.translation().z()};
      o.transform.rotation = {qd.x(), qd.y(), qd.z(), qd.w()};
    }
    tf2_msgs_msg_dds__TFMessage_ msg{};
    msg.transforms._buffer = tfs.data();
    msg.transforms._length = msg.transforms._maximum = static_cast<std::uint32_t>(n);
    if (dds_write(tf_writer, &msg) == DDS_RETCODE_OK) ++tf_written;
  }
  std::int64_t period_ns = 0, next_ns = 0;
  bool have_next = false;
  std::vector<double> q, qd, tau;  // one JointState's values (the logger thread)
  std::vector<char*> names;
  std::mutex handler_mutex;
  std::function<void(const CellCommand&)> handler;
  std::atomic<std::uint64_t> joints_written{0}, dets_written{0}, states_written{0}, taken{0},
      images_written{0}, tf_written{0}, clouds_written{0}, infos_written{0};

  // sensor_msgs/CameraInfo: the plumb-bob model of the intrinsics, no rectification
  void write_info(int which, std::uint64_t t_ns, const std::string& frame_id,
                  const hal::Intrinsics& K, int w, int h) {
    sensor_msgs_msg_dds__CameraInfo_ ci{};
    ci.header.stamp = ros_time(t_ns);
    ci.header.frame_id = text(frame_id);
    ci.height = static_cast<std::uint32_t>(h);
    ci.width = static_cast<std::uint32_t>(w);
    ci.distortion_model = const_cast<char*>("plumb_bob");
    double d[5];
    for (int i = 0; i < 5; ++i) d[i] = K.dist[static_cast<std::size_t>(i)];
    ci.d._buffer = d;
    ci.d._length = ci.d._maximum = 5;
    const double k[9] = {K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1};
    const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double p[12] = {K.fx, 0, K.cx, 0, 0, K.fy, K.cy, 0, 0, 0, 1, 0};
    std::copy(k, k + 9, ci.k);
    std::copy(r, r + 9, ci.r);
    std::copy(p, p + 12, ci.p);
    if (dds_write(info_writer[which], &ci) == DDS_RETCODE_OK) ++infos_written;
  }

  // sensor_msgs/PointCloud2 of a depth image: organized, every stride-th pixel, x y z rgb
  void write_cloud(std::uint64_t t_ns, const std::string& frame_id, const hal::Intrinsics& K,
                   const hal::RgbImage& rgb, const hal::DepthImage& depth) {
    const int s = options.point_cloud_stride;
    const int W = (depth.width + s - 1) / s, H = (depth.height + s - 1) / s;
    constexpr std::uint32_t kStep = 16;
    cloud.resize(static_cast<std::size_t>(W) * H * kStep);
    const bool colour = rgb.width == depth.width && rgb.height == depth.height &&
                        rgb.data.size() == static_cast<std::size_t>(rgb.width) * rgb.height * 3;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    bool dense = true;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const int px = u * s, py = v * s;
        const float z = depth.at(px, py);
        float xyz[3] = {nan, nan, nan};
        if (std::isfinite(z) && z > 0) {
          double x = 0, y = 0;
          hal::pixel_to_ray(K, px, py, x, y);
          xyz[0] = static_cast<float>(x * z);
          xyz[1] = static_cast<float>(y * z);
          xyz[2] = z;
        } else {
          dense = false;
        }
        std::uint32_t packed = 0;
        if (colour) {
          const std::uint8_t* c = &rgb.data[(static_cast<std::size_t>(py) * rgb.width + px) * 3];
          packed = (static_cast<std::uint32_t>(c[0]) << 16) |
                   (static_cast<std::uint32_t>(c[1]) << 8) | c[2];
        }
        std::uint8_t* o = &cloud[(static_cast<std::size_t>(v) * W + u) * kStep];
        std::memcpy(o, xyz, 12);
        std::memcpy(o + 12, &packed, 4);
      }
    sensor_msgs_msg_dds__PointField_ fields[4] = {{const_cast<char*>("x"), 0, 7, 1},
                                                  {const_cast<char*>("y"), 4, 7, 1},
                                                  {const_cast<char*>("z"), 8, 7, 1},
                                                  {const_cast<char*>("rgb"), 12, 7, 1}};
    sensor_msgs_msg_dds__PointCloud2_ pc{};
    pc.header.stamp = ros_time(t_ns);
    pc.header.frame_id = text(frame_id);
    pc.height = static_cast<std::uint32_t>(H);
    pc.width = static_cast<std::uint32_t>(W);
    pc.fields._buffer = fields;
    pc.fields._length = pc.fields._maximum = 4;
    pc.is_bigendian = false;
    pc.point_step = kStep;
    pc.row_step = kStep * static_cast<std::uint32_t>(W);
    pc.data._buffer = cloud.data();
    pc.data._length = pc.data._maximum = static_cast<std::uint32_t>(cloud.size());
    pc.is_dense = dense;
    if (dds_write(cloud_writer, &pc) == DDS_RETCODE_OK) ++clouds_written;
  }

  void write_image(int which, std::uint64_t t_ns, const std::string& frame_id, int w, int h,
                   const char* encoding, int bytes_per_px, const void* data) {
    sensor_msgs_msg_dds__Image_ im{};
    im.header.stamp = ros_time(t_ns);
    im.header.frame_id = text(frame_id);
    im.height = static_cast<std::uint32_t>(h);
    im.width = static_cast<std::uint32_t>(w);
    im.encoding = const_cast<char*>(encoding);
    im.is_bigendian = 0;  // little-endian floats (the machines this runs on)
    im.step = static_cast<std::uint32_t>(w * bytes_per_px);
    im.data._buffer = static_cast<std::uint8_t*>(const_cast<void*>(data));
    im.data._length = im.data._maximum = im.step * im.height;
    if (dds_write(image_writer[which], &im) == DDS_RETCODE_OK) ++images_written;
  }

  void take_commands(dds_entity_t reader) {
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, 8, 8);
      if (n <= 0) return;
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* m = static_cast<const trackpick_msg_dds__CellCommand_*>(samples[i]);
        CellCommand c{m->command ? m->command : "", m->value};
        ++taken;
        std::lock_guard<std::mutex> lock(handler_mutex);
        if (handler) handler(c);
      }
      (void)dds_return_loan(reader, samples, n);
    }
  }
};

namespace {
void on_command(dds_entity_t reader, void* arg) {
  static_cast<CellBridge::Impl*>(arg)->take_commands(reader);
}
}  // namespace

CellBridge::CellBridge(const BridgeOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (options.domain > 232)
    throw Error(fmt::format("dds: domain {} out of 0..232", options.domain));
  if (!(options.joint_state_rate_hz >= 1.0 && options.joint_state_rate_hz <= 1000.0))
    throw Error(
        fmt::format("dds: joint state rate {} Hz out of 1..1000", options.joint_state_rate_hz));
  if (options.joint_names.empty() || options.joint_names.size() > control::kDof)
    throw Error(
        fmt::format("dds: {} joint names (1..{})", options.joint_names.size(), control::kDof));
  m.period_ns = std::llround(1e9 / options.joint_state_rate_hz);
  if (options.point_cloud_stride < 1 || options.point_cloud_stride > 16)
    throw Error(fmt::format("dds: point cloud stride {} out of 1..16", options.point_cloud_stride));
  if (!options.config.empty()) {
    m.domain = dds_create_domain(options.domain, options.config.c_str());
    check(m.domain, fmt::format("domain {} with the configuration given", options.domain));
  }
  m.participant = dds_create_participant(options.domain, nullptr, nullptr);
  try {
    check(m.participant, fmt::format("participant on domain {}", options.domain));
    dds_qos_t* qos = ros2_default_qos();
    auto topic = [&](const dds_topic_descriptor_t* d, const char* name) {
      const dds_entity_t t = dds_create_topic(m.participant, d, name, qos, nullptr);
      check(t, fmt::format("topic {}", name));
      return t;
    };
    auto writer = [&](dds_entity_t t, const char* name) {
      const dds_entity_t w = dds_create_writer(m.participant, t, qos, nullptr);
      check(w, fmt::format("writer of {}", name));
      return w;
    };
    m.joint_topic = topic(&sensor_msgs_msg_dds__JointState__desc, "rt/joint_states");
    m.det_topic = topic(&trackpick_msg_dds__Detections__desc, "rt/trackpick/detections");
    m.state_topic = topic(&trackpick_msg_dds__PartState__desc, "rt/trackpick/part_states");
    m.cmd_topic = topic(&trackpick_msg_dds__CellCommand__desc, "rt/trackpick/command");
    const char* image_names[3] = {"rt/kinect/rgb", "rt/kinect/depth", "rt/webcam/rgb"};
    for (int i = 0; i < 3; ++i) {
      m.image_topic[i] = topic(&sensor_msgs_msg_dds__Image__desc, image_names[i]);
      m.image_writer[i] = writer(m.image_topic[i], image_names[i]);
    }
    m.joint_writer = writer(m.joint_topic, "rt/joint_states");
    m.cloud_topic = topic(&sensor_msgs_msg_dds__PointCloud2__desc, "rt/kinect/points");
    m.cloud_writer = writer(m.cloud_topic, "rt/kinect/points");
    const char* info_names[2] = {"rt/kinect/camera_info", "rt/webcam/camera_info"};
    for (int i = 0; i < 2; ++i) {
      m.info_topic[i] = topic(&sensor_msgs_msg_dds__CameraInfo__desc, info_names[i]);
      m.info_writer[i] = writer(m.info_topic[i], info_names[i]);
    }
    if (options.arm) {
      m.tf_topic = topic(&tf2_msgs_msg_dds__TFMessage__desc, "rt/tf");
      m.tf_writer = writer(m.tf_topic, "rt/tf");
    }
    m.det_writer = writer(m.det_topic, "rt/trackpick/detections");
    m.state_writer = writer(m.state_topic, "rt/trackpick/part_states");
    dds_listener_t* l = dds_create_listener(&m);
    dds_lset_data_available(l, on_command);
    m.cmd_reader = dds_create_reader(m.participant, m.cmd_topic, qos, l);
    dds_delete_listener(l);
    dds_delete_qos(qos);
    check(m.cmd_reader, "reader of rt/trackpick/command");
  } catch (...) {
    if (m.participant > 0) (void)dds_delete(m.participant);
    if (m.domain > 0) (void)dds_delete(m.domain);
    throw;
  }
  const std::size_t n = options.joint_names.size();
  m.q.resize(n);
  m.qd.resize(n);
  m.tau.resize(n);
  for (const std::string& s : m.options.joint_names) m.names.push_back(text(s));
  if (const robot::RobotModel* arm = m.options.arm.get()) {
    m.chain = std::make_unique<robot::ChainX>(*arm);
    m.fk = std::make_unique<robot::ChainData<Eigen::Dynamic>>(*m.chain);
    m.q_arm = Eigen::VectorXd::Zero(arm->dof());
    m.frames.push_back(m.options.base_frame);
    for (int i = 1; i <= arm->dof(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      m.frames.push_back(k < arm->link_names.size() && !arm->link_names[k].empty()
                             ? arm->link_names[k]
                             : fmt::format("link_{}", i));
    }
    m.frames.push_back(m.options.tool_frame);
    m.tfs.resize(m.frames.size() - 1);
  }
}

CellBridge::~CellBridge() {
  // the participant's deletion deletes its topics, writers, the reader and its listener
  if (impl_->participant > 0) (void)dds_delete(impl_->participant);
  if (impl_->domain > 0) (void)dds_delete(impl_->domain);
}

void CellBridge::set_command_handler(std::function<void(const CellCommand&)> handler) {
  std::lock_guard<std::mutex> lock(impl_->handler_mutex);
  impl_->handler = std::move(handler);
}

void CellBridge::on_records(const control::LogRecord* records, std::size_t n) noexcept {
  Impl& m = *impl_;
  const std::size_t dof = m.names.size();
  for (std::size_t k = 0; k < n; ++k) {
    const control::LogRecord& r = records[k];
    if (m.have_next && r.t_ns < m.next_ns) continue;
    m.next_ns = (r.t_ns / m.period_ns + 1) * m.period_ns;  // the next sample on the rate's grid
    m.have_next = true;
    for (std::size_t i = 0; i < dof; ++i) {
      m.q[i] = r.q[i];
      m.qd[i] = r.qd[i];
      m.tau[i] = r.tau[i];
    }
    sensor_msgs_msg_dds__JointState_ js{};
    js.header.stamp = ros_time(r.t_ns < 0 ? 0 : static_cast<std::uint64_t>(r.t_ns));
    js.header.frame_id = text(m.options.base_frame);
    js.name._buffer = m.names.data();
    js.position._buffer = m.q.data();
    js.velocity._buffer = m.qd.data();
    js.effort._buffer = m.tau.data();
    js.name._length = js.name._maximum = js.position._length = js.position._maximum =
        js.velocity._length = js.velocity._maximum = js.effort._length = js.effort._maximum =
            static_cast<std::uint32_t>(dof);
    if (dds_write(m.joint_writer, &js) == DDS_RETCODE_OK) ++m.joints_written;
    if (m.chain) m.write_tf(r, js.header.stamp);
  }
}

void CellBridge::on_detections(std::uint64_t t_ns, const std::string& /*frame_id*/, int part,
                               int look, const std::vector<record::DetectionRecord>& dets) {
  Impl& m = *impl_;
  std::vector<trackpick_msg_dds__Detection_> list(dets.size());
  for (std::size_t i = 0; i < dets.size(); ++i) {
    const record::DetectionRecord& d = dets[i];
    trackpick_msg_dds__Detection_& o = list[i];
    o.type = text(d.type);
    o.stable_pose = d.stable_pose;
    o.confidence = d.confidence;
    const Eigen::Vector3d p = d.T_base_part.translation();
    const Eigen::Quaterniond qr(d.T_base_part.rotation());
    for (int j = 0; j < 3; ++j) o.position[j] = p[j];
    o.orientation[0] = qr.x();
    o.orientation[1] = qr.y();
    o.orientation[2] = qr.z();
    o.orientation[3] = qr.w();
    o.chosen = d.chosen;
  }
  trackpick_msg_dds__Detections_ msg{};
  msg.header.stamp = ros_time(t_ns);
  msg.header.frame_id = text(m.options.base_frame);
  msg.part = part;
  msg.look = look;
  msg.detections._buffer = list.data();
  msg.detections._length = msg.detections._maximum = static_cast<std::uint32_t>(list.size());
  if (dds_write(m.det_writer, &msg) == DDS_RETCODE_OK) ++m.dets_written;
}

void CellBridge::on_part_state(std::uint64_t t_ns, const record::PartStateRecord& s) {
  Impl& m = *impl_;
  std::vector<trackpick_msg_dds__QueueEntry_> queue(s.queue.size());
  for (std::size_t i = 0; i < s.queue.size(); ++i) {
    queue[i].part = s.queue[i].part;
    queue[i].state = text(s.queue[i].state);
    queue[i].type = text(s.queue[i].type);
  }
  trackpick_msg_dds__PartState_ msg{};
  msg.header.stamp = ros_time(t_ns);
  msg.header.frame_id = text(m.options.base_frame);
  msg.part = s.part;
  msg.state = text(s.state);
  msg.type = text(s.type);
  msg.outcome = text(s.outcome);
  msg.queue._buffer = queue.data();
  msg.queue._length = msg.queue._maximum = static_cast<std::uint32_t>(queue.size());
  if (dds_write(m.state_writer, &msg) == DDS_RETCODE_OK) ++m.states_written;
}

void CellBridge::on_camera_frame(const std::string& camera, std::uint64_t t_ns,
                                 const std::string& frame_id, const hal::Intrinsics& K,
                                 const hal::RgbImage& rgb, const hal::DepthImage* depth) {
  Impl& m = *impl_;
  const int rgb_writer = camera == "kinect" ? 0 : 2;
  const bool intrinsics = K.fx > 0 && K.fy > 0;
  if (intrinsics && rgb.width > 0 && rgb.height > 0)
    m.write_info(camera == "kinect" ? 0 : 1, t_ns, frame_id, K, rgb.width, rgb.height);
  if (rgb.width > 0 && rgb.height > 0 &&
      rgb.data.size() == static_cast<std::size_t>(rgb.width) * rgb.height * 3)
    m.write_image(rgb_writer, t_ns, frame_id, rgb.width, rgb.height, "rgb8", 3, rgb.data.data());
  if (depth && depth->width > 0 && depth->height > 0 &&
      depth->data.size() == static_cast<std::size_t>(depth->width) * depth->height)
    m.write_image(1, t_ns, frame_id, depth->width, depth->height, "32FC1", 4, depth->data.data());
  if (intrinsics && depth && depth->width > 0 && depth->height > 0 &&
      depth->data.size() == static_cast<std::size_t>(depth->width) * depth->height)
    m.write_cloud(t_ns, frame_id, K, rgb, *depth);
}

std::uint64_t CellBridge::point_clouds_written() const noexcept { return impl_->clouds_written; }
std::uint64_t CellBridge::camera_infos_written() const noexcept { return impl_->infos_written; }

std::uint64_t CellBridge::images_written() const noexcept { return impl_->images_written; }
std::uint64_t CellBridge::tf_written() const noexcept { return impl_->tf_written; }

std::uint64_t CellBridge::joint_states_written() const noexcept { return impl_->joints_written; }
std::uint64_t CellBridge::detections_written() const noexcept { return impl_->dets_written; }
std::uint64_t CellBridge::part_states_written() const noexcept { return impl_->states_written; }
std::uint64_t CellBridge::commands_taken() const noexcept { return impl_->taken; }

}  // namespace trackpick::dds
