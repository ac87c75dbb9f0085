#include "trackpick/record/run_recording.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>

#include "trackpick/common/error.hpp"
#include "trackpick/record/image_encode.hpp"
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
  if (options_.images.enabled) {
    if (!(options_.images.rate_hz >= 0) || options_.images.jpeg_quality < 1 ||
        options_.images.jpeg_quality > 100)
      throw Error(fmt::format(
          "recording: image rate {} Hz (>= 0, 0 = every frame) or JPEG quality {} (1..100) "
          "out of range",
          options_.images.rate_hz, options_.images.jpeg_quality));
    kinect_rgb_ = session_->add_channel(compressed_image_channel(std::string(topics::kKinectRgb)));
    kinect_depth_ = session_->add_channel(raw_image_channel(std::string(topics::kKinectDepth)));
    kinect_cal_ =
        session_->add_channel(camera_calibration_channel(std::string(topics::kKinectCalibration)));
    webcam_rgb_ = session_->add_channel(compressed_image_channel(std::string(topics::kWebcam)));
    webcam_cal_ =
        session_->add_channel(camera_calibration_channel(std::string(topics::kWebcamCalibration)));
    camera_tf_ = session_->add_channel(frame_transforms_channel(std::string(topics::kCameraTf)));
  }
  detections_ = session_->add_channel(detections_channel());
  kinect_ann_ =
      session_->add_channel(image_annotations_channel(std::string(topics::kKinectAnnotations)));
  det_scene_ = session_->add_channel(scene_update_channel(std::string(topics::kDetectionScene)));
  sightings_ = session_->add_channel(webcam_sighting_channel());
  localizations_ = session_->add_channel(localizations_channel());
  webcam_ann_ =
      session_->add_channel(image_annotations_channel(std::string(topics::kWebcamAnnotations)));
  verdicts_ = session_->add_channel(grasp_verdict_channel());
  part_states_ = session_->add_channel(part_state_channel());
  interceptions_ = session_->add_channel(interception_channel());
  intercept_scene_ =
      session_->add_channel(scene_update_channel(std::string(topics::kInterceptionScene)));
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

namespace {

using nlohmann::json;

json rgba(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
json xy(double x, double y) { return {{"x", x}, {"y", y}}; }
json vec3(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }

// a closed outline of the rectangle [u0, u1] x [v0, v1] and its label above it
void put_box(json& points, json& texts, const json& t, double u0, double v0, double u1, double v1,
             const json& color, const std::string& label) {
  points.push_back({{"timestamp", t},
                    {"type", 2},  // LINE_LOOP
                    {"points", json::array({xy(u0, v0), xy(u1, v0), xy(u1, v1), xy(u0, v1)})},
                    {"outline_color", color},
                    {"outline_colors", json::array()},
                    {"fill_color", rgba(0, 0, 0, 0)},
                    {"thickness", 2.0}});
  if (!label.empty())
    texts.push_back({{"timestamp", t},
                     {"position", xy(u0, std::max(0.0, v0 - 4))},
                     {"text", label},
                     {"font_size", 14.0},
                     {"text_color", color},
                     {"background_color", rgba(0, 0, 0, 0.6)}});
}

// {"timestamp":..,"frame_id":"..", then the rest of an image message without the closing brace
std::string image_head(std::uint64_t t_ns, const std::string& frame_id) {
  std::string s = "{\"timestamp\":";
  s.append(json_time(t_ns));
  s.append(",\"frame_id\":");
  s.append(json(frame_id).dump());
  return s;
}

void to_bytes(std::string&& s, std::vector<std::uint8_t>& out) { out.assign(s.begin(), s.end()); }

}  // namespace

bool RunRecording::keep(CameraFrameCounts& c, std::int64_t& last_ns, std::int64_t stamp_ns) {
  ++c.grabbed;
  if (!options_.images.enabled || stamp_ns < 0) return false;
  if (options_.images.rate_hz > 0 && last_ns >= 0) {
    // half a millisecond of slack: a 30 Hz camera's stamps are whole milliseconds
    const auto period = static_cast<std::int64_t>(std::llround(1e9 / options_.images.rate_hz));
    if (stamp_ns - last_ns < period - 500000) return false;
  }
  last_ns = stamp_ns;
  ++c.recorded;
  return true;
}

void RunRecording::kinect_frame(const hal::RgbdFrame& f, const Eigen::Isometry3d& T_base_camera) {
  if (keep(kinect_, kinect_last_ns_, f.stamp_ns)) {
    publish_kinect(f, T_base_camera);
    kinect_held_ok_ = false;
  } else if (options_.images.enabled && f.stamp_ns >= 0) {
    kinect_held_ = f;  // a recognition of it records it after all (buffers reused)
    T_kinect_held_ = T_base_camera;
    kinect_held_ok_ = true;
  }
}

void RunRecording::webcam_frame(const hal::RgbFrame& f, const Eigen::Isometry3d& T_tool_camera) {
  if (keep(webcam_, webcam_last_ns_, f.stamp_ns)) {
    publish_webcam(f, T_tool_camera);
    webcam_held_ok_ = false;
  } else if (options_.images.enabled && f.stamp_ns >= 0) {
    webcam_held_ = f;
    T_webcam_held_ = T_tool_camera;
    webcam_held_ok_ = true;
  }
}

void RunRecording::camera_tf(std::uint64_t t_ns, const std::string& parent,
                             const std::string& child, const Eigen::Isometry3d& T) {
  const json p = pose_json(T);
  const json tf = {{"timestamp", stamp(t_ns)},
                   {"parent_frame_id", parent},
                   {"child_frame_id", child},
                   {"translation", p["position"]},
                   {"rotation", p["orientation"]}};
  session_->write(camera_tf_, t_ns, json{{"transforms", json::array({tf})}}.dump());
}

void RunRecording::calibration(ChannelId id, std::uint64_t t_ns, const std::string& frame_id,
                               const hal::Intrinsics& K, int width, int height) {
  json j = {{"timestamp", stamp(t_ns)},
            {"frame_id", frame_id},
            {"width", width},
            {"height", height},
            {"distortion_model", "plumb_bob"},
            {"D", K.dist},
            {"K", {K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0}},
            {"R", {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}},
            {"P", {K.fx, 0.0, K.cx, 0.0, 0.0, K.fy, K.cy, 0.0, 0.0, 0.0, 1.0, 0.0}}};
  session_->write(id, t_ns, j.dump());
}

void RunRecording::publish_kinect(const hal::RgbdFrame& f, const Eigen::Isometry3d& T_base_camera) {
  const auto t = static_cast<std::uint64_t>(f.stamp_ns);
  const std::string frame_id = f.frame_id.empty() ? "kinect" : f.frame_id;
  for (RunObserver* o : observers_)
    o->on_camera_frame("kinect", t, frame_id, f.intrinsics, f.rgb, &f.depth);
  camera_tf(t, options_.control.base_frame, frame_id, T_base_camera);
  calibration(kinect_cal_, t, frame_id, f.intrinsics, f.rgb.width, f.rgb.height);
  const int quality = options_.images.jpeg_quality;
  if (f.rgb.width > 0 && f.rgb.data.size() == static_cast<std::size_t>(f.rgb.width) *
                                                  static_cast<std::size_t>(f.rgb.height) * 3) {
    session_->write_encoded(
        kinect_rgb_, t, f.rgb.data.size(),
        [t, frame_id, quality, w = f.rgb.width, h = f.rgb.height,
         rgb = f.rgb.data](std::vector<std::uint8_t>& out) {
          to_bytes(compressed_image_message(image_head(t, frame_id), rgb, w, h, quality), out);
        });
  }
  if (f.depth.width > 0 && f.depth.data.size() == static_cast<std::size_t>(f.depth.width) *
                                                      static_cast<std::size_t>(f.depth.height)) {
    session_->write_encoded(kinect_depth_, t, f.depth.data.size() * sizeof(float),
                            [t, frame_id, w = f.depth.width, h = f.depth.height,
                             depth = f.depth.data](std::vector<std::uint8_t>& out) {
                              to_bytes(depth_image_message(image_head(t, frame_id), depth, w, h),
                                       out);
                            });
  }
}

void RunRecording::publish_webcam(const hal::RgbFrame& f, const Eigen::Isometry3d& T_tool_camera) {
  const auto t = static_cast<std::uint64_t>(f.stamp_ns);
  const std::string frame_id = f.frame_id.empty() ? "webcam" : f.frame_id;
  for (RunObserver* o : observers_)
    o->on_camera_frame("webcam", t, frame_id, f.intrinsics, f.rgb, nullptr);
  camera_tf(t, options_.control.tool_frame, frame_id, T_tool_camera);
  calibration(webcam_cal_, t, frame_id, f.intrinsics, f.rgb.width, f.rgb.height);
  if (f.rgb.width <= 0 || f.rgb.data.size() != static_cast<std::size_t>(f.rgb.width) *
                                                   static_cast<std::size_t>(f.rgb.height) * 3)
    return;
  session_->write_encoded(
      webcam_rgb_, t, f.rgb.data.size(),
      [t, frame_id, quality = options_.images.jpeg_quality, w = f.rgb.width, h = f.rgb.height,
       rgb = f.rgb.data](std::vector<std::uint8_t>& out) {
        to_bytes(compressed_image_message(image_head(t, frame_id), rgb, w, h, quality), out);
      });
}

void RunRecording::detections(std::uint64_t t_ns, const std::string& frame_id, int part, int look,
                              double processing_ms, const std::vector<DetectionRecord>& dets) {
  for (RunObserver* o : observers_) o->on_detections(t_ns, frame_id, part, look, dets);
  // the frame recognized is in the recording, whatever the rate limit left out
  if (kinect_held_ok_ && static_cast<std::uint64_t>(kinect_held_.stamp_ns) == t_ns) {
    publish_kinect(kinect_held_, T_kinect_held_);
    ++kinect_.recorded;
    kinect_held_ok_ = false;
  }
  const json t = stamp(t_ns);
  json list = json::array(), points = json::array(), texts = json::array(),
       entities = json::array();
  for (std::size_t i = 0; i < dets.size(); ++i) {
    const DetectionRecord& d = dets[i];
    json j = {{"type", d.type},
              {"model_index", d.model_index},
              {"pose_base", pose_json(d.T_base_part)},
              {"pose_camera", pose_json(d.T_camera_part)},
              {"stable_pose", d.stable_pose},
              {"confidence", d.confidence},
              {"inlier_ratio", d.inlier_ratio},
              {"explained_ratio", d.explained_ratio},
              {"rms_m", d.rms_m},
              {"cluster_points", d.cluster_points},
              {"cluster_centroid_base", vec3(d.cluster_centroid_base)},
              {"chosen", d.chosen}};
    const std::string label = fmt::format("{} {:.2f}", d.type, d.confidence);
    // the chosen detection yellow, the others cyan, an unknown cluster grey
    const json color = d.type == "unknown" ? rgba(0.6, 0.6, 0.6, 1)
                       : d.chosen          ? rgba(1, 0.85, 0.1, 1)
                                           : rgba(0.1, 0.8, 1, 1);
    if (d.has_box) {
      j["box"] = {{"u0", d.u0}, {"v0", d.v0}, {"u1", d.u1}, {"v1", d.v1}};
      put_box(points, texts, t, d.u0, d.v0, d.u1, d.v1, color, label);
    }
    list.push_back(std::move(j));
    if (d.type == "unknown") continue;
    json c = color;
    c["a"] = 0.5;
    json text_pose = pose_json(Eigen::Isometry3d(
        Eigen::Translation3d(d.T_base_part.translation() + Eigen::Vector3d(0, 0, 0.08))));
    entities.push_back({{"timestamp", t},
                        {"frame_id", options_.control.base_frame},
                        {"id", fmt::format("detection_{}", i)},
                        {"lifetime", stamp(0)},
                        {"frame_locked", false},
                        {"cubes", json::array({{{"pose", pose_json(d.T_base_part)},
                                                {"size", vec3(d.size)},
                                                {"color", c}}})},
                        {"spheres", json::array()},
                        {"texts", json::array({{{"pose", text_pose},
                                                {"billboard", true},
                                                {"font_size", 12.0},
                                                {"scale_invariant", true},
                                                {"color", color},
                                                {"text", "seen: " + label}}})}});
  }
  session_->write(detections_, t_ns,
                  json{{"timestamp", t},
                       {"frame_id", frame_id},
                       {"part", part},
                       {"look", look},
                       {"processing_ms", processing_ms},
                       {"detections", list}}
                      .dump());
  session_->write(kinect_ann_, t_ns,
                  json{{"circles", json::array()}, {"points", points}, {"texts", texts}}.dump());
  // every update replaces the previous recognition's boxes (deletion type 1: all)
  session_->write(det_scene_, t_ns,
                  json{{"deletions", json::array({{{"timestamp", t}, {"type", 1}, {"id", ""}}})},
                       {"entities", entities}}
                      .dump());
}

void RunRecording::sighting(std::uint64_t t_ns, const std::string& frame_id,
                            const SightingRecord& s) {
  if (webcam_held_ok_ && static_cast<std::uint64_t>(webcam_held_.stamp_ns) == t_ns) {
    publish_webcam(webcam_held_, T_webcam_held_);
    ++webcam_.recorded;
    webcam_held_ok_ = false;
  }
  const json t = stamp(t_ns);
  session_->write(sightings_, t_ns,
                  json{{"timestamp", t},
                       {"frame_id", frame_id},
                       {"roi", {{"u", s.roi_u}, {"v", s.roi_v}, {"w", s.roi_w}, {"h", s.roi_h}}},
                       {"located", s.located},
                       {"measured", s.measured},
                       {"position_base", vec3(s.p_base_part)},
                       {"edge", s.edge},
                       {"belt_yaw_deg", s.belt_yaw_rad * 180.0 / M_PI},
                       {"blob_px", xy(s.blob_u, s.blob_v)},
                       {"blob_area_px", s.blob_area_px},
                       {"silhouette_px", xy(s.silhouette_u, s.silhouette_v)},
                       {"silhouette_area_px", s.silhouette_area_px}}
                      .dump());
  json points = json::array(), texts = json::array(), circles = json::array();
  const json color = s.measured ? rgba(0.2, 1, 0.2, 1) : rgba(1, 0.3, 0.2, 1);
  if (s.roi_w > 0 && s.roi_h > 0)
    put_box(points, texts, t, s.roi_u, s.roi_v, s.roi_u + s.roi_w, s.roi_v + s.roi_h, color,
            s.measured  ? "measured"
            : s.located ? "located"
                        : "not located");
  if (s.located)
    circles.push_back({{"timestamp", t},
                       {"position", xy(s.blob_u, s.blob_v)},
                       {"diameter", 10.0},
                       {"thickness", 2.0},
                       {"fill_color", rgba(0, 0, 0, 0)},
                       {"outline_color", color}});
  session_->write(webcam_ann_, t_ns,
                  json{{"circles", circles}, {"points", points}, {"texts", texts}}.dump());
}

void RunRecording::localizations(std::uint64_t t_ns, const std::string& frame_id,
                                 const std::vector<LocalizationRecord>& blobs) {
  const json t = stamp(t_ns);
  json list = json::array(), circles = json::array();
  for (const LocalizationRecord& b : blobs) {
    list.push_back({{"position_base", vec3(b.p_base)},
                    {"height_m", b.height_m},
                    {"area_m2", b.area_m2},
                    {"centroid_px", xy(b.u, b.v)},
                    {"valid_px", b.valid_px},
                    {"target", b.target}});
    circles.push_back({{"timestamp", t},
                       {"position", xy(b.u, b.v)},
                       {"diameter", std::max(6.0, 2.0 * b.radius_px)},
                       {"thickness", 2.0},
                       {"fill_color", rgba(0, 0, 0, 0)},
                       {"outline_color", b.target ? rgba(1, 0.4, 1, 1) : rgba(0.6, 0.6, 0.6, 1)}});
  }
  session_->write(localizations_, t_ns,
                  json{{"timestamp", t}, {"frame_id", frame_id}, {"blobs", list}}.dump());
  session_->write(
      kinect_ann_, t_ns,
      json{{"circles", circles}, {"points", json::array()}, {"texts", json::array()}}.dump());
}

void RunRecording::interception(std::uint64_t t_ns, const InterceptionRecord& r) {
  const json t = stamp(t_ns);
  const Eigen::Vector3d meet = r.p_target + std::max(0.0, r.time_to_go_s) * r.v_target;
  session_->write(
      interceptions_, t_ns,
      json{{"timestamp", t},
           {"part", r.part},
           {"phase", r.phase},
           {"estimate_valid", r.estimate_valid},
           {"estimate",
            {{"position_base", vec3(r.p_estimate)}, {"velocity_base", vec3(r.v_estimate)}}},
           {"target", {{"position_base", vec3(r.p_target)}, {"velocity_base", vec3(r.v_target)}}},
           {"time_to_go_s", r.time_to_go_s},
           {"rendezvous_base", vec3(meet)},
           {"close_gripper", r.close_gripper}}
          .dump());
  // the estimate orange, the target magenta, the rendezvous a larger translucent magenta ball;
  // each lasts a quarter second, so the marks go when the interception ends
  const auto ball = [](const Eigen::Vector3d& p, double d, const json& color) {
    return json{{"pose", pose_json(Eigen::Isometry3d(Eigen::Translation3d(p)))},
                {"size", vec3(Eigen::Vector3d::Constant(d))},
                {"color", color}};
  };
  json spheres = json::array(
      {ball(r.p_target, 0.02, rgba(1, 0.2, 1, 1)), ball(meet, 0.04, rgba(1, 0.2, 1, 0.35))});
  if (r.estimate_valid) spheres.push_back(ball(r.p_estimate, 0.025, rgba(1, 0.55, 0.1, 1)));
  const std::string label =
      fmt::format("part {}: {}, meets in {:.2f} s", r.part, r.phase, std::max(0.0, r.time_to_go_s));
  json entity = {{"timestamp", t},
                 {"frame_id", options_.control.base_frame},
                 {"id", "interception"},
                 {"lifetime", stamp(250000000u)},
                 {"frame_locked", false},
                 {"cubes", json::array()},
                 {"spheres", spheres},
                 {"texts", json::array({{{"pose", pose_json(Eigen::Isometry3d(Eigen::Translation3d(
                                                      meet + Eigen::Vector3d(0, 0, 0.06))))},
                                         {"billboard", true},
                                         {"font_size", 12.0},
                                         {"scale_invariant", true},
                                         {"color", rgba(1, 0.2, 1, 1)},
                                         {"text", label}}})}};
  session_->write(intercept_scene_, t_ns,
                  json{{"deletions", json::array()}, {"entities", json::array({entity})}}.dump());
}

void RunRecording::grasp_verdict(std::uint64_t t_ns, const std::string& type, int stable_pose,
                                 const std::string& verdict, const std::string& action,
                                 double skew_estimate_rad, double calculation_ms) {
  json j = {{"timestamp", stamp(t_ns)}, {"type", type},     {"stable_pose", stable_pose},
            {"verdict", verdict},       {"action", action}, {"calculation_ms", calculation_ms}};
  j["skew_estimate_deg"] = std::isfinite(skew_estimate_rad) ? json(skew_estimate_rad * 180.0 / M_PI)
                                                            : json(nullptr);  // none made
  session_->write(verdicts_, t_ns, j.dump());
}

void RunRecording::part_state(std::uint64_t t_ns, const PartStateRecord& s) {
  for (RunObserver* o : observers_) o->on_part_state(t_ns, s);
  json queue = json::array();
  for (const auto& e : s.queue)
    queue.push_back({{"part", e.part}, {"state", e.state}, {"type", e.type}});
  session_->write(part_states_, t_ns,
                  json{{"timestamp", stamp(t_ns)},
                       {"part", s.part},
                       {"state", s.state},
                       {"state_code", s.state_code},
                       {"t_s", s.t_s},
                       {"type", s.type},
                       {"outcome", s.outcome},
                       {"cause", s.cause},
                       {"forgotten", s.forgotten},
                       {"in_flight", static_cast<int>(s.queue.size())},
                       {"queue", queue}}
                      .dump());
}

void RunRecording::close() {
  if (!session_) return;
  session_->close();
}

}  // namespace trackpick::record
