#pragma once
/// @file Real-time factor of the simulated cell: physics at its step rate with the Kinect
/// (RGB-D + sensor model) and webcam (RGB) streaming at their rates.
#include <string>

#include "trackpick/common/stats.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {

struct RealtimeBenchResult {
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  double realtime_factor = 0.0;  ///< simulated time / wall time
  double cpu_seconds = 0.0;      ///< process CPU time (all threads; independent of other load)
  int kinect_frames = 0;
  int webcam_frames = 0;
  Summary physics_step_us;       ///< steps without a camera frame
  Summary frame_step_us;         ///< steps that rendered at least one camera
  RenderProfile kinect, webcam;  ///< where the render time went (World::render_profile)
  double copy_out_ms = 0.0;      ///< consumer side: latest_rgbd/latest_rgb copies, summed
  std::string gl_backend;
};

/// Run `seconds` of simulated time with the belt running, parts spawning and the arm held
/// (render profiling on: the raster is waited for before each read-back).
RealtimeBenchResult run_realtime_bench(World& world, double seconds);
/// Human-readable lines.
std::string format(const RealtimeBenchResult& r);

}  // namespace trackpick::sim
