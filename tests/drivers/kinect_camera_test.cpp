// Kinect v1 through libfreenect, tested without hardware through libfreenect's own replay
// library (fakenect, Debian libfreenect-bin): each test writes a recording in fakenect's dump
// format and the driver plays it back through the real library. The replay library keeps its
// state per process, so each test runs in its own process (as ctest runs them); main() makes
// the process load the replay library in place of the device library.
#include "trackpick/drivers/kinect_camera.hpp"

#include <dlfcn.h>
#include <libfreenect.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "trackpick/drivers/fakenect_recording.hpp"
#include "trackpick/drivers/kinect_depth.hpp"

namespace trackpick::drivers {
namespace {

using hal::FrameResult;
using hal::Result;
using hal::State;

// ---------------------------------------------------------------- depth conversion (pure)

TEST(KinectDepth, RawAndMetresRoundTripWithinOneStep) {
  for (double z = 0.5; z <= 4.0; z += 0.01) {
    const std::uint16_t raw = kinect::metres_to_raw(static_cast<float>(z));
    ASSERT_LT(raw, kinect::kNoDepth) << z;
    EXPECT_NEAR(kinect::raw_to_metres(raw), z, 0.5 * kinect::raw_step_m(z) * 1.05) << z;
  }
  EXPECT_EQ(kinect::raw_to_metres(kinect::kNoDepth), 0.f);
  EXPECT_EQ(kinect::metres_to_raw(0.f), kinect::kNoDepth);
  EXPECT_EQ(kinect::metres_to_raw(100.f), kinect::kNoDepth);
  EXPECT_EQ(kinect::metres_to_raw(std::nanf("")), kinect::kNoDepth);
  // farther is a larger raw value (disparity falls with depth)
  EXPECT_LT(kinect::metres_to_raw(1.0f), kinect::metres_to_raw(2.0f));
}

TEST(KinectDepth, ConvertRejectsWrongSizesAndValuesAbove11Bits) {
  std::vector<std::uint16_t> raw(640 * 480, kinect::metres_to_raw(1.5f));
  std::vector<float> out(640 * 480, -1.f);
  ASSERT_EQ(kinect::convert_depth(raw, out), kinect::DepthResult::kOk);
  EXPECT_NEAR(out[1234], 1.5, kinect::raw_step_m(1.5));
  EXPECT_EQ(kinect::convert_depth(std::span(raw.data(), 100), out),
            kinect::DepthResult::kWrongSize);
  raw[777] = 4095;
  EXPECT_EQ(kinect::convert_depth(raw, out), kinect::DepthResult::kValueAbove11Bits);
}

// ---------------------------------------------------------------- driver on fakenect replay

// A test frame: RGB encodes (frame, u, v); depth a plane tilted along u, shifted per frame.
hal::RgbdFrame test_frame(int k) {
  hal::RgbdFrame f;
  f.rgb.resize(640, 480);
  f.depth.resize(640, 480);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const auto i = static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u);
      f.rgb.data[3 * i] = static_cast<std::uint8_t>(u);
      f.rgb.data[3 * i + 1] = static_cast<std::uint8_t>(v);
      f.rgb.data[3 * i + 2] = static_cast<std::uint8_t>(k);
      f.depth.data[i] = (u < 20) ? 0.f : static_cast<float>(1.0 + 0.1 * k + 0.001 * u);
    }
  return f;
}

class KinectReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    static int tests_in_this_process = 0;
    if (++tests_in_this_process > 1)
      GTEST_SKIP() << "libfreenect's replay keeps its state per process: run one test per "
                      "process (ctest does)";
    Dl_info info{};
    ASSERT_NE(dladdr(reinterpret_cast<void*>(&freenect_init), &info), 0);
    ASSERT_NE(std::string(info.dli_fname).find("fakenect"), std::string::npos)
        << "the replay library is not loaded: " << info.dli_fname;
    dir_ =
        std::filesystem::temp_directory_path() / ("trackpick-kinect-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override {
    camera_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  void use_recording() {
    setenv("FAKENECT_PATH", dir_.c_str(), 1);
    KinectCameraConfig c;
    c.frame_timeout_s = 0.5;
    camera_ = std::make_unique<KinectCamera>("kinect", c);
  }
  // Grab until a frame, a fault, or the bound (10 s).
  FrameResult grab_next(hal::RgbdFrame& out) {
    for (int i = 0; i < 5000; ++i) {
      const FrameResult r = camera_->grab(out);
      if (r != FrameResult::kNoNewFrame) return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return FrameResult::kNoNewFrame;
  }
  std::filesystem::path dir_;
  std::unique_ptr<KinectCamera> camera_;
};

TEST_F(KinectReplay, PlaysBackRegisteredFramesWithDeviceTicksThenReportsTheEnd) {
  constexpr int kFrames = 4;
  {
    FakenectRecorder rec(dir_.string());
    for (int k = 0; k < kFrames; ++k)
      rec.add(test_frame(k), 100.0 + k / 30.0, 5000u + 2000u * static_cast<unsigned>(k));
  }
  use_recording();
  ASSERT_EQ(camera_->configure(), Result::kOk) << camera_->fault_message();
  ASSERT_EQ(camera_->activate(), Result::kOk) << camera_->fault_message();
  hal::RgbdFrame f;
  std::uint64_t last_seq = 0;
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_EQ(grab_next(f), FrameResult::kNewFrame) << "frame " << k << camera_->fault_message();
    // the newest pair: both images of one recorded frame (the blue channel carries its number)
    const int shown = f.rgb.data[2];
    EXPECT_GE(shown, k);
    EXPECT_EQ(camera_->device_ticks().rgb, 5000u + 2000u * static_cast<unsigned>(shown));
    EXPECT_EQ(camera_->device_ticks().depth, camera_->device_ticks().rgb);
    const hal::RgbdFrame want = test_frame(shown);
    EXPECT_EQ(f.rgb.data, want.rgb.data);
    ASSERT_EQ(f.depth.data.size(), want.depth.data.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < f.depth.data.size(); ++i) {
      if (want.depth.data[i] == 0.f) {
        ASSERT_EQ(f.depth.data[i], 0.f) << i;
        continue;
      }
      const double err =
          std::abs(f.depth.data[i] - want.depth.data[i]) / kinect::raw_step_m(want.depth.data[i]);
      worst = std::max(worst, err);
    }
    EXPECT_LE(worst, 0.51);  // within half a raw step: the recording's only loss
    EXPECT_GT(f.sequence, last_seq);
    last_seq = f.sequence;
    EXPECT_EQ(f.frame_id, "kinect");
    EXPECT_EQ(f.intrinsics.width, 640);
    k = shown;
  }
  // the recording is over: the stream is gone, named, and nothing blocks
  EXPECT_EQ(grab_next(f), FrameResult::kFault);
  EXPECT_EQ(camera_->state(), State::kFault);
  EXPECT_NE(camera_->fault_message().find("device lost"), std::string::npos)
      << camera_->fault_message();
}

TEST_F(KinectReplay, AGapInTheStreamIsATimeout) {
  {
    FakenectRecorder rec(dir_.string());
    rec.add(test_frame(0), 10.0, 1);
    rec.add(test_frame(1), 12.0, 2);  // two seconds of silence before the next frame
  }
  use_recording();
  ASSERT_EQ(camera_->configure(), Result::kOk) << camera_->fault_message();
  ASSERT_EQ(camera_->activate(), Result::kOk);
  hal::RgbdFrame f;
  ASSERT_EQ(grab_next(f), FrameResult::kNewFrame) << camera_->fault_message();
  EXPECT_EQ(grab_next(f), FrameResult::kFault);
  EXPECT_NE(camera_->fault_message().find("time-out"), std::string::npos)
      << camera_->fault_message();
}

TEST_F(KinectReplay, ADepthFrameThatIsNot11BitIsMalformed) {
  {
    FakenectRecorder rec(dir_.string());
    std::vector<std::uint16_t> raw(640 * 480, 600);
    raw[1000] = 0xFFFF;
    rec.add_raw(test_frame(0).rgb, raw, 1.0, 7);
  }
  use_recording();
  ASSERT_EQ(camera_->configure(), Result::kOk) << camera_->fault_message();
  ASSERT_EQ(camera_->activate(), Result::kOk);
  hal::RgbdFrame f;
  EXPECT_EQ(grab_next(f), FrameResult::kFault);
  EXPECT_NE(camera_->fault_message().find("malformed depth frame (values above 11 bits)"),
            std::string::npos)
      << camera_->fault_message();
}

TEST_F(KinectReplay, AMissingRecordingFailsConfigureNamed) {
  std::filesystem::create_directories(dir_);  // exists, but holds no INDEX.txt
  use_recording();
  EXPECT_EQ(camera_->configure(), Result::kFault);
  EXPECT_NE(camera_->fault_message().find("recording not found"), std::string::npos)
      << camera_->fault_message();
}

}  // namespace
}  // namespace trackpick::drivers

// Load the replay library in place of the device library: re-run this program once with the
// replay directory first on the library path (the dynamic loader reads it at start only).
int main(int argc, char** argv) {
  const char* replay_dir = TRACKPICK_FAKENECT_LIBDIR;
  const char* path = std::getenv("LD_LIBRARY_PATH");
  if (std::getenv("TRACKPICK_FAKENECT_REEXEC") == nullptr) {
    const std::string p = std::string(replay_dir) + (path ? std::string(":") + path : "");
    setenv("LD_LIBRARY_PATH", p.c_str(), 1);
    setenv("TRACKPICK_FAKENECT_REEXEC", "1", 1);
    execv("/proc/self/exe", argv);
    return 127;
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
