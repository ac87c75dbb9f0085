// Wrist webcam through OpenCV's VideoCapture, on recorded image sequences (the same code path as
// a V4L2 device): frames in order and in RGB, end of stream, a slow source (time-out), a frame
// of the wrong size (malformed), a missing source.
#include "trackpick/drivers/webcam.hpp"

#include <unistd.h>

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <thread>

namespace trackpick::drivers {
namespace {

using hal::FrameResult;
using hal::Result;
using hal::State;

constexpr int kW = 160, kH = 120;

class WebcamReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("trackpick-webcam-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    camera_.reset();
    std::filesystem::remove_all(dir_);
  }
  // Frame k: blue channel (OpenCV's first) = k, green = u, red = v; lossless PNG.
  void write_frame(int k, int w = kW, int h = kH) {
    cv::Mat bgr(h, w, CV_8UC3);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        bgr.at<cv::Vec3b>(v, u) =
            cv::Vec3b(static_cast<std::uint8_t>(k), static_cast<std::uint8_t>(u),
                      static_cast<std::uint8_t>(v));
    char name[32];
    std::snprintf(name, sizeof name, "img_%04d.png", k);
    ASSERT_TRUE(cv::imwrite((dir_ / name).string(), bgr));
  }
  void open(double playback_hz = 200.0, double timeout_s = 1.0) {
    WebcamConfig c;
    c.source = (dir_ / "img_%04d.png").string();
    c.intrinsics = {200.0, 200.0, 79.5, 59.5, kW, kH};
    c.playback_hz = playback_hz;
    c.frame_timeout_s = timeout_s;
    camera_ = std::make_unique<Webcam>("webcam", c);
  }
  FrameResult grab_next(hal::RgbFrame& out) {
    for (int i = 0; i < 5000; ++i) {
      const FrameResult r = camera_->grab(out);
      if (r != FrameResult::kNoNewFrame) return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return FrameResult::kNoNewFrame;
  }
  std::filesystem::path dir_;
  std::unique_ptr<Webcam> camera_;
};

TEST_F(WebcamReplay, DeliversRecordedFramesInOrderAsRgbThenReportsTheEnd) {
  for (int k = 0; k < 6; ++k) write_frame(k);
  open(/*playback_hz=*/20.0);  // slow enough that the reader sees most frames
  ASSERT_EQ(camera_->configure(), Result::kOk) << camera_->fault_message();
  ASSERT_EQ(camera_->activate(), Result::kOk);
  hal::RgbFrame f;
  int last = -1;
  std::uint64_t last_seq = 0;
  for (;;) {
    const FrameResult r = grab_next(f);
    if (r != FrameResult::kNewFrame) {
      EXPECT_EQ(r, FrameResult::kFault);
      break;
    }
    ASSERT_EQ(f.rgb.width, kW);
    ASSERT_EQ(f.rgb.height, kH);
    const int k = f.rgb.data[2];  // RGB order: blue is the third byte
    EXPECT_GT(k, last);
    last = k;
    EXPECT_GT(f.sequence, last_seq);
    last_seq = f.sequence;
    const std::size_t px = (static_cast<std::size_t>(37) * kW + 101) * 3;  // (u, v) = (101, 37)
    EXPECT_EQ(f.rgb.data[px], 37);                                         // red = v
    EXPECT_EQ(f.rgb.data[px + 1], 101);                                    // green = u
    EXPECT_EQ(f.frame_id, "webcam");
    EXPECT_EQ(f.intrinsics.fx, 200.0);
  }
  EXPECT_EQ(last, 5);  // the newest frame is never lost
  EXPECT_NE(camera_->fault_message().find("stream ended"), std::string::npos)
      << camera_->fault_message();
}

TEST_F(WebcamReplay, ASlowSourceIsATimeout) {
  for (int k = 0; k < 3; ++k) write_frame(k);
  open(/*playback_hz=*/0.5, /*timeout_s=*/0.3);  // one frame every 2 s
  ASSERT_EQ(camera_->configure(), Result::kOk) << camera_->fault_message();
  ASSERT_EQ(camera_->activate(), Result::kOk);
  hal::RgbFrame f;
  ASSERT_EQ(grab_next(f), FrameResult::kNewFrame);
  EXPECT_EQ(grab_next(f), FrameResult::kFault);
  EXPECT_NE(camera_->fault_message().find("time-out"), std::string::npos)
      << camera_->fault_message();
  EXPECT_EQ(camera_->state(), State::kFault);
}

TEST_F(WebcamReplay, AFrameOfAnotherSizeIsMalformed) {
  write_frame(0);
  write_frame(1, kW / 2, kH);
  open();
  ASSERT_EQ(camera_->configure(), Result::kOk) << camera_->fault_message();
  ASSERT_EQ(camera_->activate(), Result::kOk);
  hal::RgbFrame f;
  FrameResult r = grab_next(f);
  if (r == FrameResult::kNewFrame) r = grab_next(f);  // the good first frame, if seen
  EXPECT_EQ(r, FrameResult::kFault);
  EXPECT_NE(camera_->fault_message().find("malformed frame"), std::string::npos)
      << camera_->fault_message();
}

// a named pipe that no process writes to (its writer died and left it): configure ends with the
// time-out named instead of waiting in OpenCV's blocking open
TEST_F(WebcamReplay, APipeNobodyWritesToFailsConfigureWithATimeOut) {
  const std::string pipe = (dir_ / "webcam.y4m").string();
  ASSERT_EQ(::mkfifo(pipe.c_str(), 0644), 0);
  WebcamConfig c;
  c.source = pipe;
  c.intrinsics = {200.0, 200.0, 79.5, 59.5, kW, kH};
  c.frame_timeout_s = 0.3;
  camera_ = std::make_unique<Webcam>("webcam", c);
  EXPECT_EQ(camera_->configure(), Result::kFault);
  EXPECT_NE(camera_->fault_message().find("time-out"), std::string::npos)
      << camera_->fault_message();
}

TEST_F(WebcamReplay, AMissingSourceFailsConfigureNamed) {
  open();
  EXPECT_EQ(camera_->configure(), Result::kFault);
  EXPECT_NE(camera_->fault_message().find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace trackpick::drivers
