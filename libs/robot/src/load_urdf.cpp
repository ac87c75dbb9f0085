// URDF serial arms through urdfdom: moving joints become chain joints, fixed joints are folded
// into the neighbouring transforms, fixed links' inertia into the moving link that carries them.
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include "trackpick/common/error.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::robot {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// URDF carries no acceleration/jerk limits: assumed generic defaults for OTG use
constexpr double kDefaultAcceleration = 5.0;  // [rad/s^2] or [m/s^2], assumed
constexpr double kDefaultJerk = 50.0;         // [rad/s^3] or [m/s^3], assumed

Pose to_pose(const urdf::Pose& p) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

LinkInertia link_inertia(const urdf::Link& link) {
  LinkInertia l;
  if (!link.inertial) return l;
  const auto& in = *link.inertial;
  const Pose T = to_pose(in.origin);
  l.mass = in.mass;
  l.com = T.translation();
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  l.inertia = T.linear() * I * T.linear().transpose();
  return l;
}

// collects urdfdom's console messages during one parse, so they end up in our error text
class CaptureOutput : public console_bridge::OutputHandler {
 public:
  CaptureOutput() { console_bridge::useOutputHandler(this); }
  ~CaptureOutput() override { console_bridge::restorePreviousOutputHandler(); }
  CaptureOutput(const CaptureOutput&) = delete;
  CaptureOutput& operator=(const CaptureOutput&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN)
      text_ += (text_.empty() ? "" : "; ") + text;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// urdfdom's links hold their children by shared_ptr, so a joint loop (a link that is its own
// ancestor) is a reference cycle that would never be freed. Cutting the child lists when the
// loader returns frees every link whatever the file held.
struct CutUrdfTree {
  urdf::ModelInterfaceSharedPtr model;
  ~CutUrdfTree() {
    if (!model) return;
    for (auto& entry : model->links_) {
      entry.second->child_links.clear();
      entry.second->child_joints.clear();
    }
  }
};

// The first byte that does not start a valid UTF-8 sequence (overlong forms, surrogates and
// code points above U+10FFFF included), or npos.
std::size_t first_invalid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c == 0) return i;           // (a NUL is valid UTF-8, but no XML character)
    if (c < 0x80) {
      ++i;
      continue;
    }
    if (c >= 0xC2 && c <= 0xDF) {
      n = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 2;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (s.size() - i <= n) return i;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return i;
    }
    i += n + 1;
  }
  return std::string::npos;
}

// urdfdom 3.0 parses with TinyXML 2.6.2 (Debian's libtinyxml, unmaintained since 2011, with
// published defects on malformed input: an endless loop in TiXmlParsingData::Stamp,
// CVE-2021-42260; a read past the end in its declaration parser, CVE-2023-34194) and the fuzzer
// reported a heap-buffer-overflow under it (tests/fuzz/regression/robot_urdf/
// heap_overflow.urdf). So the text is checked first: valid UTF-8 without NUL, then parsed by
// tinyxml2 (maintained, fuzzed continuously, element depth capped at 100). Only what tinyxml2
// accepted, printed back by it (the root element alone: no declaration, DOCTYPE, comment or
// processing instruction; attributes quoted and escaped), reaches urdfdom.
std::string checked_urdf_xml(const std::string& xml, const std::string& origin) {
  if (const std::size_t at = first_invalid_utf8(xml); at != std::string::npos)
    throw ConfigError(origin, "<robot>",
                      fmt::format("malformed URDF: not UTF-8 text (byte {} is 0x{:02x})", at,
                                  static_cast<unsigned char>(xml[at])));
  // urdfdom hands the text of a value it cannot parse to console_bridge as a printf format: a '%'
  // in the file is a format directive there ("%n" writes through a null pointer: the fuzzer's
  // tests/fuzz/regression/robot_urdf/percent_format.urdf). No URDF value needs one.
  if (const std::size_t at = xml.find('%'); at != std::string::npos)
    throw ConfigError(
        origin, "<robot>",
        fmt::format("malformed URDF: a '%' at byte {} (not allowed in a URDF here)", at));
  tinyxml2::XMLDocument doc(true, tinyxml2::PRESERVE_WHITESPACE);
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw ConfigError(origin, "<robot>", std::string("malformed URDF: ") + doc.ErrorStr());
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (root == nullptr) throw ConfigError(origin, "<robot>", "malformed URDF: no root element");
  tinyxml2::XMLPrinter printer(nullptr, /*compact=*/true);
  root->Accept(&printer);
  return std::string(printer.CStr(), static_cast<std::size_t>(printer.CStrSize() - 1));
}

// One number per token of attribute `name` of `e`; empty when the attribute is absent.
std::vector<double> numbers(const tinyxml2::XMLElement& e, const char* name,
                            const std::string& origin) {
  std::vector<double> v;
  const char* text = e.Attribute(name);
  if (text == nullptr) return v;
  std::istringstream in{std::string(text)};
  std::string token;
  while (in >> token) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(token, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != token.size() || !std::isfinite(x))
      throw ConfigError(origin, std::string("<trackpick>.") + name,
                        fmt::format("'{}' is not a number", token));
    v.push_back(x);
  }
  return v;
}

// What a URDF has no element for, from an optional <trackpick> element under <robot> (urdfdom
// skips elements it does not know): home_deg, max_acceleration [rad/s^2], max_jerk [rad/s^3]
// (one value per moving joint, separated by spaces), max_tool_speed [m/s], max_payload [kg].
void read_extension(const std::string& checked, const std::string& origin, RobotModel& m) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(checked.data(), checked.size()) != tinyxml2::XML_SUCCESS) return;
  const tinyxml2::XMLElement* e = doc.RootElement()->FirstChildElement("trackpick");
  if (e == nullptr) return;
  for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a != nullptr; a = a->Next()) {
    const std::string name = a->Name();
    if (name != "home_deg" && name != "max_acceleration" && name != "max_jerk" &&
        name != "max_tool_speed" && name != "max_payload")
      throw ConfigError(origin, "<trackpick>." + name,
                        "unknown attribute (home_deg, max_acceleration, max_jerk, "
                        "max_tool_speed, max_payload)");
  }
  const auto n = static_cast<std::size_t>(m.dof());
  auto per_joint = [&](const char* name) {
    std::vector<double> v = numbers(*e, name, origin);
    if (!v.empty() && v.size() != n)
      throw ConfigError(origin, std::string("<trackpick>.") + name,
                        fmt::format("{} values for {} moving joints", v.size(), n));
    return v;
  };
  const std::vector<double> home = per_joint("home_deg"), acc = per_joint("max_acceleration"),
                            jerk = per_joint("max_jerk");
  for (std::size_t i = 0; i < home.size(); ++i)
    m.home[static_cast<Eigen::Index>(i)] = home[i] * M_PI / 180.0;
  for (std::size_t i = 0; i < acc.size(); ++i) m.joints[i].max_acceleration = acc[i];
  for (std::size_t i = 0; i < jerk.size(); ++i) m.joints[i].max_jerk = jerk[i];
  auto scalar = [&](const char* name, double& out) {
    const std::vector<double> v = numbers(*e, name, origin);
    if (v.empty()) return;
    if (v.size() != 1 || !(v[0] >= 0))
      throw ConfigError(origin, std::string("<trackpick>.") + name, "one value >= 0");
    out = v[0];
  };
  scalar("max_tool_speed", m.max_tool_speed);
  scalar("max_payload", m.max_payload);
}

}  // namespace

RobotModel load_robot_urdf_string(const std::string& xml, const std::string& origin,
                                  const std::string& tip_link) {
  const std::string checked = checked_urdf_xml(xml, origin);
  urdf::ModelInterfaceSharedPtr urdf;
  std::string parser_says;
  try {
    const CaptureOutput capture;
    urdf = urdf::parseURDF(checked);
    parser_says = capture.text();
  } catch (const std::exception& e) {
    throw ConfigError(origin, "<robot>", std::string("malformed URDF: ") + e.what());
  }
  const CutUrdfTree cut{urdf};
  if (!urdf || !urdf->getRoot())
    throw ConfigError(
        origin, "<robot>",
        "malformed URDF" + (parser_says.empty() ? std::string(" (urdfdom could not parse it)")
                                                : ": " + parser_says));

  // every link must hang from the root: a loop (a joint whose child is its own ancestor) leaves
  // its links unreached, and a walk up from a tip on it would never end
  {
    std::set<const urdf::Link*> reached;
    std::vector<urdf::LinkConstSharedPtr> todo{urdf->getRoot()};
    while (!todo.empty()) {
      const urdf::LinkConstSharedPtr l = todo.back();
      todo.pop_back();
      if (!reached.insert(l.get()).second) continue;
      for (const auto& c : l->child_links) todo.push_back(c);
    }
    std::vector<urdf::LinkSharedPtr> all;
    urdf->getLinks(all);
    for (const auto& l : all)
      if (reached.count(l.get()) == 0)
        throw ConfigError(
            origin, "link '" + l->name + "'",
            "not reached from the root link '" + urdf->getRoot()->name + "' (a joint loop?)");
  }

  // the tip: given, or the single leaf
  urdf::LinkConstSharedPtr tip;
  if (!tip_link.empty()) {
    tip = urdf->getLink(tip_link);
    if (!tip) throw ConfigError(origin, "link '" + tip_link + "'", "tip link not found");
  } else {
    std::vector<urdf::LinkSharedPtr> links;
    urdf->getLinks(links);
    std::vector<std::string> leaves;
    for (const auto& l : links)
      if (l->child_joints.empty()) {
        leaves.push_back(l->name);
        tip = l;
      }
    if (leaves.size() != 1) {
      std::string list;
      for (const auto& n : leaves) list += (list.empty() ? "" : ", ") + n;
      throw ConfigError(origin, "<robot>",
                        "not a single chain: leaves " + list + " (name the tip link)");
    }
  }
  std::vector<urdf::JointConstSharedPtr> chain;  // root to tip
  for (auto l = tip; l && l->parent_joint; l = l->getParent())
    chain.insert(chain.begin(), l->parent_joint);

  RobotModel m;
  m.source = origin;
  m.name = urdf->getName();
  m.link_names.push_back(urdf->getRoot()->name);
  Pose pending =
      Pose::Identity();  // from the last moving link frame (or the root) to the current link
  // the links past the last moving joint are the tool (a gripper, a TCP frame): their inertia
  // becomes the model's tool inertia in the flange frame
  std::size_t last_moving = 0;
  for (std::size_t k = 0; k < chain.size(); ++k)
    if (chain[k]->type != urdf::Joint::FIXED) last_moving = k;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const urdf::Joint& uj = *chain[k];
    const std::string field = "joint '" + uj.name + "'";
    const auto child = urdf->getLink(uj.child_link_name);
    if (uj.type == urdf::Joint::FIXED) {
      pending = pending * to_pose(uj.parent_to_joint_origin_transform);
      if (k > last_moving && child)
        m.tool = combine_inertia(m.tool, link_inertia(*child), pending);
      else if (!m.links.empty() && child)
        m.links.back() = combine_inertia(m.links.back(), link_inertia(*child), pending);
      continue;
    }
    if (uj.type != urdf::Joint::REVOLUTE && uj.type != urdf::Joint::CONTINUOUS &&
        uj.type != urdf::Joint::PRISMATIC)
      throw ConfigError(origin, field + ".type",
                        "unsupported joint type (only revolute, continuous, prismatic, fixed)");
    Joint j;
    j.name = uj.name;
    j.type = uj.type == urdf::Joint::REVOLUTE     ? JointType::revolute
             : uj.type == urdf::Joint::CONTINUOUS ? JointType::continuous
                                                  : JointType::prismatic;
    j.T_before = pending * to_pose(uj.parent_to_joint_origin_transform);
    pending = Pose::Identity();
    const Eigen::Vector3d axis(uj.axis.x, uj.axis.y, uj.axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-9)
      throw ConfigError(origin, field + ".axis", "zero or invalid axis");
    j.axis = axis.normalized();
    if (j.type == JointType::continuous) {
      j.lower = -kInf;
      j.upper = kInf;
    } else {
      if (!uj.limits) throw ConfigError(origin, field + ".limit", "missing limit");
      j.lower = uj.limits->lower;
      j.upper = uj.limits->upper;
      if (!(j.lower <= j.upper))
        throw ConfigError(origin, field + ".limit",
                          fmt::format("lower {} above upper {}", j.lower, j.upper));
    }
    if (!uj.limits || !(uj.limits->velocity > 0) || !std::isfinite(uj.limits->velocity))
      throw ConfigError(origin, field + ".limit.velocity", "velocity limit must be > 0");
    if (!(uj.limits->effort > 0) || !std::isfinite(uj.limits->effort))
      throw ConfigError(origin, field + ".limit.effort", "effort limit must be > 0");
    j.max_velocity = uj.limits->velocity;
    j.max_torque = uj.limits->effort;
    j.peak_torque = j.max_torque;
    j.max_acceleration = kDefaultAcceleration;
    j.max_jerk = kDefaultJerk;
    j.gear_ratio = 0;
    if (uj.dynamics) {
      j.damping = uj.dynamics->damping;
      j.friction = uj.dynamics->friction;
    }
    m.joints.push_back(std::move(j));
    m.links.push_back(child ? link_inertia(*child) : LinkInertia{});
    m.link_names.push_back(uj.child_link_name);
  }
  if (m.joints.empty())
    throw ConfigError(origin, "<robot>", "no moving joint between root and tip");
  m.T_flange_tool = pending;  // fixed joints after the last moving one lead to the tip frame
  m.home = Eigen::VectorXd::Zero(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    if (m.joints[i].bounded()) m.home[i] = std::clamp(0.0, m.joints[i].lower, m.joints[i].upper);
  read_extension(checked, origin, m);
  m.validate();
  return m;
}

RobotModel load_robot(const std::string& path, const std::string& tip_link) {
  auto ends_with = [&](const char* s) {
    const std::string e(s);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open robot file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (ends_with(".yaml") || ends_with(".yml")) return load_robot_yaml_string(ss.str(), path);
  if (ends_with(".urdf")) return load_robot_urdf_string(ss.str(), path, tip_link);
  throw ConfigError(path, "", "unknown robot file type (expected .yaml, .yml or .urdf)");
}

}  // namespace trackpick::robot
