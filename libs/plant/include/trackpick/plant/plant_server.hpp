#pragma once
/// @file The plant server: the simulated cell (sim::World: arm, gripper, belt, feeder, cameras)
/// run in its own process and served over the protocols of the real devices, so that
/// `trackpick run` drives it through the real drivers (docs/drivers.md, "The plant server").
///
/// - Arm: the robot controller's side of the UDP streaming protocol (drivers/arm_stream.hpp) on
///   127.0.0.1:<devices.arm.port>. Position and velocity commands go through the sim drive's
///   servo (sim::SimJointGroup), torque commands to the joints as they are.
/// - Gripper: a Robotiq 3F register map on Modbus TCP (<devices.gripper.port>).
/// - Conveyor, encoder and light barrier: the PLC register map (<devices.conveyor.port>).
/// - Kinect: a live fakenect recording in `kinect_dir` (the client plays it through
///   libfreenect's replay library); webcam: a YUV4MPEG2 pipe at <devices.webcam.source>.
///
/// Time (lockstep over the protocol): the plant sends one state datagram per 1 ms physics step
/// and steps only when the command answering it arrived, and never faster than the wall clock.
/// The client's control core thus runs exactly one cycle per physics step, as in the in-process
/// cell, however slow the machine; the Modbus devices and the cameras run on their own threads
/// against the wall clock, as real ones. Before the first command the cell stands still (not
/// started). A command missing for `command_timeout_s` is the watchdog: the plant latches the
/// watchdog flag and stops the arm under its own control (computed torque on the sim's mass
/// matrix and bias forces, decelerating at `stop_deceleration`), then runs on in real time
/// holding it, until a stop command acknowledges and a new command stream starts.
///
/// The truth (placements, parts fed and missed, collisions) goes to <out_dir>/truth.json, every
/// second of plant time and at the end.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "trackpick/drivers/devices.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::plant {

struct PlantOptions {
  std::uint64_t seed = 0;           ///< the feeder's and sensors' seed (0: the cell file's)
  int parts = 0;                    ///< parts fed in total (0: no limit)
  std::string out_dir;              ///< truth.json goes here
  std::string kinect_dir;           ///< the live fakenect recording (the client's FAKENECT_PATH)
  double command_timeout_s = 30.0;  ///< the arm's command watchdog [s, wall] (lockstep: see above)
  double stop_deceleration_radps2 = 3.0;  ///< the controlled stop's deceleration [rad/s^2]
  double hold_bandwidth_radps = 50.0;     ///< the stop and hold servo's bandwidth [rad/s]
};

/// What the plant did so far.
struct PlantCounts {
  std::uint64_t steps = 0;           ///< physics steps
  std::uint64_t commands = 0;        ///< arm commands followed
  std::uint64_t watchdog_stops = 0;  ///< controlled stops on missed commands
  std::uint64_t kinect_frames = 0;   ///< frames written to the recording
  std::uint64_t webcam_frames = 0;   ///< frames written to the pipe
  double time_s = 0;                 ///< plant time
};

class PlantServer {
 public:
  /// Build the world and open every port and pipe. @throws Error / ConfigError naming what
  /// failed (robot file, a port in use, a device the devices: section leaves simulated).
  PlantServer(model::CellConfig cell, const drivers::DevicesConfig& devices, PlantOptions options);
  ~PlantServer();
  PlantServer(const PlantServer&) = delete;
  PlantServer& operator=(const PlantServer&) = delete;

  /// Serve until `stop` is set; writes truth.json at the end.
  void run(const std::atomic<bool>& stop);
  /// Write <out_dir>/truth.json now (atomically: a reader never sees half a file).
  void write_truth() const;
  PlantCounts counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::plant
