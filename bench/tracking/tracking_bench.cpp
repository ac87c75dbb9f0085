// Per-frame processing time of the tracking layer at 640×480 (Google Benchmark); each case also
// reports p50 / p99 / max of its per-iteration times as counters [us].
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include <vector>

#include "synthetic_scene.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/stats.hpp"
#include "trackpick/tracking/belt_edge.hpp"
#include "trackpick/tracking/interception.hpp"
#include "trackpick/tracking/localization.hpp"
#include "trackpick/tracking/part_queue.hpp"
#include "trackpick/tracking/segmentation.hpp"
#include "trackpick/tracking/webcam_tracker.hpp"

namespace tt = trackpick::tracking;

namespace {

void report(benchmark::State& st, const std::vector<double>& us) {
  const auto s = trackpick::summarize(us);
  st.counters["p50_us"] = s.p50;
  st.counters["p99_us"] = s.p99;
  st.counters["max_us"] = s.max;
}

// a few pre-rendered frames of two parts moving and the gripper
struct Frames {
  trackpick::test::SynthScene sc = trackpick::test::default_scene();
  std::vector<cv::Mat> bgr, depth;
  Frames() {
    cv::Mat b, d;
    for (int i = 0; i < 10; ++i) {
      trackpick::test::render(sc, 100 + i, b, d);
      bgr.push_back(b.clone());
      depth.push_back(d.clone());
    }
    for (int k = 0; k < 8; ++k) {
      sc.boxes.clear();
      for (int j = 0; j < 2; ++j) {
        trackpick::test::SynthBox p;
        p.half = {0.04, 0.025, 0.02};
        p.T_base_box = Eigen::Translation3d(sc.belt.point_at(0.2 + 0.3 * j + 0.01 * k, 0.03) +
                                            Eigen::Vector3d(0, 0, 0.02)) *
                       Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
        sc.boxes.push_back(p);
      }
      trackpick::test::SynthBox g;
      g.half = {0.05, 0.05, 0.06};
      g.T_base_box.translation() = sc.belt.point_at(0.7, 0.17) + Eigen::Vector3d(0, 0, 0.3);
      sc.boxes.push_back(g);
      trackpick::test::render(sc, 200 + k, b, d);
      bgr.push_back(b.clone());
      depth.push_back(d.clone());
    }
  }
};
const Frames& frames() {
  static const Frames f;
  return f;
}

void BM_EyeToHandFrame(benchmark::State& st) {
  const Frames& f = frames();
  tt::BackgroundSegmenter seg{tt::SegmenterParams{}};
  for (int i = 0; i < 10; ++i) (void)seg.feed(f.bgr[i], f.depth[i]);
  tt::Localizer loc{tt::LocalizerParams{}, f.sc.K, f.sc.belt};
  tt::QueueParams qp;
  tt::PartQueue q(qp, f.sc.belt, tt::KalmanParams{});
  std::vector<tt::Detection> dets;
  std::vector<double> us;
  std::size_t k = 10;
  double t = 0;
  for (auto _ : st) {
    trackpick::Stopwatch sw;
    (void)seg.feed(f.bgr[k], f.depth[k]);
    loc.localize_all(seg, f.depth[k], f.sc.T_base_camera, t, dets);
    (void)q.update(t, dets);
    q.advance(t);
    us.push_back(sw.micros());
    benchmark::DoNotOptimize(dets.data());
    k = k + 1 < f.bgr.size() ? k + 1 : 10;
    t += 1.0 / 30;
  }
  report(st, us);
}
BENCHMARK(BM_EyeToHandFrame)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_WebcamFrame(benchmark::State& st) {
  const Frames& f = frames();
  tt::WebcamParams wp;
  wp.roi = cv::Rect(80, 40, 480, 400);
  tt::WebcamSegmenter seg(wp);
  tt::BeltEdgeDetector edge{tt::BeltEdgeParams{}};
  std::vector<double> us;
  std::size_t k = 10;
  for (auto _ : st) {
    trackpick::Stopwatch sw;
    tt::WebcamBlob blob;
    tt::BeltEdge e;
    (void)seg.segment(f.bgr[k], blob);
    (void)edge.detect(f.bgr[k], e);
    us.push_back(sw.micros());
    benchmark::DoNotOptimize(blob);
    k = k + 1 < f.bgr.size() ? k + 1 : 10;
  }
  report(st, us);
}
BENCHMARK(BM_WebcamFrame)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_RendezvousUpdate(benchmark::State& st) {
  tt::BeltFrame b = frames().sc.belt;
  tt::RendezvousPlanner pl(tt::RendezvousParams{}, b);
  trackpick::Pose G = trackpick::Pose::Identity();
  G.translation() = Eigen::Vector3d(0, 0, 0.02);
  pl.start(G, 0);
  tt::PartEstimate e;
  e.p = b.point_at(0.3);
  e.v = 0.2 * b.direction;
  e.valid = true;
  tt::ToolState tool;
  tool.T_base_tool.translation() = b.point_at(0.4, -0.1) + Eigen::Vector3d(0, 0, 0.3);
  tt::MotionTarget tg;
  std::vector<double> us;
  us.reserve(1 << 22);
  for (auto _ : st) {
    trackpick::Stopwatch sw;
    benchmark::DoNotOptimize(pl.update(e, tool, 0.0, tg));
    us.push_back(sw.micros());
  }
  report(st, us);
}
BENCHMARK(BM_RendezvousUpdate)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
