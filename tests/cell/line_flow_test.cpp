// The eye-to-hand line flows (TrackingCell::run) as tasks of the cell runtime, without
// MuJoCo (fake_backend.hpp): the fake light sensor fires, the fake Kinect delivers the look's
// frames, the look's recognition and the tracking's part sensor are scripted
// (TrackingCell::set_recognition, set_part_sensor); the shipped grasps, sequence, strategies and
// control core do the rest. A safety stop while the arm tracks a part, and one in its place; the
// continuous line's looker and arm job (the belt never stops; a gripper in fault re-activated
// before the next part).
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fake_backend.hpp"
#include "pause_script.hpp"
#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/cell/run_control.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/tracking_cell.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/perception/model_db.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
namespace hal = trackpick::hal;
using tc::FailureCause;
using tc::PartState;
using trackpick::Pose;

namespace {

// One part at a time rides the belt from the light sensor: its position is the sensor's plus
// the belt's travel since it arrived. The tracking sees it at 30 Hz.
class RidingPart final : public tc::BeltPartSensor {
 public:
  explicit RidingPart(tc::test::FakeBackend& b) : b_(b) {}
  void arrive(const Eigen::Vector3d& p, const Eigen::Vector3d& dir) {
    p0_ = p;
    dir_ = dir;
    travel0_ = b_.fake_conveyor().travel_m();
  }
  Eigen::Vector3d now() const { return p0_ + (b_.fake_conveyor().travel_m() - travel0_) * dir_; }
  bool activate_sensor() override {
    active_ = true;
    return true;
  }
  void deactivate_sensor() override { active_ = false; }
  bool next_frame(double t_min, double& t_frame,
                  std::vector<trackpick::tracking::Detection>& dets) override {
    const double t = b_.time_s();
    if (!active_ || t < next_t_) return false;
    next_t_ = t + 1.0 / 30.0;
    if (t < t_min) return false;
    t_frame = t;
    dets.clear();
    trackpick::tracking::Detection d;
    d.p_base = now();
    d.t = t;
    dets.push_back(d);
    return true;
  }

 private:
  tc::test::FakeBackend& b_;
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero(), dir_ = Eigen::Vector3d::UnitX();
  double travel0_ = 0, next_t_ = 0;
  bool active_ = false;
};

struct LineRig {
  /// `continuous`: the continuous line (the belt never stops for a part) instead of the
  /// stop-at-sensor flow.
  explicit LineRig(bool continuous = false)
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell)),
        db(trackpick::grasp::OperationDb::load(trackpick::robot::data_path("grasps.yaml"))),
        backend(&seq.initial_q),
        pp(backend, db, seq, cell, tc::part_stable_up(cell)),
        recognizer(models, trackpick::perception::RecognizerConfig{}),
        part(backend) {
    const Pose T_base_world = backend.model().T_world_base.inverse();
    tc::RunOptions o;
    o.belt_speed_mps = 0.10;
    const tc::CellSettings settings = tc::load_cell_settings(cell);
    const tc::StaticCellConfig sc = tc::run_static_config(
        cell, trackpick::robot::data_path("cell.yaml"), T_base_world, o, settings);
    config = tc::run_tracking_config(cell, T_base_world, sc, "rendezvous", 1.4, settings);
    config.base.arrival_timeout_s = 5.0;  // over the parts' spacing at the belt's speed
    config.continuous.enabled = continuous;
    config.base.frame_timeout_s = 0.3;
    sensor_point = sc.pick_point_base;
    if (const trackpick::grasp::Grasp* g = db.find("hub", 0))
      backend.fake_gripper().object_width_m = 0.5 * g->opening_m;
    // the Kinect answers every grab of the look with a fresh (empty) frame
    backend.fake_kinect().script = [this](hal::RgbdFrame& f) {
      f.stamp_ns = static_cast<hal::TimeNs>(std::llround(backend.time_s() * 1e9));
      return hal::FrameResult::kNewFrame;
    };
    // one part at a time: it reaches the light sensor once the belt ran 5 cm with none in the
    // cell, and 0.3 m after the last one (the parts' spacing on the belt); the belt's stops are
    // noted
    backend.on_cycle = [this](tc::test::FakeBackend& b) {
      const bool running = b.conveyor().status().running;
      if (!running && was_running) stops.push_back(b.time_s());
      was_running = running;
      const double travel = b.fake_conveyor().travel_m();
      const bool idle_line = cell_ && cell_->parts().in_flight() == 0;
      if (running && idle_line && fed < to_feed && (!feed_gate || feed_gate(b)) &&
          travel >= (fed == 0 ? 0.05 : travel_at_arrival + 0.3)) {
        ++fed;
        travel_at_arrival = travel;
        part.arrive(sensor_point, config.belt.direction);
        b.fake_conveyor().arrival(static_cast<hal::TimeNs>(std::llround(b.time_s() * 1e9)));
      }
      if (script) script(b);
    };
  }
  tc::TrackingCell& line() {
    if (!cell_) {
      cell_ = std::make_unique<tc::TrackingCell>(backend, recognizer, pp, config);
      // the look sees a hub in stable pose 0 where the part is
      cell_->set_recognition([this](const trackpick::perception::RgbdFrame&) {
        ++looks;
        trackpick::perception::RecognitionResult r;
        trackpick::perception::Detection d;
        d.type = "hub";
        d.model_index = 0;
        d.stable_pose_id = 0;
        d.confidence = 0.9;
        d.T_base_part = Pose(Eigen::Translation3d(part.now()) *
                             Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
        r.detections.push_back(d);
        return r;
      });
      cell_->set_part_sensor(&part);
    }
    return *cell_;
  }
  tc::RunSummary run(int parts) {
    to_feed = parts;
    tc::RunSummary summary;
    line().run(parts, summary);
    return summary;
  }
  std::vector<PartState> states(std::size_t k) const {
    std::vector<PartState> out;
    for (const tc::PartTransition& t : cell_->parts().parts().at(k).timeline)
      out.push_back(t.state);
    return out;
  }
  PartState state_of_first() const {
    if (!cell_ || cell_->parts().parts().empty()) return PartState::arrived;
    const auto& tl = cell_->parts().parts().front().timeline;
    return tl.empty() ? PartState::arrived : tl.back().state;
  }
  bool at_initial() {
    return (tc::measured_q(backend.core().state()) - seq.initial_q).cwiseAbs().maxCoeff() < 2e-3;
  }

  trackpick::model::CellConfig cell;
  tc::SequenceConfig seq;
  trackpick::grasp::OperationDb db;
  tc::test::FakeBackend backend;
  tc::PickPlace pp;
  trackpick::perception::ModelDb models;
  trackpick::perception::Recognizer recognizer;
  tc::TrackingCellConfig config;
  RidingPart part;
  Eigen::Vector3d sensor_point = Eigen::Vector3d::Zero();
  std::unique_ptr<tc::TrackingCell> cell_;
  bool was_running = false;
  int fed = 0, to_feed = 1, looks = 0;
  double travel_at_arrival = 0;
  std::function<void(tc::test::FakeBackend&)> script;     // more of the test's script per cycle
  std::function<bool(tc::test::FakeBackend&)> feed_gate;  // when set: no part fed while false
  std::vector<double> stops;
};

bool contains(const std::vector<PartState>& v, PartState s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

TEST(TrackingFlow, APartIsLookedAtTrackedOnTheMovingBeltGraspedAndPlaced) {
  LineRig rig;
  rig.backend.fake_gripper().object_present = true;
  const tc::RunSummary s = rig.run(1);
  ASSERT_EQ(s.parts.size(), 1u) << s.stop_reason;
  const tc::PartRecord& rec = s.parts.front();
  EXPECT_EQ(rec.outcome, tc::PartOutcome::placed_correct) << rec.failure;
  EXPECT_EQ(rec.grasp_attempts, 1);
  EXPECT_EQ(rig.looks, 1);
  const std::vector<PartState> st = rig.states(0);
  EXPECT_TRUE(contains(st, PartState::recognized));
  EXPECT_TRUE(contains(st, PartState::track));
  EXPECT_TRUE(contains(st, PartState::close));
  EXPECT_EQ(st.back(), PartState::placed);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_TRUE(rig.at_initial());
}

TEST(TrackingFlow, ASafetyStopWhileTrackingIsRecoveredThePartMissedAndTheNextPartServed) {
  LineRig rig;
  rig.backend.fake_gripper().object_present = true;
  // the cell's safety stop input trips once, while the arm tracks the first part
  bool stopped = false;
  double t_stop = 0;
  rig.script = [&](tc::test::FakeBackend& b) {
    if (!stopped && rig.state_of_first() == PartState::track) {
      b.core().raise_fault(trackpick::control::kExternalStop);
      stopped = true;
      t_stop = b.time_s();
    }
  };
  const tc::RunSummary s = rig.run(2);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(s.safety_stops, 1);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  // the first part: given up by the stop (the hand let it go where it was), its record says so
  EXPECT_EQ(s.parts[0].cause, FailureCause::safety_stop) << s.parts[0].failure;
  EXPECT_NE(s.parts[0].outcome, tc::PartOutcome::placed_correct);
  const std::vector<PartState> st = rig.states(0);
  EXPECT_TRUE(contains(st, PartState::recover));
  EXPECT_FALSE(contains(st, PartState::place));
  // the belt stopped with the arm (within a control poll of the stop)
  const auto first_stop_after =
      std::find_if(rig.stops.begin(), rig.stops.end(), [&](double t) { return t >= t_stop; });
  ASSERT_NE(first_stop_after, rig.stops.end());
  EXPECT_LT(*first_stop_after - t_stop, 0.05);
  // the next part served as usual, the cell at rest at the end
  EXPECT_EQ(s.parts[1].outcome, tc::PartOutcome::placed_correct) << s.parts[1].failure;
  EXPECT_EQ(s.parts[1].grasp_attempts, 1);
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::idle);
  EXPECT_TRUE(rig.at_initial());
}

TEST(TrackingFlow, ASafetyStopInThePlaceIsRecoveredAndTheNextPartServed) {
  LineRig rig;
  rig.backend.fake_gripper().object_present = true;
  // the stop trips 0.5 s into the first part's place (the belt stands then)
  bool stopped = false;
  double t_place = -1;
  rig.script = [&](tc::test::FakeBackend& b) {
    if (stopped) return;
    if (t_place < 0 && rig.state_of_first() == PartState::place) t_place = b.time_s();
    if (t_place >= 0 && b.time_s() > t_place + 0.5) {
      b.core().raise_fault(trackpick::control::kExternalStop);
      stopped = true;
    }
  };
  const tc::RunSummary s = rig.run(2);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(s.safety_stops, 1);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  EXPECT_EQ(s.parts[0].cause, FailureCause::safety_stop) << s.parts[0].failure;
  EXPECT_TRUE(contains(rig.states(0), PartState::recover));
  EXPECT_EQ(s.parts[1].outcome, tc::PartOutcome::placed_correct) << s.parts[1].failure;
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::idle);
  EXPECT_TRUE(rig.at_initial());
}

TEST(TrackingFlow, AKinectWithoutIntrinsicsGivesNoBackgroundReferenceAndTheRunEndsAtOnce) {
  LineRig rig;
  tc::TrackingCell& line = rig.line();
  line.set_part_sensor(nullptr);  // the cell's own Kinect pipeline: it needs its reference
  tc::RunSummary s;
  line.run(1, s);
  EXPECT_TRUE(s.interrupted);
  EXPECT_NE(s.stop_reason.find("background reference"), std::string::npos) << s.stop_reason;
  EXPECT_TRUE(s.parts.empty());
  EXPECT_EQ(rig.fed, 0);  // the belt never ran
}

TEST(ContinuousLine, TwoPartsAreLookedAtOnTheMovingBeltTrackedAndPlacedWithoutABeltStop) {
  LineRig rig(true);
  rig.backend.fake_gripper().object_present = true;
  const tc::RunSummary s = rig.run(2);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  for (const tc::PartRecord& rec : s.parts) {
    EXPECT_EQ(rec.outcome, tc::PartOutcome::placed_correct) << rec.failure;
    EXPECT_EQ(rec.grasp_attempts, 1);
  }
  EXPECT_GE(rig.looks, 2);
  const std::vector<PartState> st = rig.states(1);
  EXPECT_TRUE(contains(st, PartState::recognized));
  EXPECT_TRUE(contains(st, PartState::track));
  EXPECT_TRUE(contains(st, PartState::close));
  EXPECT_EQ(st.back(), PartState::placed);
  EXPECT_EQ(s.belt_stops, 0);
  // the only stop of the belt is the run's end
  EXPECT_LE(rig.stops.size(), 1u);
}

TEST(ContinuousLine, AGripperLeftInFaultIsReactivatedByTheArmJobBeforeTheNextPart) {
  LineRig rig(true);
  rig.backend.fake_gripper().object_present = true;
  // once the first part is placed, the gripper stops answering for a moment: its fault latches
  int faulted_at = -1;
  rig.script = [&](tc::test::FakeBackend& b) {
    auto& g = b.fake_gripper();
    if (faulted_at < 0 && !rig.cell_->parts().parts().empty() &&
        rig.cell_->parts().parts().front().state == PartState::placed) {
      g.fail_writes = true;
      faulted_at = static_cast<int>(rig.fed);
    } else if (g.fail_writes && b.gripper().state() == hal::State::kFault) {
      g.fail_writes = false;  // it answers again, but stays in fault until reset
    }
  };
  // the next part comes once the gripper no longer reports the fault (the arm job reset it) and
  // the core is idle (its opening done)
  rig.feed_gate = [](tc::test::FakeBackend& b) {
    return b.gripper().state() != hal::State::kFault &&
           b.core().core_state() == trackpick::control::CoreState::idle;
  };
  const tc::RunSummary s = rig.run(2);
  ASSERT_GE(faulted_at, 0);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  EXPECT_EQ(s.parts[0].outcome, tc::PartOutcome::placed_correct) << s.parts[0].failure;
  // the second part found a working gripper
  EXPECT_EQ(s.parts[1].outcome, tc::PartOutcome::placed_correct) << s.parts[1].failure;
  EXPECT_NE(rig.backend.gripper().state(), hal::State::kFault);
}

TEST(ContinuousLine, ASafetyStopWhileTrackingIsRecoveredTheBeltRestartedAndTheNextPartPlaced) {
  LineRig rig(true);
  rig.backend.fake_gripper().object_present = true;
  bool stopped = false;
  rig.script = [&](tc::test::FakeBackend& b) {
    if (!stopped && rig.state_of_first() == PartState::track) {
      b.core().raise_fault(trackpick::control::kExternalStop);
      stopped = true;
    }
  };
  const tc::RunSummary s = rig.run(2);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(s.safety_stops, 1);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  EXPECT_EQ(s.parts[0].cause, FailureCause::safety_stop) << s.parts[0].failure;
  EXPECT_TRUE(contains(rig.states(0), PartState::recover));
  EXPECT_EQ(s.parts[1].outcome, tc::PartOutcome::placed_correct) << s.parts[1].failure;
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::idle);
}

// the operator's pause (run_control.hpp) on the stop-at-the-sensor flow: the part in hand is
// placed, the belt held while the cell holds, the next part taken once resumed
TEST(TrackingFlow, APauseHoldsTheBeltBetweenPartsAndTheNextPartIsTakenOnResume) {
  LineRig rig;
  rig.backend.fake_gripper().object_present = true;
  tc::test::PauseAfterFirstPart pause;
  rig.backend.set_run_control(&pause.control);
  rig.script = [&](tc::test::FakeBackend& b) {
    pause.cycle(b, rig.cell_ ? &rig.cell_->parts() : nullptr);
  };
  const tc::RunSummary s = rig.run(2);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  for (const tc::PartRecord& rec : s.parts)
    EXPECT_EQ(rec.outcome, tc::PartOutcome::placed_correct) << rec.failure;
  EXPECT_EQ(s.pauses, 1);
  EXPECT_GT(s.paused_s, 3.0);
  EXPECT_LE(s.paused_s, 5.0 + 0.06);
  EXPECT_FALSE(pause.ran_while_held);
  EXPECT_GE(s.parts[1].arrival_s, pause.t_resume);  // fed only once the belt ran again
}

// on the continuous line the belt is the line's: a part whose window passes while the cell is
// paused is missed with the cause `paused`; once resumed, the next one is placed
TEST(ContinuousLine, APartPassingWhileTheCellIsPausedIsMissedAsPausedAndTheNextIsPlaced) {
  LineRig rig(true);
  rig.backend.fake_gripper().object_present = true;
  tc::RunControl control(true);  // begun paused
  rig.backend.set_run_control(&control);
  rig.script = [&](tc::test::FakeBackend&) {
    if (control.paused() && rig.cell_ && !rig.cell_->parts().parts().empty() &&
        rig.cell_->parts().parts().front().finished())
      control.resume();
  };
  const tc::RunSummary s = rig.run(2);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  EXPECT_EQ(s.parts[0].outcome, tc::PartOutcome::missed);
  EXPECT_EQ(s.parts[0].cause, FailureCause::paused) << s.parts[0].failure;
  EXPECT_EQ(s.parts[0].grasp_attempts, 0);
  EXPECT_EQ(s.parts[1].outcome, tc::PartOutcome::placed_correct) << s.parts[1].failure;
  EXPECT_EQ(s.pauses, 1);
  EXPECT_GT(s.paused_s, 1.0);
  EXPECT_EQ(s.belt_stops, 0);
  EXPECT_EQ(s.failures.at(FailureCause::paused), 1);
}
