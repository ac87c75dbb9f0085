#include "trackpick/dds/line_bus.hpp"

#include <dds/dds.h>
#include <fmt/format.h>

#include <ctime>
#include <vector>

#include "qos.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick_dds.h"

namespace trackpick::dds {

namespace {

void check(dds_entity_t e, const std::string& what) {
  if (e < 0) throw Error(fmt::format("dds: {}: {}", what, dds_strretcode(-e)));
}
char* text(const std::string& s) { return const_cast<char*>(s.c_str()); }
std::string str(const char* s) { return s ? s : ""; }

// every flow, report, assignment and command kept for a process that joins late
dds_qos_t* durable_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  return q;
}
dds_qos_t* status_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 32);
  return q;
}

Pose to_pose(const double* p, const double* q) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  T.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  return T;
}

}  // namespace

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

struct LineBus::Impl {
  Handlers h;
  dds_entity_t domain = 0, participant = 0;
  dds_entity_t flow_w = 0, status_w = 0, report_w = 0, assign_w = 0, cmd_w = 0;

  template <class Msg, class F>
  static void take(dds_entity_t reader, F&& f) {
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, 16, 16);
      if (n <= 0) return;
      for (dds_return_t i = 0; i < n; ++i)
        if (infos[i].valid_data) f(*static_cast<const Msg*>(samples[i]));
      (void)dds_return_loan(reader, samples, n);
    }
  }

  void on_flow(dds_entity_t r) {
    take<trackpick_msg_dds__SectionFlow_>(r, [this](const trackpick_msg_dds__SectionFlow_& m) {
      SectionFlow f;
      f.section = m.section;
      f.progress_s = m.progress;
      for (std::uint32_t i = 0; i < m.exits._length; ++i) {
        const trackpick_msg_dds__LinePart_& e = m.exits._buffer[i];
        LinePart p;
        p.part = e.part;
        p.type = str(e.type);
        p.stable_pose = e.stable_pose;
        p.lateral_m = e.lateral;
        p.yaw_rad = e.yaw;
        p.has_pose = e.has_pose;
        p.T_belt_part = to_pose(e.position, e.orientation);
        p.t_s = e.t;
        f.exits.push_back(std::move(p));
      }
      for (std::uint32_t i = 0; i < m.events._length; ++i) {
        const trackpick_msg_dds__TruthEvent_& e = m.events._buffer[i];
        f.events.push_back({e.part, str(e.event), str(e.platform), e.t});
      }
      h.flow(f);
    });
  }
  void on_status(dds_entity_t r) {
    take<trackpick_msg_dds__RobotStatus_>(r, [this](const trackpick_msg_dds__RobotStatus_& m) {
      h.status({m.robot, str(m.state), m.t, m.travel, m.s_start, m.s_exit, m.cycle, m.wall_ns});
    });
  }
  void on_report(dds_entity_t r) {
    take<trackpick_msg_dds__PartReport_>(r, [this](const trackpick_msg_dds__PartReport_& m) {
      PartReport p;
      p.robot = m.robot;
      p.local = m.local;
      p.event = str(m.event);
      p.type = str(m.type);
      p.u_m = m.u;
      p.travel_m = m.travel;
      p.t_s = m.t;
      p.outcome = str(m.outcome);
      p.cause = str(m.cause);
      p.reason = str(m.reason);
      p.true_part = m.true_part;
      p.line_part = m.line_part;
      p.wall_ns = m.wall_ns;
      p.latency_ms = m.latency_ms;
      h.report(p);
    });
  }
  void on_assignment(dds_entity_t r) {
    take<trackpick_msg_dds__LineAssignment_>(
        r, [this](const trackpick_msg_dds__LineAssignment_& m) {
          h.assignment({m.line_part, m.u, str(m.type), m.robot, m.reporter, m.reporter_local,
                        m.report_wall_ns});
        });
  }
  void on_command(dds_entity_t r) {
    take<trackpick_msg_dds__LineCommand_>(r, [this](const trackpick_msg_dds__LineCommand_& m) {
      h.command(str(m.command), m.value);
    });
  }
  void on_plant_command(dds_entity_t r) {
    take<trackpick_msg_dds__CellCommand_>(r, [this](const trackpick_msg_dds__CellCommand_& m) {
      h.plant_command(str(m.command), m.value);
    });
  }
};

namespace {
void flow_cb(dds_entity_t r, void* a) { static_cast<LineBus::Impl*>(a)->on_flow(r); }
void status_cb(dds_entity_t r, void* a) { static_cast<LineBus::Impl*>(a)->on_status(r); }
void report_cb(dds_entity_t r, void* a) { static_cast<LineBus::Impl*>(a)->on_report(r); }
void assign_cb(dds_entity_t r, void* a) { static_cast<LineBus::Impl*>(a)->on_assignment(r); }
void command_cb(dds_entity_t r, void* a) { static_cast<LineBus::Impl*>(a)->on_command(r); }
void plant_cb(dds_entity_t r, void* a) { static_cast<LineBus::Impl*>(a)->on_plant_command(r); }
}  // namespace

LineBus::LineBus(const Options& options, Handlers handlers) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.h = std::move(handlers);
  if (options.domain > 232)
    throw Error(fmt::format("dds: domain {} out of 0..232", options.domain));
  if (!options.config.empty()) {
    m.domain = dds_create_domain(options.domain, options.config.c_str());
    check(m.domain, fmt::format("domain {} with the configuration given", options.domain));
  }
  m.participant = dds_create_participant(options.domain, nullptr, nullptr);
  dds_qos_t* durable = durable_qos();
  dds_qos_t* status = status_qos();
  dds_qos_t* ros2 = ros2_default_qos();
  try {
    check(m.participant, fmt::format("participant on domain {}", options.domain));
    struct Topic {
      const dds_topic_descriptor_t* desc;
      const char* name;
      dds_qos_t* qos;
      dds_entity_t* writer;  // nullptr: not written here
      bool read;
      void (*cb)(dds_entity_t, void*);
    };
    const Topic topics[] = {
        {&trackpick_msg_dds__SectionFlow__desc, "rt/trackpick/line/flow", durable, &m.flow_w,
         static_cast<bool>(m.h.flow), flow_cb},
        {&trackpick_msg_dds__RobotStatus__desc, "rt/trackpick/line/status", status, &m.status_w,
         static_cast<bool>(m.h.status), status_cb},
        {&trackpick_msg_dds__PartReport__desc, "rt/trackpick/line/reports", durable, &m.report_w,
         static_cast<bool>(m.h.report), report_cb},
        {&trackpick_msg_dds__LineAssignment__desc, "rt/trackpick/line/assignments", durable,
         &m.assign_w, static_cast<bool>(m.h.assignment), assign_cb},
        {&trackpick_msg_dds__LineCommand__desc, "rt/trackpick/line/command", durable, &m.cmd_w,
         static_cast<bool>(m.h.command), command_cb},
        {&trackpick_msg_dds__CellCommand__desc, "rt/trackpick/command", ros2, nullptr,
         static_cast<bool>(m.h.plant_command), plant_cb},
    };
    for (const Topic& t : topics) {
      const dds_entity_t topic = dds_create_topic(m.participant, t.desc, t.name, t.qos, nullptr);
      check(topic, fmt::format("topic {}", t.name));
      if (t.writer) {
        *t.writer = dds_create_writer(m.participant, topic, t.qos, nullptr);
        check(*t.writer, fmt::format("writer of {}", t.name));
      }
      if (!t.read) continue;
      dds_listener_t* l = dds_create_listener(&m);
      dds_lset_data_available(l, t.cb);
      const dds_entity_t r = dds_create_reader(m.participant, topic, t.qos, l);
      dds_delete_listener(l);
      check(r, fmt::format("reader of {}", t.name));
    }
  } catch (...) {
    dds_delete_qos(durable);
    dds_delete_qos(status);
    dds_delete_qos(ros2);
    if (m.participant > 0) (void)dds_delete(m.participant);
    if (m.domain > 0) (void)dds_delete(m.domain);
    throw;
  }
  dds_delete_qos(durable);
  dds_delete_qos(status);
  dds_delete_qos(ros2);
}

LineBus::~LineBus() {
  if (impl_->participant > 0) (void)dds_delete(impl_->participant);
  if (impl_->domain > 0) (void)dds_delete(impl_->domain);
}

namespace {
void written(dds_return_t rc, const char* what) {
  if (rc != DDS_RETCODE_OK)
    throw Error(fmt::format("dds: write {}: {}", what, dds_strretcode(-rc)));
}
}  // namespace

void LineBus::publish(const SectionFlow& f) {
  std::vector<trackpick_msg_dds__LinePart_> exits(f.exits.size());
  for (std::size_t i = 0; i < f.exits.size(); ++i) {
    const LinePart& p = f.exits[i];
    trackpick_msg_dds__LinePart_& e = exits[i];
    e.part = p.part;
    e.type = text(p.type);
    e.stable_pose = p.stable_pose;
    e.lateral = p.lateral_m;
    e.yaw = p.yaw_rad;
    e.has_pose = p.has_pose;
    const Eigen::Quaterniond q(p.T_belt_part.rotation());
    for (int k = 0; k < 3; ++k) e.position[k] = p.T_belt_part.translation()[k];
    e.orientation[0] = q.x();
    e.orientation[1] = q.y();
    e.orientation[2] = q.z();
    e.orientation[3] = q.w();
    e.t = p.t_s;
  }
  std::vector<trackpick_msg_dds__TruthEvent_> events(f.events.size());
  for (std::size_t i = 0; i < f.events.size(); ++i)
    events[i] = {f.events[i].part, text(f.events[i].event), text(f.events[i].platform),
                 f.events[i].t_s};
  trackpick_msg_dds__SectionFlow_ m{};
  m.section = f.section;
  m.progress = f.progress_s;
  m.exits._buffer = exits.data();
  m.exits._length = m.exits._maximum = static_cast<std::uint32_t>(exits.size());
  m.events._buffer = events.data();
  m.events._length = m.events._maximum = static_cast<std::uint32_t>(events.size());
  written(dds_write(impl_->flow_w, &m), "rt/trackpick/line/flow");
}

void LineBus::publish(const RobotStatus& s) {
  trackpick_msg_dds__RobotStatus_ m{};
  m.robot = s.robot;
  m.state = text(s.state);
  m.t = s.t_s;
  m.travel = s.travel_m;
  m.s_start = s.s_start_m;
  m.s_exit = s.s_exit_m;
  m.cycle = s.cycle_s;
  m.wall_ns = s.wall_ns;
  written(dds_write(impl_->status_w, &m), "rt/trackpick/line/status");
}

void LineBus::publish(const PartReport& p) {
  trackpick_msg_dds__PartReport_ m{};
  m.robot = p.robot;
  m.local = p.local;
  m.event = text(p.event);
  m.type = text(p.type);
  m.u = p.u_m;
  m.travel = p.travel_m;
  m.t = p.t_s;
  m.outcome = text(p.outcome);
  m.cause = text(p.cause);
  m.reason = text(p.reason);
  m.true_part = p.true_part;
  m.line_part = p.line_part;
  m.wall_ns = p.wall_ns;
  m.latency_ms = p.latency_ms;
  written(dds_write(impl_->report_w, &m), "rt/trackpick/line/reports");
}

void LineBus::publish(const LineAssignment& a) {
  trackpick_msg_dds__LineAssignment_ m{};
  m.line_part = a.line_part;
  m.u = a.u_m;
  m.type = text(a.type);
  m.robot = a.robot;
  m.reporter = a.reporter;
  m.reporter_local = a.reporter_local;
  m.report_wall_ns = a.report_wall_ns;
  written(dds_write(impl_->assign_w, &m), "rt/trackpick/line/assignments");
}

void LineBus::publish_command(const std::string& command, double value) {
  trackpick_msg_dds__LineCommand_ m{};
  m.command = text(command);
  m.value = value;
  written(dds_write(impl_->cmd_w, &m), "rt/trackpick/line/command");
}

}  // namespace trackpick::dds
