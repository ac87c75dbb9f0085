#include "trackpick/sim/realtime_bench.hpp"

#include <sys/resource.h>

#include <algorithm>

#include <fmt/format.h>

#include "trackpick/common/clock.hpp"
#include "trackpick/sim/hold.hpp"

namespace trackpick::sim {

RealtimeBenchResult run_realtime_bench(World& world, double seconds) {
  HoldController hold(world);
  world.set_camera_streaming(CameraId::kKinect, true);
  world.set_camera_streaming(CameraId::kWebcam, true);
  if (world.belt_speed_command() <= 0.0) world.set_belt_speed(0.1);
  const auto steps = static_cast<std::int64_t>(seconds / world.timestep_s() + 0.5);
  std::vector<double> physics, frames;
  physics.reserve(static_cast<std::size_t>(steps));
  hal::RgbdFrame kf;
  hal::RgbFrame wf;
  std::uint64_t kseq = 0, wseq = 0;
  int kn = 0, wn = 0;
  const double t0 = world.time_s();
  auto cpu_now = [] {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  };
  world.set_render_profiling(true);
  double copy_ms = 0.0;
  const double cpu0 = cpu_now();
  Stopwatch total;
  for (std::int64_t i = 0; i < steps; ++i) {
    Stopwatch sw;
    hold.apply();
    world.step();
    const double us = sw.micros();
    // a consumer takes every new frame, as the perception threads will
    const Stopwatch copy;
    bool rendered = false;
    if (world.latest_rgbd(kf, kseq)) {
      kseq = kf.sequence;
      ++kn;
      rendered = true;
    }
    if (world.latest_rgb(CameraId::kWebcam, wf, wseq)) {
      wseq = wf.sequence;
      ++wn;
      rendered = true;
    }
    if (rendered) copy_ms += copy.micros() * 1e-3;
    (rendered ? frames : physics).push_back(us);
  }
  RealtimeBenchResult r;
  r.wall_seconds = total.seconds();
  r.cpu_seconds = cpu_now() - cpu0;
  r.sim_seconds = world.time_s() - t0;
  r.realtime_factor = r.sim_seconds / r.wall_seconds;
  r.kinect_frames = kn;
  r.webcam_frames = wn;
  r.physics_step_us = summarize(physics);
  r.frame_step_us = summarize(frames);
  r.gl_backend = world.gl_backend();
  r.kinect = world.render_profile(CameraId::kKinect);
  r.webcam = world.render_profile(CameraId::kWebcam);
  r.copy_out_ms = copy_ms;
  world.set_render_profiling(false);
  return r;
}

namespace {
std::string phases(const char* name, const RenderProfile& p) {
  const double n = std::max(1, p.frames);
  auto ph = [n](const RenderPhase& x) {
    return fmt::format("{:.2f} / {:.2f}", x.wall_ms / n, x.cpu_ms / n);
  };
  return fmt::format(
      "{} per frame, wall / CPU [ms]: scene {}, raster {}, read-back {}, flip+convert {}, depth "
      "model {} ({} frames)\n",
      name, ph(p.scene), ph(p.raster), ph(p.readback), ph(p.convert), ph(p.model), p.frames);
}
}  // namespace

std::string format(const RealtimeBenchResult& r) {
  const int frames = r.kinect_frames + r.webcam_frames;
  return fmt::format(
             "sim {:.2f} s in {:.2f} s wall: real-time factor {:.2f}x; process CPU time {:.2f} s: "
             "sim/CPU {:.2f}x\n(kinect {} frames, webcam {} frames, GL {})\n"
             "physics-only step [us]: mean {:.1f} p50 {:.1f} p99 {:.1f} max {:.1f}\n"
             "step with camera frame(s) [ms]: mean {:.2f} p50 {:.2f} p99 {:.2f} max {:.2f}\n",
             r.sim_seconds, r.wall_seconds, r.realtime_factor, r.cpu_seconds,
             r.sim_seconds / r.cpu_seconds, r.kinect_frames, r.webcam_frames, r.gl_backend,
             r.physics_step_us.mean, r.physics_step_us.p50, r.physics_step_us.p99,
             r.physics_step_us.max, r.frame_step_us.mean / 1e3, r.frame_step_us.p50 / 1e3,
             r.frame_step_us.p99 / 1e3, r.frame_step_us.max / 1e3) +
         phases("kinect (RGB-D)", r.kinect) + phases("webcam (RGB)", r.webcam) +
         fmt::format("consumer copy per frame [ms]: {:.2f}\n",
                     frames > 0 ? r.copy_out_ms / frames : 0.0);
}

}  // namespace trackpick::sim
