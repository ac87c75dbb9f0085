#include "trackpick/grasp/operation_db.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy_rad) {
  return (Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// inverse of rpy_matrix (R = Rz(yaw) Ry(pitch) Rx(roll))
Eigen::Vector3d matrix_rpy(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  if (std::abs(std::cos(pitch)) > 1e-6)
    return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
  return {std::atan2(-R(1, 2), R(1, 1)), pitch, 0.0};
}

GraspMode parse_mode(const ConfigNode& n) {
  const std::string s = n.as_choice({"basic", "pinch", "wide", "scissor"});
  if (s == "pinch") return GraspMode::pinch;
  if (s == "wide") return GraspMode::wide;
  if (s == "scissor") return GraspMode::scissor;
  return GraspMode::basic;
}

void check(const Grasp& g) {
  if (g.part.empty()) throw Error("operation db: grasp without a part name");
  if (g.stable_pose < 0) throw Error("operation db: " + g.part + ": stable_pose must be >= 0");
  if (!(g.force_n >= 15.0 && g.force_n <= 60.0))
    throw Error("operation db: " + g.part + ": force_n must be in [15, 60] N (table 4-4)");
  if (!(g.opening_m >= 0.02 && g.opening_m <= 0.155))
    throw Error("operation db: " + g.part + ": opening_m must be in [0.02, 0.155] m");
  if (!(g.approach_m >= 0.0 && g.approach_m <= 0.5))
    throw Error("operation db: " + g.part + ": approach_m must be in [0, 0.5] m");
  if (g.symmetry_order < 0 || g.symmetry_order > 360)
    throw Error("operation db: " + g.part + ": symmetry_order must be in [0, 360]");
  if (!g.T_part_tool.matrix().allFinite())
    throw Error("operation db: " + g.part + ": pose not finite");
}

}  // namespace

const char* to_string(GraspMode m) noexcept {
  switch (m) {
    case GraspMode::basic:
      return "basic";
    case GraspMode::pinch:
      return "pinch";
    case GraspMode::wide:
      return "wide";
    case GraspMode::scissor:
      return "scissor";
  }
  return "unknown";
}

void OperationDb::set(const Grasp& g) {
  check(g);
  for (Grasp& e : grasps_) {
    if (e.part == g.part && e.stable_pose == g.stable_pose) {
      e = g;
      return;
    }
  }
  grasps_.push_back(g);
}

const Grasp* OperationDb::find(const std::string& part, int stable_pose) const noexcept {
  for (const Grasp& g : grasps_)
    if (g.part == part && g.stable_pose == stable_pose) return &g;
  return nullptr;
}

Pose closest_equivalent(const Grasp& g, const Pose& T_part, const Eigen::Matrix3d& R_tool_now,
                        double* rotation_rad) {
  const Pose T0 = T_part * g.T_part_tool;
  // candidates: T0 rotated about its own z (the approach axis through the tool centre)
  const Eigen::Matrix3d M = R_tool_now.transpose() * T0.linear();
  double best_theta = 0.0;
  if (g.symmetry_order == 0) {
    // maximize trace(M Rz(theta)) = (M00 + M11) cos + (M01 - M10) sin + M22
    best_theta = std::atan2(M(0, 1) - M(1, 0), M(0, 0) + M(1, 1));
  } else {
    double best_trace = -1e9;
    for (int k = 0; k < g.symmetry_order; ++k) {
      const double theta = 2.0 * M_PI * k / g.symmetry_order;
      const double tr =
          (M(0, 0) + M(1, 1)) * std::cos(theta) + (M(0, 1) - M(1, 0)) * std::sin(theta) + M(2, 2);
      if (tr > best_trace + 1e-12) {
        best_trace = tr;
        best_theta = theta;
      }
    }
  }
  Pose T = T0;
  T.linear() =
      T0.linear() * Eigen::AngleAxisd(best_theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (rotation_rad) *rotation_rad = Eigen::AngleAxisd(R_tool_now.transpose() * T.linear()).angle();
  return T;
}

GraspChoice OperationDb::select(const std::string& type, int stable_pose, const Pose& T_part,
                                const Eigen::Matrix3d& R_tool_now) const {
  GraspChoice c;
  c.grasp = find(type, stable_pose);
  if (!c.grasp) return c;
  c.T_tool = closest_equivalent(*c.grasp, T_part, R_tool_now, &c.wrist_rotation_rad);
  c.T_pre = c.T_tool * Eigen::Translation3d(0, 0, -c.grasp->approach_m);
  return c;
}

std::vector<GraspChoice> OperationDb::equivalents(const GraspChoice& choice,
                                                  const Eigen::Matrix3d& R_tool_now) {
  std::vector<GraspChoice> out;
  if (!choice.grasp) return out;
  const Grasp& g = *choice.grasp;
  // the closest one first (select()'s choice), then the other rotations about the approach axis
  const int n = g.symmetry_order == 0 ? 12 : g.symmetry_order;
  for (int k = 0; k < n; ++k) {
    GraspChoice c = choice;
    c.T_tool.linear() =
        choice.T_tool.linear() *
        Eigen::AngleAxisd(2.0 * M_PI * k / n, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    c.T_pre = c.T_tool * Eigen::Translation3d(0, 0, -g.approach_m);
    c.wrist_rotation_rad = Eigen::AngleAxisd(R_tool_now.transpose() * c.T_tool.linear()).angle();
    out.push_back(c);
  }
  std::stable_sort(out.begin() + 1, out.end(), [](const GraspChoice& a, const GraspChoice& b) {
    return a.wrist_rotation_rad < b.wrist_rotation_rad;
  });
  return out;
}

GraspChoice OperationDb::select(const std::string& type, const Pose& T_part,
                                const std::vector<Eigen::Vector3d>& stable_up_part,
                                const Eigen::Matrix3d& R_tool_now) const {
  // the part's up axis in its own frame, against each stable pose's
  const Eigen::Vector3d up = T_part.linear().transpose() * Eigen::Vector3d::UnitZ();
  int best = -1;
  double best_dot = -2.0;
  for (std::size_t k = 0; k < stable_up_part.size(); ++k) {
    if (!find(type, static_cast<int>(k))) continue;
    const double d = up.dot(stable_up_part[k].normalized());
    if (d > best_dot) {
      best_dot = d;
      best = static_cast<int>(k);
    }
  }
  if (best < 0) return {};
  GraspChoice c = select(type, best, T_part, R_tool_now);
  c.stable_pose_error_rad = std::acos(std::clamp(best_dot, -1.0, 1.0));
  return c;
}

OperationDb OperationDb::load(const std::string& path) {
  return from_root(ConfigNode::load_file(path));
}

OperationDb OperationDb::parse(const std::string& text, const std::string& origin) {
  return from_root(ConfigNode::load_string(text, origin));
}

OperationDb OperationDb::from_root(const ConfigNode& root) {
  root.allow_only({"grasps"});
  const ConfigNode list = root.at("grasps");
  if (!list.is_sequence()) list.fail("must be a list of grasps");
  OperationDb db;
  for (const ConfigNode& n : list.elements()) {
    n.allow_only({"part", "stable_pose", "position", "rpy_deg", "mode", "opening_m", "force_n",
                  "approach_m", "symmetry_order", "source"});
    Grasp g;
    g.part = n.get_string("part");
    if (g.part.empty()) n.at("part").fail("must not be empty");
    g.stable_pose = static_cast<int>(n.get_int("stable_pose", 0, 63));
    const auto p = n.at("position").as_doubles(3);
    for (double v : p)
      if (!std::isfinite(v) || std::abs(v) > 1.0)
        n.at("position").fail("values must be in [-1, 1] m");
    const auto r = n.at("rpy_deg").as_doubles(3);
    for (double v : r)
      if (!std::isfinite(v) || std::abs(v) > 360.0)
        n.at("rpy_deg").fail("values must be in [-360, 360] deg");
    g.T_part_tool = Pose::Identity();
    g.T_part_tool.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    g.T_part_tool.linear() = rpy_matrix(Eigen::Vector3d(r[0], r[1], r[2]) * kDeg);
    g.mode = parse_mode(n.at("mode"));
    g.opening_m = n.get_double("opening_m", 0.02, 0.155);
    g.force_n = n.get_double("force_n", 15.0, 60.0);  // table 4-4
    g.approach_m = n.get_double("approach_m", 0.0, 0.5);
    g.symmetry_order = static_cast<int>(n.get_int("symmetry_order", 0, 360, 1));
    if (n.has("source"))
      g.generated = n.at("source").as_choice({"taught", "generated"}) == "generated";
    if (db.find(g.part, g.stable_pose))
      n.fail("duplicate grasp for part '" + g.part + "' stable_pose " +
             std::to_string(g.stable_pose));
    db.grasps_.push_back(g);
  }
  return db;
}

void OperationDb::save(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw Error("operation db: cannot write " + path);
  out << "# Operation database (thesis §5.4): taught grasp per part type and stable pose, in the "
         "part frame.\n"
         "# Format: libs/grasp/include/trackpick/grasp/operation_db.hpp\n"
         "grasps:\n";
  for (const Grasp& g : grasps_) out << grasp_yaml_entry(g);
  if (!out) throw Error("operation db: write failed: " + path);
}

std::string grasp_yaml_entry(const Grasp& g, const std::string& comment) {
  const Eigen::Vector3d p = g.T_part_tool.translation();
  const Eigen::Vector3d r = matrix_rpy(g.T_part_tool.linear()) / kDeg;
  std::string out = "  - part: " + g.part + (comment.empty() ? "" : "   # " + comment) + "\n";
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "    stable_pose: %d\n    position: [%.6f, %.6f, %.6f]\n"
                "    rpy_deg: [%.6f, %.6f, %.6f]\n    mode: %s\n",
                g.stable_pose, p.x(), p.y(), p.z(), r.x(), r.y(), r.z(), to_string(g.mode));
  out += buf;
  std::snprintf(
      buf, sizeof(buf),
      "    opening_m: %.4f\n    force_n: %.2f\n    approach_m: %.4f\n    symmetry_order: %d\n",
      g.opening_m, g.force_n, g.approach_m, g.symmetry_order);
  out += buf;
  if (g.generated) out += "    source: generated\n";
  return out;
}

namespace {

// the list entries of a grasps file: [begin, end) line ranges, each from its "- part:" line to the
// line before the next entry or the next line outside the list (a top-level key or the end);
// comment lines between entries belong to the entry above them
struct EntrySpan {
  std::size_t begin = 0, end = 0;
  std::string part;
  bool generated = false;
};

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    const std::size_t stop = nl == std::string::npos ? text.size() : nl;
    lines.push_back(text.substr(at, stop - at));
    at = stop + 1;
  }
  return lines;
}

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// the value of "key: value" without a trailing comment
std::string value_of(const std::string& t, const std::string& key) {
  if (t.rfind(key, 0) != 0) return {};
  std::string v = t.substr(key.size());
  const auto hash = v.find('#');
  if (hash != std::string::npos) v = v.substr(0, hash);
  return trimmed(v);
}

std::vector<EntrySpan> entry_spans(const std::vector<std::string>& lines) {
  std::vector<EntrySpan> spans;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string t = trimmed(lines[i]);
    const bool top_level = !lines[i].empty() && lines[i][0] != ' ' && lines[i][0] != '#';
    if (!spans.empty() && spans.back().end == 0 && top_level) spans.back().end = i;
    if (t.rfind("- ", 0) == 0) {
      if (!spans.empty() && spans.back().end == 0) spans.back().end = i;
      EntrySpan e;
      e.begin = i;
      e.part = value_of(trimmed(t.substr(2)), "part:");
      spans.push_back(e);
    } else if (!spans.empty() && spans.back().end == 0 && value_of(t, "source:") == "generated") {
      spans.back().generated = true;
    }
  }
  if (!spans.empty() && spans.back().end == 0) spans.back().end = lines.size();
  return spans;
}

}  // namespace

std::string with_generated_grasps(const std::string& file_text, const std::string& what,
                                  const std::string& part, const std::vector<Grasp>& generated) {
  std::string text = file_text;
  if (trimmed(text).empty())
    text =
        "# Operation database (thesis §5.4): one grasp per part type and stable pose, in the part "
        "frame.\n# Format: libs/grasp/include/trackpick/grasp/operation_db.hpp\ngrasps: []\n";
  const OperationDb before =
      OperationDb::parse(text, what);  // a file the loader accepts, or a clear error
  std::vector<std::string> lines = split_lines(text);
  std::vector<bool> drop(lines.size(), false);
  std::size_t insert_at = lines.size();  // after the last entry of the list
  for (const EntrySpan& e : entry_spans(lines)) {
    insert_at = e.end;
    if (e.part == part && e.generated)
      for (std::size_t i = e.begin; i < e.end; ++i) drop[i] = true;
  }
  std::string added;
  for (const Grasp& g : generated) {
    const Grasp* taught = before.find(part, g.stable_pose);
    if (taught && !taught->generated) continue;  // the taught grasp wins
    Grasp w = g;
    w.part = part;
    w.generated = true;
    check(w);
    added += grasp_yaml_entry(w, "generated: trackpick parts grasps " + part);
  }
  // an empty list written as "grasps: []" cannot take entries below it
  if (!added.empty())
    for (std::string& l : lines)
      if (trimmed(l) == "grasps: []") l = "grasps:";
  std::string out;
  for (std::size_t i = 0; i <= lines.size(); ++i) {
    if (i == insert_at) out += added;
    if (i < lines.size() && !drop[i]) out += lines[i] + "\n";
  }
  (void)OperationDb::parse(out, what);  // the result loads back
  return out;
}

}  // namespace trackpick::grasp
