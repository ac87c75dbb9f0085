// A ROS 2-side peer of the DDS bridge's tests, on eProsima Fast DDS (Debian libfastrtps-dev, ROS
// 2's default middleware): it subscribes to rt/joint_states (sensor_msgs/JointState) and
// rt/trackpick/detections and publishes on rt/trackpick/command, with type support written here
// from the IDL (libs/dds/idl/trackpick_dds.idl) on Fast CDR, not from trackpick's code. Loopback
// only: UDPv4 on 127.0.0.1, unicast discovery at the domain's well-known ports.
//
//   fastdds_peer DOMAIN
// prints "PORT <discovery port>" once its entities exist, then one line per sample:
//   JOINTS <sec> <nanosec> <frame_id> <n> <name,...> <position...> <velocity...> <effort...>
//   DETECTIONS <sec> <nanosec> <part> <look> <n> then per detection
//              <type> <stable_pose> <confidence> <x y z> <qx qy qz qw> <chosen>
//   TF <n> then per transform <sec> <nanosec> <parent> <child> <x y z> <qx qy qz qw>  (rt/tf)
//   IMAGE <topic> <sec> <nanosec> <frame_id> <height> <width> <encoding> <is_bigendian> <step>
//         <bytes> <checksum>   (rt/kinect/rgb, rt/kinect/depth)
//   CAMINFO <topic> <sec> <nanosec> <frame_id> <height> <width> <model> <n d> <k 9> <p 12>
//   STATUS <robot> <state> <cell time>   (a line robot's heartbeat, rt/trackpick/line/status)
//   CLOUD <sec> <nanosec> <frame_id> <height> <width> <name:offset:datatype:count,...>
//         <point_step> <row_step> <is_dense> <bytes> <x y z rgb of row 3, column 5>
// and takes lines on stdin: "send COMMAND VALUE" (one rt/trackpick/command sample), "stop-after
// N" (send "stop" once N joint states came, then again every 100 ms), "send-after N COMMAND
// VALUE" (from N joint states on, send it every 100 ms until the next such line's N is reached),
// "joints-every N" (print
// the first joint state and tf message of every N), "exit".
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <poll.h>
#include <unistd.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using eprosima::fastcdr::Cdr;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

struct Header {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  std::string frame_id;
};
struct JointState {
  Header header;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};
struct Detection {
  std::string type;
  std::int32_t stable_pose = -1;
  double confidence = 0;
  std::array<double, 3> position{};
  std::array<double, 4> orientation{};
  bool chosen = false;
};
struct Detections {
  Header header;
  std::int32_t part = 0, look = 0;
  std::vector<Detection> detections;
};
struct CellCommand {
  std::string command;
  double value = 0;
};
// trackpick's line heartbeat (rt/trackpick/line/status, libs/dds/idl/trackpick_dds.idl)
struct RobotStatus {
  std::int32_t robot = 0;
  std::string state;
  double t = 0, travel = 0, s_start = 0, s_exit = 0, cycle = 0;
  std::int64_t wall_ns = 0;
};
struct TransformStamped {
  Header header;
  std::string child_frame_id;
  std::array<double, 7> t{};  // translation x y z, rotation x y z w
};
struct TFMessage {
  std::vector<TransformStamped> transforms;
};
struct Image {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string encoding;
  std::uint8_t is_bigendian = 0;
  std::uint32_t step = 0;
  std::vector<std::uint8_t> data;
};

struct CameraInfo {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{}, r{};
  std::array<double, 12> p{};
  std::uint32_t binning_x = 0, binning_y = 0;
  std::uint32_t roi[4] = {};
  bool do_rectify = false;
};
struct PointField {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 0;
};
struct PointCloud2 {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
};

void put(Cdr& c, const Header& h) { c << h.sec << h.nanosec << h.frame_id; }
void get(Cdr& c, Header& h) { c >> h.sec >> h.nanosec >> h.frame_id; }
void put(Cdr& c, const JointState& m) {
  put(c, m.header);
  c << m.name << m.position << m.velocity << m.effort;
}
void get(Cdr& c, JointState& m) {
  get(c, m.header);
  c >> m.name >> m.position >> m.velocity >> m.effort;
}
void put(Cdr& c, const Detections& m) {
  put(c, m.header);
  c << m.part << m.look << static_cast<std::uint32_t>(m.detections.size());
  for (const Detection& d : m.detections) {
    c << d.type << d.stable_pose << d.confidence;
    for (double v : d.position) c << v;
    for (double v : d.orientation) c << v;
    c << d.chosen;
  }
}
void get(Cdr& c, Detections& m) {
  get(c, m.header);
  std::uint32_t n = 0;
  c >> m.part >> m.look >> n;
  m.detections.resize(n);
  for (Detection& d : m.detections) {
    c >> d.type >> d.stable_pose >> d.confidence;
    for (double& v : d.position) c >> v;
    for (double& v : d.orientation) c >> v;
    c >> d.chosen;
  }
}
void put(Cdr& c, const TFMessage& m) {
  c << static_cast<std::uint32_t>(m.transforms.size());
  for (const TransformStamped& s : m.transforms) {
    put(c, s.header);
    c << s.child_frame_id;
    for (double v : s.t) c << v;
  }
}
void get(Cdr& c, TFMessage& m) {
  std::uint32_t n = 0;
  c >> n;
  m.transforms.resize(n);
  for (TransformStamped& s : m.transforms) {
    get(c, s.header);
    c >> s.child_frame_id;
    for (double& v : s.t) c >> v;
  }
}
void put(Cdr& c, const Image& m) {
  put(c, m.header);
  c << m.height << m.width << m.encoding << m.is_bigendian << m.step << m.data;
}
void get(Cdr& c, Image& m) {
  get(c, m.header);
  c >> m.height >> m.width >> m.encoding >> m.is_bigendian >> m.step >> m.data;
}
void put(Cdr& c, const CameraInfo& m) {
  put(c, m.header);
  c << m.height << m.width << m.distortion_model << m.d;
  for (double v : m.k) c << v;
  for (double v : m.r) c << v;
  for (double v : m.p) c << v;
  c << m.binning_x << m.binning_y;
  for (std::uint32_t v : m.roi) c << v;
  c << m.do_rectify;
}
void get(Cdr& c, CameraInfo& m) {
  get(c, m.header);
  c >> m.height >> m.width >> m.distortion_model >> m.d;
  for (double& v : m.k) c >> v;
  for (double& v : m.r) c >> v;
  for (double& v : m.p) c >> v;
  c >> m.binning_x >> m.binning_y;
  for (std::uint32_t& v : m.roi) c >> v;
  c >> m.do_rectify;
}
void put(Cdr& c, const PointCloud2& m) {
  put(c, m.header);
  c << m.height << m.width << static_cast<std::uint32_t>(m.fields.size());
  for (const PointField& f : m.fields) c << f.name << f.offset << f.datatype << f.count;
  c << m.is_bigendian << m.point_step << m.row_step << m.data << m.is_dense;
}
void get(Cdr& c, PointCloud2& m) {
  get(c, m.header);
  std::uint32_t n = 0;
  c >> m.height >> m.width >> n;
  m.fields.resize(n);
  for (PointField& f : m.fields) c >> f.name >> f.offset >> f.datatype >> f.count;
  c >> m.is_bigendian >> m.point_step >> m.row_step >> m.data >> m.is_dense;
}
void put(Cdr& c, const CellCommand& m) { c << m.command << m.value; }
void put(Cdr&, const RobotStatus&) {}  // read only
void get(Cdr& c, RobotStatus& m) {
  c >> m.robot >> m.state >> m.t >> m.travel >> m.s_start >> m.s_exit >> m.cycle >> m.wall_ns;
}
void get(Cdr& c, CellCommand& m) { c >> m.command >> m.value; }

// XCDR1 little-endian with its encapsulation header, as ROS 2's middlewares exchange it
template <class T>
class CdrType final : public TopicDataType {
 public:
  explicit CdrType(const char* name, std::uint32_t max_bytes = 1u << 16) : max_bytes_(max_bytes) {
    setName(name);
    m_typeSize = max_bytes;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(payload->data), payload->max_size);
    Cdr c(fb, Cdr::LITTLE_ENDIANNESS, Cdr::DDS_CDR);
    payload->encapsulation = CDR_LE;
    c.serialize_encapsulation();
    put(c, *static_cast<T*>(data));
    payload->length = static_cast<std::uint32_t>(c.getSerializedDataLength());
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(payload->data), payload->length);
    Cdr c(fb, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
    try {
      c.read_encapsulation();
      get(c, *static_cast<T*>(data));
    } catch (...) {
      return false;
    }
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void*) override {
    return [this] { return max_bytes_; };
  }
  void* createData() override { return new T(); }
  void deleteData(void* data) override { delete static_cast<T*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }

 private:
  std::uint32_t max_bytes_;
};

DomainParticipant* loopback_participant(int domain) {
  DomainParticipantQos pq = PARTICIPANT_QOS_DEFAULT;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  pq.transport().use_builtin_transports = false;
  pq.transport().user_transports.push_back(udp);
  for (int index = 0; index < 10; ++index) {
    eprosima::fastrtps::rtps::Locator_t l;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(l, 127, 0, 0, 1);
    l.port = static_cast<std::uint32_t>(7400 + 250 * domain + 10 + 2 * index);
    pq.wire_protocol().builtin.initialPeersList.push_back(l);
  }
  return DomainParticipantFactory::get_instance()->create_participant(
      static_cast<DomainId_t>(domain), pq);
}

void print(const JointState& m) {
  std::ostringstream s;
  s.precision(17);
  s << "JOINTS " << m.header.sec << ' ' << m.header.nanosec << ' ' << m.header.frame_id << ' '
    << m.name.size() << ' ';
  for (std::size_t i = 0; i < m.name.size(); ++i) s << (i ? "," : "") << m.name[i];
  for (const auto* v : {&m.position, &m.velocity, &m.effort})
    for (double x : *v) s << ' ' << x;
  std::printf("%s\n", s.str().c_str());
}

void print(const Detections& m) {
  std::ostringstream s;
  s.precision(17);
  s << "DETECTIONS " << m.header.sec << ' ' << m.header.nanosec << ' ' << m.part << ' ' << m.look
    << ' ' << m.detections.size();
  for (const Detection& d : m.detections) {
    s << ' ' << d.type << ' ' << d.stable_pose << ' ' << d.confidence;
    for (double v : d.position) s << ' ' << v;
    for (double v : d.orientation) s << ' ' << v;
    s << ' ' << (d.chosen ? 1 : 0);
  }
  std::printf("%s\n", s.str().c_str());
}

void print(const TFMessage& m) {
  std::ostringstream s;
  s.precision(17);
  s << "TF " << m.transforms.size();
  for (const TransformStamped& t : m.transforms) {
    s << ' ' << t.header.sec << ' ' << t.header.nanosec << ' ' << t.header.frame_id << ' '
      << t.child_frame_id;
    for (double v : t.t) s << ' ' << v;
  }
  std::printf("%s\n", s.str().c_str());
}

// the image's header and a checksum of its bytes (sum of byte i times (i mod 251 + 1))
void print(const char* topic, const Image& m) {
  unsigned long long sum = 0;
  for (std::size_t i = 0; i < m.data.size(); ++i) sum += m.data[i] * (i % 251 + 1);
  std::printf("IMAGE %s %d %u %s %u %u %s %u %u %zu %llu\n", topic, m.header.sec, m.header.nanosec,
              m.header.frame_id.c_str(), m.height, m.width, m.encoding.c_str(), m.is_bigendian,
              m.step, m.data.size(), sum);
}

// the camera info's fields
void print(const char* topic, const CameraInfo& m) {
  std::ostringstream s;
  s << "CAMINFO " << topic << ' ' << m.header.sec << ' ' << m.header.nanosec << ' '
    << m.header.frame_id << ' ' << m.height << ' ' << m.width << ' ' << m.distortion_model << ' '
    << m.d.size();
  for (double v : m.k) s << ' ' << v;
  for (double v : m.p) s << ' ' << v;
  std::printf("%s\n", s.str().c_str());
}

// the cloud's layout and the point at row 3, column 5 (x y z as floats, rgb as its integer)
void print(const RobotStatus& m) {
  std::printf("STATUS %d %s %.3f\n", m.robot, m.state.c_str(), m.t);
}

void print(const PointCloud2& m) {
  std::ostringstream s;
  s << "CLOUD " << m.header.sec << ' ' << m.header.nanosec << ' ' << m.header.frame_id << ' '
    << m.height << ' ' << m.width << ' ';
  for (const PointField& f : m.fields)
    s << f.name << ':' << f.offset << ':' << int(f.datatype) << ':' << f.count << ',';
  s << ' ' << m.point_step << ' ' << m.row_step << ' ' << m.is_dense << ' ' << m.data.size();
  const std::size_t at = 3 * static_cast<std::size_t>(m.row_step) + 5 * m.point_step;
  if (m.data.size() >= at + 16) {
    float xyz[3];
    std::uint32_t rgb = 0;
    std::memcpy(xyz, &m.data[at], 12);
    std::memcpy(&rgb, &m.data[at + 12], 4);
    s.precision(9);
    s << ' ' << xyz[0] << ' ' << xyz[1] << ' ' << xyz[2] << ' ' << rgb;
  }
  std::printf("%s\n", s.str().c_str());
}

}  // namespace

// the test's lines on stdin, and the commands they script
struct Script {
  struct Scripted {
    long after = 0;  // joint states received
    std::string command;
    double value = 0;
  };
  using Send = std::function<void(const std::string&, double)>;
  long stop_after = -1, joints_every = 1;
  std::vector<Scripted> by_joints;

  // every 100 ms: "stop" once stop_after joint states came, and the last scripted command due (a
  // command is taken as a state, so repeating it changes nothing once obeyed)
  void tick(long joints, const Send& send) const {
    if (stop_after >= 0 && joints >= stop_after) send("stop", 0);
    const Scripted* due = nullptr;
    for (const Scripted& s : by_joints)
      if (joints >= s.after) due = &s;
    if (due) send(due->command, due->value);
  }
  // one line of the test's; false on "exit"
  bool take(const std::string& line, const Send& send) {
    std::istringstream in(line);
    std::string verb, command;
    in >> verb;
    if (verb == "exit") return false;
    if (verb == "send") {
      double value = 0;
      in >> command >> value;
      send(command, value);
    } else if (verb == "send-after") {
      Scripted s;
      in >> s.after >> s.command >> s.value;
      by_joints.push_back(s);
      std::sort(by_joints.begin(), by_joints.end(),
                [](const Scripted& a, const Scripted& b) { return a.after < b.after; });
    } else if (verb == "stop-after") {
      in >> stop_after;
    } else if (verb == "joints-every") {
      in >> joints_every;
      if (joints_every < 1) joints_every = 1;
    }
    return true;
  }
};

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fastdds_peer DOMAIN\n");
    return 2;
  }
  const int domain = std::atoi(argv[1]);
  DomainParticipant* p = loopback_participant(domain);
  if (!p) return 1;
  TypeSupport js_type(new CdrType<JointState>("sensor_msgs::msg::dds_::JointState_"));
  TypeSupport det_type(new CdrType<Detections>("trackpick::msg::dds_::Detections_"));
  TypeSupport cmd_type(new CdrType<CellCommand>("trackpick::msg::dds_::CellCommand_"));
  TypeSupport image_type(new CdrType<Image>("sensor_msgs::msg::dds_::Image_", 4u << 20));
  image_type.register_type(p);
  TypeSupport tf_type(new CdrType<TFMessage>("tf2_msgs::msg::dds_::TFMessage_"));
  tf_type.register_type(p);
  TypeSupport info_type(new CdrType<CameraInfo>("sensor_msgs::msg::dds_::CameraInfo_"));
  info_type.register_type(p);
  TypeSupport cloud_type(
      new CdrType<PointCloud2>("sensor_msgs::msg::dds_::PointCloud2_", 8u << 20));
  cloud_type.register_type(p);
  js_type.register_type(p);
  det_type.register_type(p);
  cmd_type.register_type(p);
  Topic* js_topic = p->create_topic("rt/joint_states", js_type.get_type_name(), TOPIC_QOS_DEFAULT);
  Topic* det_topic =
      p->create_topic("rt/trackpick/detections", det_type.get_type_name(), TOPIC_QOS_DEFAULT);
  Topic* cmd_topic =
      p->create_topic("rt/trackpick/command", cmd_type.get_type_name(), TOPIC_QOS_DEFAULT);
  // ROS 2's default QoS: reliable, volatile, keep last 10
  DataReaderQos rq = DATAREADER_QOS_DEFAULT;
  rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
  rq.history().kind = KEEP_LAST_HISTORY_QOS;
  rq.history().depth = 10;
  DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = RELIABLE_RELIABILITY_QOS;
  wq.history().kind = KEEP_LAST_HISTORY_QOS;
  wq.history().depth = 10;
  Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
  DataReader* js_reader = sub->create_datareader(js_topic, rq);
  DataReader* det_reader = sub->create_datareader(det_topic, rq);
  DataWriter* cmd_writer = pub->create_datawriter(cmd_topic, wq);
  DataReader* tf_reader = sub->create_datareader(
      p->create_topic("rt/tf", tf_type.get_type_name(), TOPIC_QOS_DEFAULT), rq);
  const char* image_topics[2] = {"rt/kinect/rgb", "rt/kinect/depth"};
  DataReader* image_readers[2] = {};
  for (int i = 0; i < 2; ++i)
    image_readers[i] = sub->create_datareader(
        p->create_topic(image_topics[i], image_type.get_type_name(), TOPIC_QOS_DEFAULT), rq);
  DataReader* info_reader = sub->create_datareader(
      p->create_topic("rt/kinect/camera_info", info_type.get_type_name(), TOPIC_QOS_DEFAULT), rq);
  TypeSupport status_type(new CdrType<RobotStatus>("trackpick::msg::dds_::RobotStatus_"));
  status_type.register_type(p);
  DataReaderQos sq = rq;  // the line's heartbeats: reliable, volatile, keep last 32
  sq.history().depth = 32;
  DataReader* status_reader = sub->create_datareader(
      p->create_topic("rt/trackpick/line/status", status_type.get_type_name(), TOPIC_QOS_DEFAULT),
      sq);
  DataReader* cloud_reader = sub->create_datareader(
      p->create_topic("rt/kinect/points", cloud_type.get_type_name(), TOPIC_QOS_DEFAULT), rq);
  if (!js_reader || !det_reader || !cmd_writer) return 1;
  std::printf("PORT %d\n", 7400 + 250 * domain);
  std::fflush(stdout);

  long joints = 0, tfs = 0;
  Script script;
  const long& joints_every = script.joints_every;
  auto send = [&](const std::string& command, double value) {
    CellCommand c{command, value};
    (void)cmd_writer->write(&c);
  };
  std::string line;
  for (int tick = 0;; ++tick) {
    JointState js;
    Detections det;
    SampleInfo info;
    while (js_reader->take_next_sample(&js, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && ++joints % joints_every == (joints_every > 1 ? 1 : 0)) print(js);
    while (det_reader->take_next_sample(&det, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) print(det);
    {
      TFMessage tf;
      while (tf_reader && tf_reader->take_next_sample(&tf, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data && ++tfs % joints_every == (joints_every > 1 ? 1 : 0)) print(tf);
    }
    for (int i = 0; i < 2; ++i) {
      Image im;
      while (image_readers[i] &&
             image_readers[i]->take_next_sample(&im, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) print(image_topics[i], im);
    }
    {
      CameraInfo ci;
      while (info_reader && info_reader->take_next_sample(&ci, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) print("rt/kinect/camera_info", ci);
      PointCloud2 pc;
      while (cloud_reader && cloud_reader->take_next_sample(&pc, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) print(pc);
      RobotStatus st;
      while (status_reader &&
             status_reader->take_next_sample(&st, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) print(st);
    }
    if (tick % 10 == 0) script.tick(joints, send);
    std::fflush(stdout);
    pollfd pf{STDIN_FILENO, POLLIN, 0};
    if (::poll(&pf, 1, 10) > 0) {
      char c = 0;
      const ssize_t n = ::read(STDIN_FILENO, &c, 1);
      if (n <= 0) break;  // stdin closed: the test is done
      if (c != '\n') {
        line.push_back(c);
        continue;
      }
      const bool more = script.take(line, send);
      line.clear();
      if (!more) break;
    }
  }
  p->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return 0;
}
