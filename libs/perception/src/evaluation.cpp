#include "trackpick/perception/evaluation.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <limits>
#include <numbers>
#include "trackpick/common/error.hpp"

namespace trackpick::perception {

namespace {
struct Samples {
  std::vector<double> t_mm, r_deg;
};

void finish(RecognitionMetrics& m, const Samples& s) {
  m.type_accuracy =
      m.parts > 0 ? static_cast<double>(m.correct_type) / static_cast<double>(m.parts) : 0.0;
  m.translation_error_mm = summarize(s.t_mm);
  m.rotation_error_deg = summarize(s.r_deg);
}

// the same face rests on the belt, up to the part's symmetry
bool same_stable_pose(const ModelEntry& e, int a, int b) {
  if (a == b) return true;
  const int n = static_cast<int>(e.stable_poses.size());
  if (a < 0 || b < 0 || a >= n || b >= n) return false;
  const Eigen::Vector3d na = e.stable_poses[static_cast<std::size_t>(a)].normal_part.normalized();
  const Eigen::Vector3d nb = e.stable_poses[static_cast<std::size_t>(b)].normal_part.normalized();
  const Eigen::Vector3d axis = e.symmetry.axis.normalized();
  for (const auto& S : e.symmetry.discrete) {
    const Eigen::Vector3d m = S * na;
    if (e.symmetry.continuous ? std::abs(m.dot(axis) - nb.dot(axis)) < 1e-3
                              : m.dot(nb) > 1.0 - 1e-6)
      return true;
  }
  return false;
}

nlohmann::json summary_json(const Summary& s) {
  return {{"p50", s.p50}, {"p99", s.p99}, {"mean", s.mean}, {"max", s.max}, {"n", s.n}};
}

nlohmann::json metrics_json(const RecognitionMetrics& m) {
  return {{"parts", m.parts},
          {"type_accuracy", m.type_accuracy},
          {"correct_type", m.correct_type},
          {"unknown", m.unknown},
          {"wrong_type", m.wrong_type},
          {"missed", m.missed},
          {"false_positives", m.false_positives},
          {"stable_pose_correct", m.stable_pose_correct},
          {"translation_error_mm", summary_json(m.translation_error_mm)},
          {"rotation_error_deg", summary_json(m.rotation_error_deg)}};
}
}  // namespace

std::string EvaluationReport::json() const {
  nlohmann::json j = metrics_json(overall);
  j["source"] = source;
  j["scenes"] = scenes;
  j["latency_ms"] = summary_json(latency_ms);
  j["cpu_ms"] = summary_json(cpu_ms);
  j["segmentation_ms"] = summary_json(segmentation_ms);
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [name, m] : per_type) per[name] = metrics_json(m);
  j["per_type"] = per;
  nlohmann::json misses = nlohmann::json::array();
  for (const RecognitionMiss& m : this->misses) {
    misses.push_back({{"scene", m.scene},
                      {"type", m.type},
                      {"stable_pose_id", m.stable_pose_id},
                      {"outcome", m.outcome},
                      {"detected", m.detected},
                      {"confidence", m.confidence},
                      {"cluster_points", m.cluster_points},
                      {"detections_near", m.detections_near},
                      {"translation_error_mm", m.translation_error_mm},
                      {"rotation_error_deg", m.rotation_error_deg}});
  }
  j["misses"] = misses;
  return j.dump(2);
}

EvaluationReport evaluate_recognition(
    Recognizer& recognizer, SceneSource& source, std::size_t scenes,
    const std::function<void(std::size_t, std::size_t)>& progress) {
  const ModelDb& db = recognizer.db();
  EvaluationReport rep;
  rep.source = source.describe();
  rep.scenes = scenes;
  Samples all;
  std::map<std::string, Samples> per;
  std::vector<double> latency, cpu, segmentation;
  for (const auto& m : db.models) rep.per_type[m.name];
  static const bool debug = std::getenv("TRACKPICK_PERCEPTION_DEBUG") != nullptr;
  for (std::size_t s = 0; s < scenes; ++s) {
    const LabelledScene sc = source.scene(s);
    const RecognitionResult res = recognizer.recognize(sc.frame);
    latency.push_back(res.processing_time_ms);
    cpu.push_back(res.cpu_time_ms);
    segmentation.push_back(res.segmentation_time_ms);
    std::vector<bool> used(res.detections.size(), false);
    for (const PlacedPart& p : sc.parts) {
      int db_index = -1;
      for (std::size_t i = 0; i < db.models.size(); ++i) {
        if (db.models[i].name == p.type) db_index = static_cast<int>(i);
      }
      if (db_index < 0)
        throw Error("evaluation: scene part '" + p.type + "' is not in the model DB");
      const ModelEntry& e = db.models[static_cast<std::size_t>(db_index)];
      RecognitionMetrics& mt = rep.per_type[e.name];
      ++rep.overall.parts;
      ++mt.parts;
      const Eigen::Vector3d com_true = p.T_base_part * e.mass.com;
      // nearest detection by cluster centroid (the part's visible surface centroid lies near its
      // COM)
      int best = -1;
      double best_d = 0.04;  // assumed: 4 cm in the belt plane (parts are placed farther apart)
      for (std::size_t i = 0; i < res.detections.size(); ++i) {
        if (used[i]) continue;
        const double d = (res.detections[i].cluster_centroid_base - com_true).head<2>().norm();
        if (d < best_d) {
          best_d = d;
          best = static_cast<int>(i);
        }
      }
      RecognitionMiss miss;
      miss.scene = s;
      miss.type = e.name;
      miss.stable_pose_id = p.stable_pose_id;
      double radius = 0;
      for (const auto& v : e.mesh.vertices)
        radius = std::max(radius, (v.cast<double>() - e.mass.com).norm());
      for (const Detection& o : res.detections)
        miss.detections_near += (o.cluster_centroid_base - com_true).head<2>().norm() < radius;
      if (best < 0) {
        ++rep.overall.missed;
        ++mt.missed;
        miss.outcome = "missed";
        rep.misses.push_back(miss);
        continue;
      }
      used[static_cast<std::size_t>(best)] = true;
      const Detection& d = res.detections[static_cast<std::size_t>(best)];
      miss.detected = d.type;
      miss.confidence = d.confidence;
      miss.cluster_points = d.cluster_points;
      if (d.model_index < 0) {
        miss.outcome = "unknown";
        rep.misses.push_back(miss);
        if (debug)
          std::fprintf(stderr, "scene %zu: %s (stable pose %d) unknown, confidence %.2f\n", s,
                       e.name.c_str(), p.stable_pose_id, d.confidence);
        ++rep.overall.unknown;
        ++mt.unknown;
        continue;
      }
      if (d.model_index != db_index) {
        miss.outcome = "wrong type";
        rep.misses.push_back(miss);
        ++rep.overall.wrong_type;
        ++mt.wrong_type;
        continue;
      }
      ++rep.overall.correct_type;
      ++mt.correct_type;
      if (same_stable_pose(e, d.stable_pose_id, p.stable_pose_id)) {
        ++rep.overall.stable_pose_correct;
        ++mt.stable_pose_correct;
      }
      const double t_mm = 1000.0 * (d.T_base_part * e.mass.com - com_true).norm();
      const double r_deg =
          180.0 / std::numbers::pi *
          symmetric_rotation_error(e.symmetry, d.T_base_part.linear(), p.T_base_part.linear());
      if (t_mm > 5.0 || r_deg > 5.0) {
        miss.outcome = "pose";
        miss.translation_error_mm = t_mm;
        miss.rotation_error_deg = r_deg;
        rep.misses.push_back(miss);
      }
      if (debug && (t_mm > 5.0 || r_deg > 5.0))
        std::fprintf(stderr, "scene %zu: %s pose error %.1f mm %.1f deg\n", s, e.name.c_str(), t_mm,
                     r_deg);
      all.t_mm.push_back(t_mm);
      all.r_deg.push_back(r_deg);
      per[e.name].t_mm.push_back(t_mm);
      per[e.name].r_deg.push_back(r_deg);
    }
    for (std::size_t i = 0; i < res.detections.size(); ++i) {
      if (!used[i] && res.detections[i].model_index >= 0) ++rep.overall.false_positives;
    }
    if (progress) progress(s + 1, scenes);
  }
  finish(rep.overall, all);
  for (auto& [name, m] : rep.per_type) finish(m, per[name]);
  rep.latency_ms = summarize(latency);
  rep.cpu_ms = summarize(cpu);
  rep.segmentation_ms = summarize(segmentation);
  return rep;
}

}  // namespace trackpick::perception
