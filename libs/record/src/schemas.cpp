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
