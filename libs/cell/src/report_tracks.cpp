// The tracking traces of a run's report: each tracked part's true path and the tool's measured
// path, read back from the run's recording (run.mcap: /tf_parts at the scene rate, /tool_pose at
// the record rate), over the part's time at the cell.
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "trackpick/cell/report.hpp"
#include "trackpick/record/mcap.hpp"

namespace trackpick::cell {
namespace {

struct Sample {
  double t_s = 0;
  double x = 0, y = 0, z = 0;
};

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

}  // namespace

bool write_tracking_traces(const std::filesystem::path& recording, const RunSummary& s,
                           const std::filesystem::path& csv, std::string& warning) {
  std::vector<std::size_t> parts;
  for (std::size_t i = 0; i < s.parts.size(); ++i)
    if (tracked(s.parts[i])) parts.push_back(i);
  if (parts.empty() || recording.empty() || !std::filesystem::exists(recording)) return false;
  std::vector<Sample> tool;
  std::map<std::string, std::vector<Sample>> part_paths;  // "part_3" -> its true path
  try {
    record::read_mcap(recording.string(), [&](const record::McapMessage& m) {
      const std::string& topic = m.channel->topic;
      if (topic != "/tool_pose" && topic != "/tf_parts") return;
      const double t_s = 1e-9 * static_cast<double>(m.log_time);
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end());
      if (topic == "/tool_pose") {
        tool.push_back(position_of(t_s, j.at("pose").at("position")));
        return;
      }
      for (const auto& tf : j.at("transforms"))
        part_paths[tf.at("child_frame_id").get<std::string>()].push_back(
            position_of(t_s, tf.at("translation")));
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
  out << "part,type,outcome,t_s,part_x,part_y,part_z,tool_x,tool_y,tool_z\n";
  bool any = false;
  for (const std::size_t i : parts) {
    const PartRecord& p = s.parts[i];
    const auto it = part_paths.find(fmt::format("part_{}", p.index));
    if (it == part_paths.end()) continue;
    const auto [t0, t1] = window(s, i);
    const std::string type = p.true_type.empty() ? p.recognized_type : p.true_type;
    for (const Sample& q : it->second) {
      if (q.t_s < t0 || q.t_s > t1) continue;
      // the tool sample nearest in time (the tool is recorded at least as often as the parts)
      auto k = std::lower_bound(tool.begin(), tool.end(), q.t_s,
                                [](const Sample& a, double t) { return a.t_s < t; });
      if (k == tool.end()) --k;
      if (k != tool.begin() && q.t_s - std::prev(k)->t_s < k->t_s - q.t_s) --k;
      out << fmt::format("{},{},{},{:.3f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}\n", p.index,
                         type, to_string(p.outcome), q.t_s, q.x, q.y, q.z, k->x, k->y, k->z);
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
