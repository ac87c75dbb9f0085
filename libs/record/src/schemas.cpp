#include "trackpick/record/schemas.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace trackpick::record {
namespace {

using nlohmann::json;

json num() { return {{"type", "number"}}; }
json integer() { return {{"type", "integer"}}; }
json text() { return {{"type", "string"}}; }
json array_of(json item) { return {{"type", "array"}, {"items", std::move(item)}}; }
json object(json properties) {
  json required = json::array();
  for (auto it = properties.begin(); it != properties.end(); ++it) required.push_back(it.key());
  return {{"type", "object"}, {"properties", std::move(properties)}, {"required", required}};
}
json time_schema() { return object({{"sec", integer()}, {"nsec", integer()}}); }
json vector3() { return object({{"x", num()}, {"y", num()}, {"z", num()}}); }
json quaternion() { return object({{"x", num()}, {"y", num()}, {"z", num()}, {"w", num()}}); }
json pose() { return object({{"position", vector3()}, {"orientation", quaternion()}}); }
json color() { return object({{"r", num()}, {"g", num()}, {"b", num()}, {"a", num()}}); }

ChannelSpec spec(std::string topic, std::string name, json schema) {
  schema["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  schema["title"] = name;
  ChannelSpec s;
  s.topic = std::move(topic);
  s.schema_name = std::move(name);
  s.schema = schema.dump();
  return s;
}

}  // namespace

ChannelSpec joint_state_channel(std::string topic) {
  return spec(std::move(topic), "trackpick.JointState",
              object({{"timestamp", time_schema()},
                      {"name", array_of(text())},
                      {"position", array_of(num())},
                      {"velocity", array_of(num())},
                      {"effort", array_of(num())}}));
}

ChannelSpec control_status_channel() {
  return spec(std::string(topics::kControlStatus), "trackpick.ControlStatus",
              object({{"timestamp", time_schema()},
                      {"skill", integer()},
                      {"skill_status", integer()},
                      {"safety_flags", integer()},
                      {"core_state", integer()},
                      {"following_error", num()},
                      {"tool_speed", num()},
                      {"compute_us", num()},
                      {"jitter_us", num()}}));
}

ChannelSpec pose_in_frame_channel(std::string topic) {
  return spec(std::move(topic), "foxglove.PoseInFrame",
              object({{"timestamp", time_schema()}, {"frame_id", text()}, {"pose", pose()}}));
}

ChannelSpec frame_transforms_channel(std::string topic) {
  const json transform = object({{"timestamp", time_schema()},
                                 {"parent_frame_id", text()},
                                 {"child_frame_id", text()},
                                 {"translation", vector3()},
                                 {"rotation", quaternion()}});
  return spec(std::move(topic), "foxglove.FrameTransforms",
              object({{"transforms", array_of(transform)}}));
}

ChannelSpec scene_update_channel(std::string topic) {
  const json cube = object({{"pose", pose()}, {"size", vector3()}, {"color", color()}});
  const json text_prim = object({{"pose", pose()},
                                 {"billboard", {{"type", "boolean"}}},
                                 {"font_size", num()},
                                 {"scale_invariant", {{"type", "boolean"}}},
                                 {"color", color()},
                                 {"text", text()}});
  json entity = object({{"timestamp", time_schema()},
                        {"frame_id", text()},
                        {"id", text()},
                        {"lifetime", time_schema()},
                        {"frame_locked", {{"type", "boolean"}}},
                        {"cubes", array_of(cube)},
                        {"spheres", array_of(cube)},
                        {"texts", array_of(text_prim)}});
  entity["required"] = json::array({"timestamp", "frame_id", "id"});
  const json deletion = object({{"timestamp", time_schema()}, {"type", integer()}, {"id", text()}});
  return spec(std::move(topic), "foxglove.SceneUpdate",
              object({{"deletions", array_of(deletion)}, {"entities", array_of(entity)}}));
}

ChannelSpec compressed_image_channel(std::string topic) {
  json data = text();
  data["contentEncoding"] = "base64";
  return spec(std::move(topic), "foxglove.CompressedImage",
              object({{"timestamp", time_schema()},
                      {"frame_id", text()},
                      {"data", data},
                      {"format", text()}}));
}

namespace {
json bytes_field() {
  json b = text();
  b["contentEncoding"] = "base64";
  return b;
}
json point2() { return object({{"x", num()}, {"y", num()}}); }
}  // namespace

ChannelSpec raw_image_channel(std::string topic) {
  return spec(std::move(topic), "foxglove.RawImage",
              object({{"timestamp", time_schema()},
                      {"frame_id", text()},
                      {"width", integer()},
                      {"height", integer()},
                      {"encoding", text()},
                      {"step", integer()},
                      {"data", bytes_field()}}));
}

ChannelSpec camera_calibration_channel(std::string topic) {
  return spec(std::move(topic), "foxglove.CameraCalibration",
              object({{"timestamp", time_schema()},
                      {"frame_id", text()},
                      {"width", integer()},
                      {"height", integer()},
                      {"distortion_model", text()},
                      {"D", array_of(num())},
                      {"K", array_of(num())},
                      {"R", array_of(num())},
                      {"P", array_of(num())}}));
}

ChannelSpec image_annotations_channel(std::string topic) {
  const json points = object({{"timestamp", time_schema()},
                              {"type", integer()},
                              {"points", array_of(point2())},
                              {"outline_color", color()},
                              {"outline_colors", array_of(color())},
                              {"fill_color", color()},
                              {"thickness", num()}});
  const json circle = object({{"timestamp", time_schema()},
                              {"position", point2()},
                              {"diameter", num()},
                              {"thickness", num()},
                              {"fill_color", color()},
                              {"outline_color", color()}});
  const json label = object({{"timestamp", time_schema()},
                             {"position", point2()},
                             {"text", text()},
                             {"font_size", num()},
                             {"text_color", color()},
                             {"background_color", color()}});
  return spec(std::move(topic), "foxglove.ImageAnnotations",
              object({{"circles", array_of(circle)},
                      {"points", array_of(points)},
                      {"texts", array_of(label)}}));
}

ChannelSpec detections_channel() {
  const json box = object({{"u0", num()}, {"v0", num()}, {"u1", num()}, {"v1", num()}});
  json det = object({{"type", text()},
                     {"model_index", integer()},
                     {"pose_base", pose()},
                     {"pose_camera", pose()},
                     {"stable_pose", integer()},
                     {"confidence", num()},
                     {"inlier_ratio", num()},
                     {"explained_ratio", num()},
                     {"rms_m", num()},
                     {"cluster_points", integer()},
                     {"cluster_centroid_base", vector3()},
                     {"chosen", {{"type", "boolean"}}},
                     {"box", box}});
  det["required"] = json::array({"type", "pose_base", "confidence", "chosen"});
  return spec(std::string(topics::kKinectDetections), "trackpick.Detections",
              object({{"timestamp", time_schema()},
                      {"frame_id", text()},
                      {"part", integer()},
                      {"look", integer()},
                      {"processing_ms", num()},
                      {"detections", array_of(det)}}));
}

ChannelSpec webcam_sighting_channel() {
  return spec(std::string(topics::kWebcamSightings), "trackpick.WebcamSighting",
              object({{"timestamp", time_schema()},
                      {"frame_id", text()},
                      {"roi", object({{"u", num()}, {"v", num()}, {"w", num()}, {"h", num()}})},
                      {"located", {{"type", "boolean"}}},
                      {"measured", {{"type", "boolean"}}},
                      {"position_base", vector3()},
                      {"edge", {{"type", "boolean"}}},
                      {"belt_yaw_deg", num()},
                      {"blob_px", point2()},
                      {"blob_area_px", num()},
                      {"silhouette_px", point2()},
                      {"silhouette_area_px", num()}}));
}

ChannelSpec localizations_channel() {
  json blob = object({{"position_base", vector3()},
                      {"height_m", num()},
                      {"area_m2", num()},
                      {"centroid_px", point2()},
                      {"valid_px", integer()},
                      {"target", {{"type", "boolean"}}}});
  blob["required"] = json::array({"position_base", "height_m", "centroid_px", "target"});
  return spec(
      std::string(topics::kKinectLocalizations), "trackpick.Localizations",
      object({{"timestamp", time_schema()}, {"frame_id", text()}, {"blobs", array_of(blob)}}));
}

ChannelSpec interception_channel() {
  const json motion = object({{"position_base", vector3()}, {"velocity_base", vector3()}});
  const json j = object({{"timestamp", time_schema()},
                         {"part", integer()},
                         {"phase", text()},
                         {"estimate_valid", {{"type", "boolean"}}},
                         {"estimate", motion},
                         {"target", motion},
                         {"time_to_go_s", num()},
                         {"rendezvous_base", vector3()},
                         {"close_gripper", {{"type", "boolean"}}}});
  return spec(std::string(topics::kInterception), "trackpick.Interception", j);
}

ChannelSpec grasp_verdict_channel() {
  return spec(std::string(topics::kGraspVerdict), "trackpick.GraspVerdict",
              object({{"timestamp", time_schema()},
                      {"type", text()},
                      {"stable_pose", integer()},
                      {"verdict", text()},
                      {"action", text()},
                      {"skew_estimate_deg", {{"type", json::array({"number", "null"})}}},
                      {"calculation_ms", num()}}));
}

ChannelSpec part_state_channel() {
  const json entry = object({{"part", integer()}, {"state", text()}, {"type", text()}});
  return spec(std::string(topics::kPartStates), "trackpick.PartState",
              object({{"timestamp", time_schema()},
                      {"part", integer()},
                      {"state", text()},
                      {"state_code", integer()},
                      {"t_s", num()},
                      {"type", text()},
                      {"outcome", text()},
                      {"cause", text()},
                      {"forgotten", {{"type", "boolean"}}},
                      {"in_flight", integer()},
                      {"queue", array_of(entry)}}));
}

ChannelSpec log_channel(std::string topic) {
  return spec(std::move(topic), "foxglove.Log",
              object({{"timestamp", time_schema()},
                      {"level", integer()},
                      {"message", text()},
                      {"name", text()},
                      {"file", text()},
                      {"line", integer()}}));
}

ChannelSpec part_outcome_channel() {
  return spec(std::string(topics::kPartOutcomes), "trackpick.PartOutcome",
              object({{"timestamp", time_schema()},
                      {"part", integer()},
                      {"type", text()},
                      {"outcome", text()},
                      {"placed", {{"type", "boolean"}}},
                      {"translation_error_mm", num()}}));
}

std::string base64(std::span<const std::uint8_t> data) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= data.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) |
                            std::uint32_t{data[i + 2]};
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back(kAlphabet[v & 63]);
  }
  if (const std::size_t rest = data.size() - i; rest > 0) {
    std::uint32_t v = std::uint32_t{data[i]} << 16;
    if (rest == 2) v |= std::uint32_t{data[i + 1]} << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

std::string json_time(std::uint64_t t_ns) {
  return fmt::format("{{\"sec\":{},\"nsec\":{}}}", t_ns / 1000000000u, t_ns % 1000000000u);
}

std::string log_message(std::uint64_t t_ns, int level, std::string_view name,
                        std::string_view message) {
  json j = {{"level", level}, {"message", message}, {"name", name}, {"file", ""}, {"line", 0}};
  j["timestamp"] = {{"sec", t_ns / 1000000000u}, {"nsec", t_ns % 1000000000u}};
  return j.dump();
}

}  // namespace trackpick::record
