// The tracking traces of a run's report: each tracked part's true path, the tool's measured path
// and the interception's estimate of the part with its phase, read back from the run's recording
// (run.mcap: /tf_parts at the scene rate, /tool_pose at the record rate, /tracking/interception
// every 20 ms of the interception), over the part's time at the cell.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "trackpick/cell/report.hpp"
#include "trackpick/record/mcap.hpp"

namespace trackpick::cell {
namespace {

struct Sample {
  double t_s = 0;
  double x = 0, y = 0, z = 0;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< a part's orientation
};

// an interception period further than half this from a truth sample belongs to none
constexpr double kEstimateGapS = 0.1;

bool tracked(const PartRecord& p) { return p.track_s >= 0 || p.peak_tool_speed_mps >= 0; }

// the part's time at the cell: from the light sensor to the belt's restart after it (or to the
// next part's arrival when the part was let pass)
std::pair<double, double> window(const RunSummary& s, std::size_t i) {
  const PartRecord& p = s.parts[i];
  double t1 = p.arrival_s + std::max(p.cycle_s, 0.0);
  if (p.cycle_s <= 0 && i + 1 < s.parts.size()) t1 = s.parts[i + 1].arrival_s;
  return {p.arrival_s, std::max(t1, p.arrival_s + 0.5)};
}

Sample position_of(double t_s, const nlohmann::json& translation) {
  return {t_s, translation.at("x").get<double>(), translation.at("y").get<double>(),
          translation.at("z").get<double>()};
}

// one period of an interception: the estimate (when the filter had one) and the phase
struct EstimateSample {
  double t_s = 0;
  bool valid = false;
  Sample p;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< the estimate's velocity [m/s]
  std::string phase;
};

// the sample of `v` nearest to `t_s` (v sorted by time, not empty)
template <class T>
typename std::vector<T>::const_iterator nearest(const std::vector<T>& v, double t_s) {
  auto k =
      std::lower_bound(v.begin(), v.end(), t_s, [](const T& a, double t) { return a.t_s < t; });
  if (k == v.end()) --k;
  if (k != v.begin() && t_s - std::prev(k)->t_s < k->t_s - t_s) --k;
  return k;
}

}  // namespace

bool write_tracking_traces(const std::filesystem::path& recording, const RunSummary& s,
                           const std::filesystem::path& csv, std::string& warning) {
  std::vector<std::size_t> parts;
  for (std::size_t i = 0; i < s.parts.size(); ++i)
    if (tracked(s.parts[i])) parts.push_back(i);
  if (parts.empty() || recording.empty() || !std::filesystem::exists(recording)) return false;
  std::vector<Sample> tool;
  std::map<std::string, std::vector<Sample>> part_paths;  // "part_3" -> its true path
  std::map<int, std::vector<EstimateSample>> estimates;   // part -> its interception's periods
  try {
    record::read_mcap(recording.string(), [&](const record::McapMessage& m) {
      const std::string& topic = m.channel->topic;
      if (topic != "/tool_pose" && topic != "/tf_parts" && topic != "/tracking/interception")
        return;
      const double t_s = 1e-9 * static_cast<double>(m.log_time);
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end());
      if (topic == "/tool_pose") {
        tool.push_back(position_of(t_s, j.at("pose").at("position")));
        return;
      }
      if (topic == "/tracking/interception") {
        EstimateSample e;
        e.t_s = t_s;
        e.valid = j.at("estimate_valid").get<bool>();
        e.p = position_of(t_s, j.at("estimate").at("position_base"));
        const Sample v = position_of(t_s, j.at("estimate").at("velocity_base"));
        e.v = Eigen::Vector3d(v.x, v.y, v.z);
        e.phase = j.at("phase").get<std::string>();
        estimates[j.at("part").get<int>()].push_back(std::move(e));
        return;
      }
      for (const auto& tf : j.at("transforms")) {
        Sample q = position_of(t_s, tf.at("translation"));
        const auto& r = tf.at("rotation");
        q.q = Eigen::Quaterniond(r.at("w").get<double>(), r.at("x").get<double>(),
                                 r.at("y").get<double>(), r.at("z").get<double>())
                  .normalized();
        part_paths[tf.at("child_frame_id").get<std::string>()].push_back(q);
      }
    });
  } catch (const std::exception& e) {
    warning = "tracking plots: cannot read " + recording.string() + ": " + e.what();
    return false;
  }
  if (tool.empty()) {
    warning = "tracking plots: no tool pose in " + recording.string();
    return false;
  }
  std::ofstream out(csv);
  if (!out) {
    warning = "tracking plots: cannot write " + csv.string();
    return false;
  }
  out << "part,type,outcome,t_s,part_x,part_y,part_z,tool_x,tool_y,tool_z,phase,est_x,est_y,"
         "est_z,ref_x,ref_y,ref_z\n";
  bool any = false;
  for (const std::size_t i : parts) {
    const PartRecord& p = s.parts[i];
    const auto it = part_paths.find(fmt::format("part_{}", p.index));
    if (it == part_paths.end()) continue;
    const auto [t0, t1] = window(s, i);
    const std::string type = p.true_type.empty() ? p.recognized_type : p.true_type;
    const auto est = estimates.find(p.index);
    for (const Sample& q : it->second) {
      if (q.t_s < t0 || q.t_s > t1) continue;
      // the tool sample nearest in time (the tool is recorded at least as often as the parts)
      const auto k = nearest(tool, q.t_s);
      out << fmt::format("{},{},{},{:.3f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}", p.index, type,
                         to_string(p.outcome), q.t_s, q.x, q.y, q.z, k->x, k->y, k->z);
      // the interception's period nearest in time, while it ran (none: empty fields)
      const EstimateSample* e = nullptr;
      if (est != estimates.end() && !est->second.empty()) {
        const auto c = nearest(est->second, q.t_s);
        if (std::abs(c->t_s - q.t_s) <= 0.5 * kEstimateGapS) e = &*c;
      }
      if (e && e->valid) {
        // the true position of the point the estimate stands for (the recognized origin's
        // symmetric equivalent; the part's origin when unknown)
        const Eigen::Vector3d b =
            p.tracked_point_part.allFinite() ? p.tracked_point_part : Eigen::Vector3d::Zero();
        const Eigen::Vector3d ref = Eigen::Vector3d(q.x, q.y, q.z) + q.q * b;
        // the estimate carried by its own velocity to the truth's time (they are sampled apart)
        const Eigen::Vector3d pe =
            Eigen::Vector3d(e->p.x, e->p.y, e->p.z) + (q.t_s - e->t_s) * e->v;
        out << fmt::format(",{},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}\n", e->phase, pe.x(),
                           pe.y(), pe.z(), ref.x(), ref.y(), ref.z());
      } else {
        out << fmt::format(",{},,,,,,\n", e ? e->phase : "");
      }
      any = true;
    }
  }
  if (!out) {
    warning = "tracking plots: cannot write " + csv.string();
    return false;
  }
  return any;
}

}  // namespace trackpick::cell
