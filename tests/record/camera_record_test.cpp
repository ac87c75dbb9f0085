// Camera frames in the recording: the tap hands the cell exactly what the camera gives and records
// what the cell grabs; the image messages (JPEG RGB, 16UC1 depth in mm, calibration, the camera's
// frame) read back with the right fields; the rate limit keeps the frames it says; detections and
// part states are well-formed JSON on their channels.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/record/camera_tap.hpp"
#include "trackpick/record/image_encode.hpp"
#include "trackpick/record/mcap.hpp"
#include "trackpick/record/run_recording.hpp"
#include "trackpick/record/schemas.hpp"

using namespace trackpick::record;
namespace hal = trackpick::hal;
using nlohmann::json;

namespace {

// RFC 4648 base64 back to bytes (the test's own decoder)
std::vector<std::uint8_t> unbase64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    const int v = val(c);
    if (v < 0) continue;  // padding
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

constexpr int kW = 64, kH = 48;

// a Kinect that makes a new frame at 30 Hz of its clock: RGB a gradient, depth 0.5 m + 1 mm per
// column, with a hole (0) and a NaN
class FakeKinect final : public hal::RgbdCamera {
 public:
  FakeKinect() : hal::RgbdCamera("kinect") {}
  hal::Intrinsics intrinsics() const noexcept override {
    hal::Intrinsics k;
    k.fx = 50, k.fy = 51, k.cx = 31.5, k.cy = 23.5, k.width = kW, k.height = kH;
    k.dist = {0.1, -0.01, 0, 0, 0.001};
    return k;
  }
  double rate_hz() const noexcept override { return 30.0; }
  hal::FrameResult grab(hal::RgbdFrame& out) override {
    ++grabs;
    if (!active()) return hal::FrameResult::kInvalidState;
    if (fail_next) {
      fail_next = false;
      (void)set_fault("fake camera broke");
      return hal::FrameResult::kFault;
    }
    if (!fresh) return hal::FrameResult::kNoNewFrame;
    fresh = false;
    out.stamp_ns = stamp_ns;
    out.sequence = ++seq;
    out.frame_id = "kinect";
    out.intrinsics = intrinsics();
    out.rgb.resize(kW, kH);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        auto* px = &out.rgb.data[(static_cast<std::size_t>(v) * kW + u) * 3];
        px[0] = static_cast<std::uint8_t>(4 * u), px[1] = static_cast<std::uint8_t>(5 * v);
        px[2] = 128;
      }
    out.depth.resize(kW, kH);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        out.depth.data[static_cast<std::size_t>(v) * kW + u] =
            0.5f + 0.001f * static_cast<float>(u);
    out.depth.data[0] = 0.f;
    out.depth.data[1] = std::nanf("");
    return hal::FrameResult::kNewFrame;
  }
  void next(std::int64_t t_ns) {
    stamp_ns = t_ns;
    fresh = true;
  }
  int grabs = 0;
  bool fresh = false, fail_next = false;
  std::int64_t stamp_ns = 0;
  std::uint64_t seq = 0;
};

struct Read {
  std::map<std::string, std::vector<json>> by_topic;
  std::map<std::string, std::string> schema_of;
  std::map<std::string, std::vector<std::uint64_t>> times;
};

Read read_back(const std::string& path) {
  Read r;
  read_mcap(path, [&](const McapMessage& m) {
    const std::string topic = m.channel->topic;
    r.by_topic[topic].push_back(
        json::parse(std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size())));
    r.schema_of[topic] = m.schema ? m.schema->name : "";
    r.times[topic].push_back(m.log_time);
  });
  return r;
}

}  // namespace

TEST(CameraRecord, Base64MatchesTheRfcTestVectors) {
  auto enc = [](const std::string& s) {
    return base64({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()});
  };
  EXPECT_EQ(enc(""), "");
  EXPECT_EQ(enc("f"), "Zg==");
  EXPECT_EQ(enc("fo"), "Zm8=");
  EXPECT_EQ(enc("foo"), "Zm9v");
  EXPECT_EQ(enc("foob"), "Zm9vYg==");
  EXPECT_EQ(enc("fooba"), "Zm9vYmE=");
  EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
}

TEST(CameraRecord, DepthBecomesLittleEndianMillimetresWithHolesZero) {
  const std::vector<float> d = {0.5f, 1.2345f, 0.f, std::nanf(""), -1.f, 70.f};
  const std::vector<std::uint8_t> px = depth_to_16uc1_mm(d);
  ASSERT_EQ(px.size(), 12u);
  auto at = [&](int i) { return px[2 * i] | (px[2 * i + 1] << 8); };
  EXPECT_EQ(at(0), 500);
  EXPECT_EQ(at(1), 1235);  // rounded
  EXPECT_EQ(at(2), 0);
  EXPECT_EQ(at(3), 0);
  EXPECT_EQ(at(4), 0);
  EXPECT_EQ(at(5), 0);  // beyond 65.535 m
  EXPECT_THROW(depth_image_message("{", d, 4, 4), trackpick::Error);
}

TEST(CameraRecord, TheTapPassesFramesAndLifecycleThroughAndRecordsWhatTheCellGrabs) {
  FakeKinect cam;
  ASSERT_EQ(cam.configure(), hal::Result::kOk);
  std::vector<std::uint64_t> taken;
  RgbdCameraTap tap(cam, [&](const hal::RgbdFrame& f) { taken.push_back(f.sequence); });
  EXPECT_EQ(tap.state(), hal::State::kInactive);
  EXPECT_EQ(tap.name(), "kinect");
  hal::RgbdFrame f;
  EXPECT_EQ(tap.grab(f), hal::FrameResult::kInvalidState);
  EXPECT_EQ(cam.grabs, 0);  // an inactive tap does not ask the camera
  ASSERT_EQ(tap.activate(), hal::Result::kOk);
  EXPECT_TRUE(cam.active());
  EXPECT_EQ(tap.grab(f), hal::FrameResult::kNoNewFrame);
  cam.next(1000000);
  EXPECT_EQ(tap.grab(f), hal::FrameResult::kNewFrame);
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(tap.grab(f), hal::FrameResult::kNoNewFrame);
  EXPECT_EQ(cam.grabs, 3);  // one camera grab per active tap grab, never more
  ASSERT_EQ(taken.size(), 1u);
  // a fault of the camera is the tap's, and its reset and restart reach the camera
  cam.fail_next = true;
  EXPECT_EQ(tap.grab(f), hal::FrameResult::kFault);
  EXPECT_EQ(tap.state(), hal::State::kFault);
  EXPECT_EQ(tap.fault_message(), "fake camera broke");
  ASSERT_EQ(tap.reset_fault(), hal::Result::kOk);
  EXPECT_EQ(cam.state(), hal::State::kInactive);
  ASSERT_EQ(tap.activate(), hal::Result::kOk);
  cam.next(2000000);
  EXPECT_EQ(tap.grab(f), hal::FrameResult::kNewFrame);
  ASSERT_EQ(tap.deactivate(), hal::Result::kOk);
  EXPECT_FALSE(cam.active());
  EXPECT_EQ(taken, (std::vector<std::uint64_t>{1, 2}));
}

TEST(CameraRecord, GrabbedFramesReadBackAsImagesWithCalibrationAndFrames) {
  const std::string path = trackpick::test::scratch_path("cam.mcap").string();
  RunRecordingOptions o;
  o.mcap_path = path;
  o.images.rate_hz = 0;  // every frame
  FakeKinect cam;
  ASSERT_EQ(cam.configure(), hal::Result::kOk);
  Eigen::Isometry3d T_base_kinect = Eigen::Isometry3d::Identity();
  T_base_kinect.translation() << 0.4, -0.2, 1.1;
  {
    RunRecording rec(o);
    RgbdCameraTap tap(cam, [&](const hal::RgbdFrame& f) { rec.kinect_frame(f, T_base_kinect); });
    ASSERT_EQ(tap.activate(), hal::Result::kOk);
    hal::RgbdFrame f;
    for (int i = 0; i < 3; ++i) {
      cam.next(100000000 + i * 33000000);
      ASSERT_EQ(tap.grab(f), hal::FrameResult::kNewFrame);
      EXPECT_EQ(tap.grab(f), hal::FrameResult::kNoNewFrame);
    }
    hal::RgbFrame w;
    w.stamp_ns = 200000000;
    w.frame_id = "webcam";
    w.intrinsics = cam.intrinsics();
    w.rgb.resize(kW, kH);
    rec.webcam_frame(w, Eigen::Isometry3d(Eigen::Translation3d(0, 0.05, -0.1)));
    EXPECT_EQ(rec.kinect_counts().grabbed, 3u);
    EXPECT_EQ(rec.kinect_counts().recorded, 3u);
    EXPECT_EQ(rec.webcam_counts().recorded, 1u);
    rec.close();
  }
  const Read r = read_back(path);
  EXPECT_EQ(r.schema_of.at("/kinect/rgb"), "foxglove.CompressedImage");
  EXPECT_EQ(r.schema_of.at("/kinect/depth"), "foxglove.RawImage");
  EXPECT_EQ(r.schema_of.at("/kinect/calibration"), "foxglove.CameraCalibration");
  EXPECT_EQ(r.schema_of.at("/tf_cameras"), "foxglove.FrameTransforms");
  ASSERT_EQ(r.by_topic.at("/kinect/rgb").size(), 3u);
  ASSERT_EQ(r.by_topic.at("/kinect/depth").size(), 3u);
  ASSERT_EQ(r.by_topic.at("/webcam/image").size(), 1u);
  EXPECT_EQ(r.times.at("/kinect/rgb"),
            (std::vector<std::uint64_t>{100000000, 133000000, 166000000}));  // capture stamps
  for (const json& m : r.by_topic.at("/kinect/rgb")) {
    EXPECT_EQ(m["frame_id"], "kinect");
    EXPECT_EQ(m["format"], "jpeg");
    const std::vector<std::uint8_t> jpeg = unbase64(m["data"].get<std::string>());
    const cv::Mat img = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, kW);
    EXPECT_EQ(img.rows, kH);
    // the colours survive (JPEG-close): the image is RGB, OpenCV reads BGR
    const cv::Vec3b px = img.at<cv::Vec3b>(40, 60);
    EXPECT_NEAR(px[2], 4 * 60, 12);
    EXPECT_NEAR(px[1], 5 * 40, 12);
    EXPECT_NEAR(px[0], 128, 12);
  }
  for (const json& m : r.by_topic.at("/kinect/depth")) {
    EXPECT_EQ(m["width"], kW);
    EXPECT_EQ(m["height"], kH);
    EXPECT_EQ(m["encoding"], "16UC1");
    EXPECT_EQ(m["step"], 2 * kW);
    const std::vector<std::uint8_t> px = unbase64(m["data"].get<std::string>());
    ASSERT_EQ(px.size(), static_cast<std::size_t>(kW * kH * 2));
    auto mm = [&](int u, int v) {
      const std::size_t i = (static_cast<std::size_t>(v) * kW + u) * 2;
      return px[i] | (px[i + 1] << 8);
    };
    EXPECT_EQ(mm(0, 0), 0);  // the hole
    EXPECT_EQ(mm(1, 0), 0);  // the NaN
    EXPECT_EQ(mm(10, 5), 510);
    EXPECT_EQ(mm(63, 47), 563);
  }
  const json& cal = r.by_topic.at("/kinect/calibration")[0];
  EXPECT_EQ(cal["width"], kW);
  EXPECT_EQ(cal["distortion_model"], "plumb_bob");
  ASSERT_EQ(cal["K"].size(), 9u);
  EXPECT_DOUBLE_EQ(cal["K"][0].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(cal["K"][2].get<double>(), 31.5);
  EXPECT_DOUBLE_EQ(cal["K"][4].get<double>(), 51.0);
  ASSERT_EQ(cal["P"].size(), 12u);
  EXPECT_DOUBLE_EQ(cal["D"][0].get<double>(), 0.1);
  // the Kinect in base, the webcam on the tool
  std::map<std::string, json> frames;
  for (const json& m : r.by_topic.at("/tf_cameras"))
    for (const json& t : m["transforms"]) frames[t["child_frame_id"]] = t;
  EXPECT_EQ(frames.at("kinect")["parent_frame_id"], "base");
  EXPECT_DOUBLE_EQ(frames.at("kinect")["translation"]["z"].get<double>(), 1.1);
  EXPECT_EQ(frames.at("webcam")["parent_frame_id"], "tool");
  EXPECT_DOUBLE_EQ(frames.at("webcam")["translation"]["z"].get<double>(), -0.1);
}

TEST(CameraRecord, TheRateLimitKeepsAtMostThatManyFramesPerSecondOfCaptureTime) {
  const std::string path = trackpick::test::scratch_path("rate.mcap").string();
  RunRecordingOptions o;
  o.mcap_path = path;
  o.images.rate_hz = 5;
  FakeKinect cam;
  ASSERT_EQ(cam.configure(), hal::Result::kOk);
  ASSERT_EQ(cam.activate(), hal::Result::kOk);
  std::uint64_t recorded = 0;
  {
    RunRecording rec(o);
    hal::RgbdFrame f;
    for (int i = 0; i < 60; ++i) {  // 2 s at 30 Hz (stamps in whole ms, as a camera's)
      cam.next(std::llround(i * 1e9 / 30.0 / 1e6) * 1000000);
      ASSERT_EQ(cam.grab(f), hal::FrameResult::kNewFrame);
      rec.kinect_frame(f, Eigen::Isometry3d::Identity());
    }
    EXPECT_EQ(rec.kinect_counts().grabbed, 60u);
    EXPECT_EQ(rec.kinect_counts().recorded, 10u);  // every 6th of the 30 Hz frames
    // a frame the limit left out that the cell then recognizes is recorded after all
    cam.next(1980000000);
    ASSERT_EQ(cam.grab(f), hal::FrameResult::kNewFrame);
    rec.kinect_frame(f, Eigen::Isometry3d::Identity());
    EXPECT_EQ(rec.kinect_counts().recorded, 10u);
    rec.detections(1980000000, "kinect", 1, 1, 5.0, {});
    recorded = rec.kinect_counts().recorded;
    rec.close();
  }
  EXPECT_EQ(recorded, 11u);
  const Read r = read_back(path);
  const auto& t = r.times.at("/kinect/rgb");
  ASSERT_EQ(t.size(), recorded);
  EXPECT_EQ(t.back(), 1980000000u);
  for (std::size_t i = 1; i + 1 < t.size(); ++i) EXPECT_GE(t[i] - t[i - 1], 199500000u);
  // off: frames are counted, none recorded
  RunRecordingOptions off;
  off.images.enabled = false;
  RunRecording none(off);
  hal::RgbdFrame f;
  cam.next(5000000000);
  ASSERT_EQ(cam.grab(f), hal::FrameResult::kNewFrame);
  none.kinect_frame(f, Eigen::Isometry3d::Identity());
  EXPECT_EQ(none.kinect_counts().grabbed, 1u);
  EXPECT_EQ(none.kinect_counts().recorded, 0u);
}

TEST(CameraRecord, DetectionsVerdictsAndPartStatesAreWellFormed) {
  const std::string path = trackpick::test::scratch_path("det.mcap").string();
  RunRecordingOptions o;
  o.mcap_path = path;
  {
    RunRecording rec(o);
    DetectionRecord d;
    d.type = "hexbar";
    d.model_index = 1;
    d.T_base_part.translation() << 0.5, 0.1, 0.02;
    d.confidence = 0.93;
    d.chosen = true;
    d.has_box = true;
    d.u0 = 10, d.v0 = 20, d.u1 = 30, d.v1 = 44;
    DetectionRecord u;
    u.type = "unknown";
    rec.detections(1500000000, "kinect", 3, 1, 7.5, {d, u});
    rec.grasp_verdict(2000000000, "hexbar", 0, "skewed_cw", "place",
                      std::numeric_limits<double>::quiet_NaN(), 1.2);
    PartStateRecord s;
    s.part = 3;
    s.state = "recognized";
    s.state_code = 1;
    s.t_s = 1.6;
    s.queue = {{3, "recognized", "hexbar"}, {4, "arrived", ""}};
    rec.part_state(1600000000, s);
    rec.close();
  }
  const Read r = read_back(path);
  const json& det = r.by_topic.at("/kinect/detections").at(0);
  EXPECT_EQ(r.schema_of.at("/kinect/detections"), "trackpick.Detections");
  EXPECT_EQ(det["part"], 3);
  ASSERT_EQ(det["detections"].size(), 2u);
  EXPECT_EQ(det["detections"][0]["type"], "hexbar");
  EXPECT_TRUE(det["detections"][0]["chosen"].get<bool>());
  EXPECT_DOUBLE_EQ(det["detections"][0]["box"]["v1"].get<double>(), 44.0);
  EXPECT_DOUBLE_EQ(det["detections"][0]["pose_base"]["position"]["x"].get<double>(), 0.5);
  const json& ann = r.by_topic.at("/kinect/annotations").at(0);
  EXPECT_EQ(r.schema_of.at("/kinect/annotations"), "foxglove.ImageAnnotations");
  ASSERT_EQ(ann["points"].size(), 1u);  // the one with a box
  EXPECT_EQ(ann["points"][0]["type"], 2);
  EXPECT_EQ(ann["points"][0]["points"].size(), 4u);
  const json& scene = r.by_topic.at("/detections/scene").at(0);
  EXPECT_EQ(scene["entities"].size(), 1u);  // an unknown cluster has no pose to draw
  EXPECT_EQ(scene["deletions"][0]["type"], 1);
  const json& v = r.by_topic.at("/grasp/verdict").at(0);
  EXPECT_EQ(v["verdict"], "skewed_cw");
  EXPECT_TRUE(v["skew_estimate_deg"].is_null());
  const json& ps = r.by_topic.at("/parts/state").at(0);
  EXPECT_EQ(r.schema_of.at("/parts/state"), "trackpick.PartState");
  EXPECT_EQ(ps["state"], "recognized");
  EXPECT_EQ(ps["in_flight"], 2);
  EXPECT_EQ(ps["queue"][1]["part"], 4);
}

TEST(CameraRecord, TheTrackingsLocalizationsAreRecordedWithACirclePerBlobAndNoHeldFrame) {
  const std::string path = trackpick::test::scratch_path("loc.mcap").string();
  RunRecordingOptions o;
  o.mcap_path = path;
  {
    RunRecording rec(o);
    LocalizationRecord part;
    part.p_base << 0.42, 0.31, 0.05;
    part.height_m = 0.04;
    part.area_m2 = 0.003;
    part.u = 320, part.v = 250;
    part.radius_px = 14;
    part.valid_px = 600;
    LocalizationRecord hand = part;
    hand.target = false;
    hand.u = 100;
    rec.localizations(2500000000, "kinect", {part, hand});
    rec.localizations(2533000000, "kinect", {});  // a frame with nothing located
    rec.close();
  }
  const Read r = read_back(path);
  EXPECT_EQ(r.schema_of.at("/kinect/localizations"), "trackpick.Localizations");
  const std::vector<json>& locs = r.by_topic.at("/kinect/localizations");
  ASSERT_EQ(locs.size(), 2u);
  ASSERT_EQ(locs[0]["blobs"].size(), 2u);
  EXPECT_DOUBLE_EQ(locs[0]["blobs"][0]["position_base"]["x"].get<double>(), 0.42);
  EXPECT_DOUBLE_EQ(locs[0]["blobs"][0]["height_m"].get<double>(), 0.04);
  EXPECT_TRUE(locs[0]["blobs"][0]["target"].get<bool>());
  EXPECT_FALSE(locs[0]["blobs"][1]["target"].get<bool>());
  EXPECT_EQ(locs[0]["timestamp"]["sec"], 2);
  EXPECT_TRUE(locs[1]["blobs"].empty());
  const json& ann = r.by_topic.at("/kinect/annotations").at(0);
  ASSERT_EQ(ann["circles"].size(), 2u);
  EXPECT_DOUBLE_EQ(ann["circles"][0]["diameter"].get<double>(), 28.0);
  EXPECT_DOUBLE_EQ(ann["circles"][1]["position"]["x"].get<double>(), 100.0);
  // no image was grabbed: a localization brings none into the recording
  EXPECT_EQ(r.by_topic.count("/kinect/rgb"), 0u);
}

TEST(CameraRecord, AnInterceptionPeriodCarriesTheEstimateTheTargetAndThePredictedRendezvous) {
  const std::string path = trackpick::test::scratch_path("intercept.mcap").string();
  RunRecordingOptions o;
  o.mcap_path = path;
  {
    RunRecording rec(o);
    InterceptionRecord a;
    a.part = 3;
    a.phase = "approach";
    a.estimate_valid = true;
    a.p_estimate << 0.10, 0.42, 0.31;
    a.v_estimate << 0.10, 0, 0;
    a.p_target << 0.16, 0.42, 0.40;
    a.v_target << 0.10, 0, 0;
    a.time_to_go_s = 1.5;
    rec.interception(4000000000, a);
    InterceptionRecord lost = a;  // the filter lost the part: no estimate to draw
    lost.estimate_valid = false;
    lost.phase = "retreat";
    lost.time_to_go_s = -1;  // none: the rendezvous is the target itself
    rec.interception(4020000000, lost);
    rec.close();
  }
  const Read r = read_back(path);
  EXPECT_EQ(r.schema_of.at("/tracking/interception"), "trackpick.Interception");
  EXPECT_EQ(r.schema_of.at("/tracking/scene"), "foxglove.SceneUpdate");
  const std::vector<json>& ps = r.by_topic.at("/tracking/interception");
  ASSERT_EQ(ps.size(), 2u);
  EXPECT_EQ(ps[0]["part"], 3);
  EXPECT_EQ(ps[0]["phase"], "approach");
  EXPECT_TRUE(ps[0]["estimate_valid"].get<bool>());
  EXPECT_DOUBLE_EQ(ps[0]["estimate"]["position_base"]["x"].get<double>(), 0.10);
  EXPECT_DOUBLE_EQ(ps[0]["target"]["position_base"]["z"].get<double>(), 0.40);
  // the rendezvous: the target carried on by its velocity for the time to go
  EXPECT_NEAR(ps[0]["rendezvous_base"]["x"].get<double>(), 0.16 + 0.10 * 1.5, 1e-12);
  EXPECT_NEAR(ps[1]["rendezvous_base"]["x"].get<double>(), 0.16, 1e-12);
  EXPECT_FALSE(ps[1]["estimate_valid"].get<bool>());
  EXPECT_EQ(r.times.at("/tracking/interception")[1], 4020000000u);
  const std::vector<json>& scene = r.by_topic.at("/tracking/scene");
  ASSERT_EQ(scene.size(), 2u);
  const json& e0 = scene[0]["entities"].at(0);
  EXPECT_EQ(e0["spheres"].size(), 3u);                         // target, rendezvous, estimate
  EXPECT_GT(e0["lifetime"]["nsec"].get<std::uint64_t>(), 0u);  // the marks go with the interception
  EXPECT_NE(e0["texts"][0]["text"].get<std::string>().find("part 3: approach"), std::string::npos);
  EXPECT_EQ(scene[1]["entities"].at(0)["spheres"].size(), 2u);  // no estimate drawn
}
