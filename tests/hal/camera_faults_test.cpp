// The camera fault decorators (hal/camera_faults.hpp) on a fake 30 Hz camera and a fake clock:
// the fraction of frames dropped is the setting's within a binomial tolerance and the same for the
// same seed; delayed frames keep their capture stamp, sequence and content and arrive no earlier
// than the latency after it (and within one poll of it); the lifecycle follows the wrapped device.
#include "trackpick/hal/camera_faults.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "trackpick/common/error.hpp"

namespace trackpick::hal {
namespace {

constexpr TimeNs kMs = 1'000'000;
constexpr TimeNs kFramePeriod = 33'333'333;  // 30 Hz
constexpr TimeNs kPoll = 5 * kMs;            // the tracking cells poll every 5 ms

// one pending frame at a time, the newest; content = the sequence number
template <class Base, class Frame>
class FakeCamera final : public Base {
 public:
  FakeCamera() : Base("fake") {}
  Intrinsics intrinsics() const noexcept override { return {500, 500, 32, 24, 64, 48}; }
  double rate_hz() const noexcept override { return 30.0; }
  FrameResult grab(Frame& out) override {
    if (this->state() == State::kFault) return FrameResult::kFault;
    if (!this->active()) return FrameResult::kInvalidState;
    if (fail_next) {
      fail_next = false;
      (void)this->set_fault("fake camera fault");
      return FrameResult::kFault;
    }
    if (!pending_) return FrameResult::kNoNewFrame;
    pending_ = false;
    out.stamp_ns = stamp_;
    out.sequence = seq_;
    out.frame_id = "fake";
    out.rgb.resize(64, 48);
    out.rgb.data[0] = static_cast<std::uint8_t>(seq_ % 256);
    return FrameResult::kNewFrame;
  }
  void capture(TimeNs t) {
    stamp_ = t;
    ++seq_;
    pending_ = true;
  }
  bool fail_next = false;

 private:
  TimeNs stamp_ = 0;
  std::uint64_t seq_ = 0;
  bool pending_ = false;
};

using FakeRgbd = FakeCamera<RgbdCamera, RgbdFrame>;
using FakeRgb = FakeCamera<RgbCamera, RgbFrame>;

struct Delivered {
  std::uint64_t sequence = 0;
  TimeNs stamp = 0, at = 0;
  int pixel = 0;
};

// `frames` frames at 30 Hz, polled every 5 ms (and 0.5 s after the last one)
template <class Fake, class Faulty, class Frame>
std::vector<Delivered> run(const CameraFaults& f, int frames,
                           CameraFaultCounters* counters = nullptr) {
  Fake cam;
  EXPECT_EQ(cam.configure(), Result::kOk);
  EXPECT_EQ(cam.activate(), Result::kOk);
  TimeNs now = 0;
  Faulty faulty(cam, f, [&now] { return now; });
  EXPECT_TRUE(faulty.active());
  std::vector<Delivered> out;
  Frame frame;
  TimeNs next_capture = 0;
  int captured = 0;
  const TimeNs end = frames * kFramePeriod + 500 * kMs;
  for (now = 0; now <= end; now += kPoll) {
    if (captured < frames && now >= next_capture) {
      cam.capture(next_capture);
      next_capture += kFramePeriod;
      ++captured;
    }
    if (faulty.grab(frame) == FrameResult::kNewFrame)
      out.push_back(
          {frame.sequence, frame.stamp_ns, now, frame.rgb.data.empty() ? -1 : frame.rgb.data[0]});
  }
  if (counters) *counters = faulty.counters();
  return out;
}

template <class T>
class CameraFaultsTest : public ::testing::Test {};
struct RgbdKind {
  using Fake = FakeRgbd;
  using Faulty = FaultyRgbdCamera;
  using Frame = RgbdFrame;
};
struct RgbKind {
  using Fake = FakeRgb;
  using Faulty = FaultyRgbCamera;
  using Frame = RgbFrame;
};
using Kinds = ::testing::Types<RgbdKind, RgbKind>;
TYPED_TEST_SUITE(CameraFaultsTest, Kinds);

TYPED_TEST(CameraFaultsTest, DropsTheSetFractionOfFramesDeterministicallyPerSeed) {
  using K = TypeParam;
  constexpr int kFrames = 3000;
  for (const double p : {0.1, 0.3, 0.6}) {
    CameraFaults f;
    f.drop_fraction = p;
    f.seed = 7;
    CameraFaultCounters c;
    const auto a = run<typename K::Fake, typename K::Faulty, typename K::Frame>(f, kFrames, &c);
    EXPECT_EQ(c.received, static_cast<std::uint64_t>(kFrames));
    EXPECT_EQ(c.delivered + c.dropped + c.skipped, c.received);
    EXPECT_EQ(c.skipped, 0u);  // no latency, polled faster than the frame rate
    // binomial: sigma = sqrt(p (1 - p) / n) <= 0.0092; 4 sigma
    const double fraction = static_cast<double>(c.dropped) / kFrames;
    EXPECT_NEAR(fraction, p, 0.037) << "p " << p;
    EXPECT_EQ(a.size(), c.delivered);
    // the same seed drops the same frames; another seed others
    const auto b = run<typename K::Fake, typename K::Faulty, typename K::Frame>(f, kFrames);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].sequence, b[i].sequence);
    f.seed = 8;
    const auto d = run<typename K::Fake, typename K::Faulty, typename K::Frame>(f, kFrames);
    bool differs = d.size() != a.size();
    for (std::size_t i = 0; !differs && i < a.size(); ++i) differs = a[i].sequence != d[i].sequence;
    EXPECT_TRUE(differs);
  }
}

TYPED_TEST(CameraFaultsTest, DelayedFramesKeepTheirCaptureStampAndArriveAtLeastTheLatencyLater) {
  using K = TypeParam;
  for (const TimeNs latency : {40 * kMs, 100 * kMs, 250 * kMs}) {
    CameraFaults f;
    f.latency_ns = latency;
    CameraFaultCounters c;
    const auto got = run<typename K::Fake, typename K::Faulty, typename K::Frame>(f, 300, &c);
    ASSERT_EQ(got.size(), 300u) << "every frame delivered (none dropped, none overwritten)";
    EXPECT_EQ(c.skipped, 0u);
    for (std::size_t i = 0; i < got.size(); ++i) {
      const Delivered& d = got[i];
      EXPECT_EQ(d.sequence, i + 1);
      EXPECT_EQ(d.stamp, static_cast<TimeNs>(i) * kFramePeriod)
          << "the capture stamp, not the delivery time";
      EXPECT_EQ(d.pixel, static_cast<int>(d.sequence % 256)) << "the frame's own content";
      EXPECT_GE(d.at - d.stamp, latency);
      EXPECT_LT(d.at - d.stamp, latency + kPoll) << "due frames go out at the next poll";
    }
  }
}

TYPED_TEST(CameraFaultsTest, DropAndLatencyTogether) {
  using K = TypeParam;
  CameraFaults f;
  f.drop_fraction = 0.3;
  f.latency_ns = 100 * kMs;
  f.seed = 3;
  CameraFaultCounters c;
  const auto got = run<typename K::Fake, typename K::Faulty, typename K::Frame>(f, 1000, &c);
  EXPECT_NEAR(static_cast<double>(c.dropped) / 1000.0, 0.3, 0.06);
  EXPECT_EQ(got.size() + c.dropped, 1000u);
  for (const Delivered& d : got) {
    EXPECT_EQ(d.stamp, static_cast<TimeNs>(d.sequence - 1) * kFramePeriod);
    EXPECT_GE(d.at - d.stamp, 100 * kMs);
  }
}

TYPED_TEST(CameraFaultsTest, LifecycleFollowsTheWrappedCameraAndFaultsPassThrough) {
  using K = TypeParam;
  typename K::Fake cam;
  TimeNs now = 0;
  CameraFaults f;
  f.latency_ns = 50 * kMs;
  {
    typename K::Faulty unconfigured(cam, f, [&now] { return now; });
    EXPECT_EQ(unconfigured.state(), State::kUnconfigured);
  }
  ASSERT_EQ(cam.configure(), Result::kOk);
  typename K::Faulty faulty(cam, f, [&now] { return now; });
  EXPECT_EQ(faulty.state(), State::kInactive);
  typename K::Frame frame;
  EXPECT_EQ(faulty.grab(frame), FrameResult::kInvalidState);
  ASSERT_EQ(faulty.activate(), Result::kOk);
  EXPECT_TRUE(cam.active());
  cam.capture(0);
  EXPECT_EQ(faulty.grab(frame), FrameResult::kNoNewFrame);  // in flight
  now = 60 * kMs;
  EXPECT_EQ(faulty.grab(frame), FrameResult::kNewFrame);
  // frames in flight are lost with the stream
  cam.capture(now);
  EXPECT_EQ(faulty.grab(frame), FrameResult::kNoNewFrame);
  ASSERT_EQ(faulty.deactivate(), Result::kOk);
  EXPECT_FALSE(cam.active());
  ASSERT_EQ(faulty.activate(), Result::kOk);
  now += 200 * kMs;
  EXPECT_EQ(faulty.grab(frame), FrameResult::kNoNewFrame);
  // a fault of the wrapped camera is the decorator's; reset_fault clears both
  cam.fail_next = true;
  EXPECT_EQ(faulty.grab(frame), FrameResult::kFault);
  EXPECT_EQ(faulty.state(), State::kFault);
  EXPECT_EQ(faulty.fault_message(), "fake camera fault");
  ASSERT_EQ(faulty.reset_fault(), Result::kOk);
  EXPECT_EQ(cam.state(), State::kInactive);
  ASSERT_EQ(faulty.activate(), Result::kOk);
  EXPECT_TRUE(cam.active());
}

TEST(CameraFaults, OutOfRangeSettingsAreRefused) {
  FakeRgbd cam;
  TimeNs now = 0;
  CameraFaults f;
  f.drop_fraction = 1.0;
  EXPECT_THROW(FaultyRgbdCamera(cam, f, [&now] { return now; }), Error);
  f.drop_fraction = 0.0;
  f.latency_ns = -1;
  EXPECT_THROW(FaultyRgbdCamera(cam, f, [&now] { return now; }), Error);
  f.latency_ns = 0;
  EXPECT_THROW(FaultyRgbdCamera(cam, f, CameraClock{}), Error);
}

// a camera that stops delivering (issue #29): nothing in the window, frames in flight lost with
// it, frames again after it (with the latency still applied)
TEST(CameraFaults, AStoppedCameraDeliversNothingInItsWindowAndResumesAfterIt) {
  CameraFaults f;
  f.latency_ns = 100 * kMs;
  f.stop_from_ns = 1000 * kMs;
  f.stop_until_ns = 2000 * kMs;
  CameraFaultCounters c;
  const auto got = run<FakeRgb, FaultyRgbCamera, RgbFrame>(f, 90, &c);  // 3 s of frames
  ASSERT_FALSE(got.empty());
  int before = 0, after = 0;
  for (const Delivered& d : got) {
    EXPECT_FALSE(d.at >= f.stop_from_ns && d.at < f.stop_until_ns) << "delivered at " << d.at;
    EXPECT_FALSE(d.stamp >= f.stop_from_ns - f.latency_ns && d.stamp < f.stop_until_ns)
        << "a frame taken while stopped (or in flight at the stop) came out, stamp " << d.stamp;
    EXPECT_GE(d.at - d.stamp, f.latency_ns);
    (d.at < f.stop_from_ns ? before : after)++;
  }
  EXPECT_GT(before, 20);
  EXPECT_GT(after, 20) << "the camera delivers again after the window";
  EXPECT_GE(c.stopped, 30u);
  CameraFaults bad;
  bad.stop_from_ns = 5;
  bad.stop_until_ns = 5;
  FakeRgb cam;
  EXPECT_THROW(FaultyRgbCamera(cam, bad, [] { return TimeNs{0}; }), Error);
}

}  // namespace
}  // namespace trackpick::hal
