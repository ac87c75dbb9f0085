#include "trackpick/record/run_recording.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>

#include "trackpick/record/live_server.hpp"
#include "trackpick/record/live_sink.hpp"
#include "trackpick/record/schemas.hpp"

namespace trackpick::record {
namespace {

nlohmann::json pose_json(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  const Eigen::Vector3d p = T.translation();
  return {{"position", {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}},
          {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

nlohmann::json stamp(std::uint64_t t_ns) {
  return {{"sec", t_ns / 1000000000u}, {"nsec", t_ns % 1000000000u}};
}

}  // namespace

RunRecording::RunRecording(const RunRecordingOptions& options)
    : options_(options), session_(std::make_unique<RecordSession>()) {
  if (!options_.mcap_path.empty())
    session_->add_sink(std::make_shared<McapSink>(options_.mcap_path));
  if (options_.live_port >= 0) {
    LiveServerOptions lo;
    lo.host = options_.live_host;
    lo.port = static_cast<std::uint16_t>(options_.live_port);
    live_ = std::make_shared<LiveServer>(lo);
    session_->add_sink(std::make_shared<LiveSink>(live_));
  }
  control_ = std::make_unique<ControlChannels>(*session_, options_.control);
  scene_ = session_->add_channel(scene_update_channel());
  tf_ = session_->add_channel(frame_transforms_channel("/tf_parts"));
  events_ = session_->add_channel(log_channel());
  outcomes_ = session_->add_channel(part_outcome_channel());
}

RunRecording::~RunRecording() {
  try {
    close();
  } catch (...) {
    // destructor: close() reported it to whoever called it
  }
}

std::uint16_t RunRecording::live_port() const { return live_ ? live_->port() : 0; }

void RunRecording::scene(std::uint64_t t_ns, const std::vector<SceneItem>& items) {
  using nlohmann::json;
  json transforms = json::array(), entities = json::array();
  for (const SceneItem& it : items) {
    const json p = pose_json(it.T_base);
    transforms.push_back({{"timestamp", stamp(t_ns)},
                          {"parent_frame_id", options_.control.base_frame},
                          {"child_frame_id", it.id},
                          {"translation", p["position"]},
                          {"rotation", p["orientation"]}});
    const json color = {{"r", it.r}, {"g", it.g}, {"b", it.b}, {"a", it.a}};
    json text_pose = pose_json(Eigen::Isometry3d(
        Eigen::Translation3d(it.T_base.translation() + Eigen::Vector3d(0, 0, 0.06))));
    entities.push_back(
        {{"timestamp", stamp(t_ns)},
         {"frame_id", options_.control.base_frame},
         {"id", it.id},
         {"lifetime", stamp(0)},
         {"frame_locked", false},
         {"cubes",
          json::array({{{"pose", p},
                        {"size", {{"x", it.size.x()}, {"y", it.size.y()}, {"z", it.size.z()}}},
                        {"color", color}}})},
         {"spheres", json::array()},
         {"texts", json::array({{{"pose", text_pose},
                                 {"billboard", true},
                                 {"font_size", 12.0},
                                 {"scale_invariant", true},
                                 {"color", {{"r", 1.0}, {"g", 1.0}, {"b", 1.0}, {"a", 1.0}}},
                                 {"text", it.label}}})}});
  }
  session_->write(tf_, t_ns, json{{"transforms", transforms}}.dump());
  session_->write(scene_, t_ns, json{{"deletions", json::array()}, {"entities", entities}}.dump());
}

void RunRecording::event(std::uint64_t t_ns, int level, const std::string& text) {
  session_->write(events_, t_ns, log_message(t_ns, level, "cell", text));
}

void RunRecording::outcome(std::uint64_t t_ns, int part, const std::string& type,
                           const std::string& outcome, bool placed, double translation_error_mm) {
  nlohmann::json j = {{"timestamp", stamp(t_ns)},
                      {"part", part},
                      {"type", type},
                      {"outcome", outcome},
                      {"placed", placed}};
  j["translation_error_mm"] = std::isfinite(translation_error_mm) ? translation_error_mm : -1.0;
  session_->write(outcomes_, t_ns, j.dump());
  event(t_ns, placed ? 2 : 3, fmt::format("part {} ({}): {}", part, type, outcome));
}

void RunRecording::close() {
  if (!session_) return;
  session_->close();
}

}  // namespace trackpick::record
