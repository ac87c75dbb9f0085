// The static fetch (StaticCell::run) as a task of the cell runtime, without MuJoCo
// (fake_backend.hpp): the fake light sensor fires, the fake Kinect delivers the frames the test
// scripts and the look's recognition is scripted (StaticCell::set_recognition); the shipped
// grasps, sequence and place spots do the rest.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fake_backend.hpp"
#include "pause_script.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_control.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/static_cell.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/perception/model_db.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
namespace hal = trackpick::hal;
using tc::PartState;
using trackpick::Pose;

namespace {

struct FetchRig {
  FetchRig()
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell)),
        db(trackpick::grasp::OperationDb::load(trackpick::robot::data_path("grasps.yaml"))),
        backend(&seq.initial_q),
        pp(backend, db, seq, cell, tc::part_stable_up(cell)),
        recognizer(models, trackpick::perception::RecognizerConfig{}) {
    // a hub in stable pose 0 stopped under the light sensor
    const auto& c = cell.conveyor;
    const Pose T_world_part(Eigen::Translation3d(c.center_xy.x() + c.light_sensor_x_m,
                                                 c.center_xy.y(), c.top_height_m) *
                            Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
    T_base_part = backend.model().T_world_base.inverse() * T_world_part;
    if (const trackpick::grasp::Grasp* g = db.find("hub", 0))
      backend.fake_gripper().object_width_m = 0.5 * g->opening_m;
    config.belt_speed_mps = 0.1;
    config.pick_point_base = T_base_part.translation();
    config.arrival_timeout_s = 2.0;
    config.frame_timeout_s = 0.3;
    config.beam_clear_timeout_s = 1.0;
    // a part reaches the light sensor 0.5 s after the belt started (`to_feed` of them, one per
    // start); the belt's runs are noted
    backend.on_cycle = [this](tc::test::FakeBackend& b) {
      const bool running = b.conveyor().status().running;
      if (running && !was_running) {
        starts.push_back(b.time_s());
        if (fed < to_feed) {
          t_feed = b.time_s() + 0.5;
          ++fed;
          arrived = false;
        }
      }
      if (!running && was_running) stops.push_back(b.time_s());
      was_running = running;
      if (fed > 0 && !arrived && b.time_s() >= t_feed) {
        b.fake_conveyor().arrival(static_cast<hal::TimeNs>(std::llround(b.time_s() * 1e9)));
        arrived = true;
        if (t_first_arrival < 0) t_first_arrival = b.time_s();
      }
      if (script) script(b);
    };
  }
  // the Kinect answers every grab with a fresh (empty) frame
  void kinect_delivers() {
    backend.fake_kinect().script = [this](hal::RgbdFrame& f) {
      f.stamp_ns = static_cast<hal::TimeNs>(std::llround(backend.time_s() * 1e9));
      return hal::FrameResult::kNewFrame;
    };
  }
  // the look's recognition: the hub where it lies, or nothing
  void recognition(bool sees_the_part) {
    statics().set_recognition([this, sees_the_part](const trackpick::perception::RgbdFrame&) {
      ++recognitions;
      trackpick::perception::RecognitionResult r;
      if (!sees_the_part) return r;
      trackpick::perception::Detection d;
      d.type = "hub";
      d.model_index = 0;
      d.stable_pose_id = 0;
      d.confidence = 0.9;
      d.T_base_part = T_base_part;
      r.detections.push_back(d);
      return r;
    });
  }
  tc::StaticCell& statics() {
    if (!cell_) cell_ = std::make_unique<tc::StaticCell>(backend, recognizer, pp, config);
    return *cell_;
  }
  // a run for `parts` parts of which `feed` come (with fewer, it ends by the arrival time-out
  // after the belt ran again for the next part)
  tc::RunSummary run(int parts = 2, int feed = 1) {
    to_feed = feed;
    tc::RunSummary summary;
    statics().run(parts, summary);
    return summary;
  }
  std::vector<PartState> states(std::size_t k = 0) const {
    std::vector<PartState> out;
    for (const tc::PartTransition& t : cell_->parts().parts().at(k).timeline)
      out.push_back(t.state);
    return out;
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
  tc::StaticCellConfig config;
  std::unique_ptr<tc::StaticCell> cell_;
  Pose T_base_part = Pose::Identity();
  bool was_running = false, arrived = false;
  int fed = 0, to_feed = 1;
  double t_feed = 0, t_first_arrival = -1;
  std::function<void(tc::test::FakeBackend&)> script;  // more of the test's script per cycle
  std::vector<double> starts, stops;
  int recognitions = 0;
};

bool contains(const std::vector<PartState>& v, PartState s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

TEST(StaticFetch, APartSeenIsPlannedPickedAndPlacedAndTheBeltRestarts) {
  FetchRig rig;
  ASSERT_NE(rig.db.find("hub", 0), nullptr);
  rig.backend.fake_gripper().object_present = true;
  rig.kinect_delivers();
  rig.recognition(true);
  const tc::RunSummary s = rig.run();
  ASSERT_EQ(s.parts.size(), 1u);
  const tc::PartRecord& rec = s.parts.front();
  EXPECT_EQ(rec.outcome, tc::PartOutcome::placed_correct) << rec.failure;
  EXPECT_EQ(rec.recognized_type, "hub");
  EXPECT_EQ(rec.recognition_attempts, 1);
  EXPECT_EQ(rec.grasp_attempts, 1);
  EXPECT_EQ(rig.recognitions, 1);
  EXPECT_EQ(s.parts_picked, 1);
  const std::vector<PartState> st = rig.states();
  ASSERT_FALSE(st.empty());
  EXPECT_EQ(st.front(), PartState::arrived);
  EXPECT_TRUE(contains(st, PartState::recognized));
  EXPECT_TRUE(contains(st, PartState::planned));
  EXPECT_TRUE(contains(st, PartState::close));
  EXPECT_TRUE(contains(st, PartState::place));
  EXPECT_EQ(st.back(), PartState::placed);
  EXPECT_TRUE(rig.at_initial());
  // the belt stopped for the part and ran again after it (the run's end stops it once more)
  ASSERT_GE(rig.starts.size(), 2u);
  ASSERT_GE(rig.stops.size(), 1u);
  EXPECT_NEAR(rig.stops.front(), rig.t_first_arrival, 0.011);  // within one 10 ms poll
  EXPECT_GT(rig.starts[1], rig.stops.front() + 1.0);           // after the pick and place
  EXPECT_EQ(s.belt_stops, 1);
}

TEST(StaticFetch, APartNotRecognizedIsLetPassAfterTheRetryAndTheBeltRestarts) {
  FetchRig rig;
  rig.kinect_delivers();
  rig.recognition(false);
  const trackpick::control::JointVector q0 = tc::measured_q(rig.backend.core().state());
  const tc::RunSummary s = rig.run();
  ASSERT_EQ(s.parts.size(), 1u);
  const tc::PartRecord& rec = s.parts.front();
  EXPECT_EQ(rec.outcome, tc::PartOutcome::passed);
  EXPECT_EQ(rec.cause, tc::FailureCause::not_recognized);
  EXPECT_EQ(rec.recognition_attempts, 2);  // one more look
  EXPECT_EQ(rig.recognitions, 2);
  EXPECT_EQ(s.recognition_retries, 1);
  EXPECT_EQ(rec.grasp_attempts, 0);
  const std::vector<PartState> st = rig.states();
  EXPECT_FALSE(contains(st, PartState::recognized));
  EXPECT_EQ(st.back(), PartState::passed);
  // the arm never left, the belt ran on for the next part
  EXPECT_LT((tc::measured_q(rig.backend.core().state()) - q0).cwiseAbs().maxCoeff(), 1e-3);
  ASSERT_GE(rig.starts.size(), 2u);
  EXPECT_GT(rig.starts[1], rig.stops.front());
}

TEST(StaticFetch, AKinectInFaultGivesNoFrameAndThePartPasses) {
  FetchRig rig;
  int faults = 0;
  rig.backend.fake_kinect().script = [&](hal::RgbdFrame&) {
    ++faults;
    return hal::FrameResult::kFault;
  };
  rig.recognition(true);
  const tc::RunSummary s = rig.run();
  ASSERT_EQ(s.parts.size(), 1u);
  const tc::PartRecord& rec = s.parts.front();
  EXPECT_EQ(rec.outcome, tc::PartOutcome::passed);
  EXPECT_EQ(rec.cause, tc::FailureCause::no_kinect_frame);
  EXPECT_EQ(rec.recognition_attempts, 2);
  EXPECT_EQ(rig.recognitions, 0);  // nothing to recognize
  EXPECT_GT(faults, 2);            // reset and tried again until the frame's time-out
  EXPECT_FALSE(rig.backend.kinect().active());
  ASSERT_GE(rig.starts.size(), 2u);
  EXPECT_GT(rig.starts[1], rig.stops.front());
}

TEST(StaticFetch, NoPartAtTheLightSensorEndsTheRunAfterTheArrivalTimeOut) {
  FetchRig rig;
  rig.backend.on_cycle = nullptr;  // nothing comes
  const double t0 = rig.backend.time_s();
  const tc::RunSummary s = rig.run(1, 0);
  EXPECT_TRUE(s.parts.empty());
  EXPECT_TRUE(s.interrupted);
  EXPECT_NE(s.stop_reason.find("no part reached the light sensor"), std::string::npos)
      << s.stop_reason;
  EXPECT_GE(rig.backend.time_s() - t0, rig.config.arrival_timeout_s);
  EXPECT_FALSE(rig.backend.conveyor().status().running);
}

TEST(StaticFetch, AGripperInFaultIsReactivatedAndOpenedByATask) {
  FetchRig rig;
  EXPECT_EQ(rig.statics().gripper_recovery(), nullptr);  // nothing to do
  // the fingers closed, then the device stops answering
  trackpick::control::GripperAction close(rig.backend.gripper(), 4.0);
  ASSERT_TRUE(close.set_request(true, hal::GripperMode::kBasic, 30));
  ASSERT_EQ(rig.backend.run_skill(close, 4.0), trackpick::control::SkillStatus::done);
  const double closed = rig.backend.fake_gripper().opening();
  rig.backend.fake_gripper().fail_writes = true;
  rig.backend.advance(0.01);
  ASSERT_EQ(rig.backend.gripper().state(), hal::State::kFault);
  rig.backend.fake_gripper().fail_writes = false;  // it answers again
  const std::unique_ptr<tc::CellTask> task = rig.statics().gripper_recovery();
  ASSERT_NE(task, nullptr);
  const double t0 = rig.backend.time_s();
  EXPECT_GT(task->tick(), 0.0);  // reset and activated; the opening asks for time
  EXPECT_EQ(rig.backend.time_s(), t0);
  EXPECT_NE(rig.backend.gripper().state(), hal::State::kFault);
  tc::CellRuntime(rig.backend).run(*task);
  EXPECT_GT(rig.backend.fake_gripper().opening(), closed + 0.05);
}

TEST(StaticFetch, ASafetyStopInThePickIsRecoveredThePartGraspedAgainAndTheNextPartServed) {
  FetchRig rig;
  rig.backend.fake_gripper().object_present = true;
  rig.kinect_delivers();
  rig.recognition(true);
  // the cell's safety stop input trips once, 1.5 s after the first part arrived (in its pick)
  bool stopped = false;
  rig.script = [&](tc::test::FakeBackend& b) {
    if (!stopped && rig.t_first_arrival >= 0 && b.time_s() > rig.t_first_arrival + 1.5) {
      b.core().raise_fault(trackpick::control::kExternalStop);
      stopped = true;
    }
  };
  const tc::RunSummary s = rig.run(2, 2);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(s.safety_stops, 1);
  EXPECT_EQ(s.failures.count(tc::FailureCause::safety_stop), 1u);
  ASSERT_EQ(s.parts.size(), 2u);
  // the first part grasped again after the recovery, then placed
  EXPECT_EQ(s.parts[0].grasp_attempts, 2);
  EXPECT_EQ(s.parts[0].outcome, tc::PartOutcome::placed_correct) << s.parts[0].failure;
  EXPECT_EQ(s.grasp_retries, 1);
  const std::vector<PartState> st = rig.states(0);
  EXPECT_TRUE(contains(st, PartState::recover));
  EXPECT_EQ(st.back(), PartState::placed);
  // the next part served as usual
  EXPECT_EQ(s.parts[1].outcome, tc::PartOutcome::placed_correct) << s.parts[1].failure;
  EXPECT_EQ(s.parts[1].grasp_attempts, 1);
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::idle);
  EXPECT_TRUE(rig.at_initial());
}

// the operator's pause (run_control.hpp): the part in hand is placed, then the cell holds with the
// belt stopped and takes the next part once resumed
TEST(StaticFetch, APauseHoldsTheCellAndTheBeltBetweenPartsUntilResumed) {
  FetchRig rig;
  rig.backend.fake_gripper().object_present = true;
  rig.kinect_delivers();
  rig.recognition(true);
  tc::test::PauseAfterFirstPart pause;
  rig.backend.set_run_control(&pause.control);
  rig.script = [&](tc::test::FakeBackend& b) { pause.cycle(b, &rig.statics().parts()); };
  const tc::RunSummary s = rig.run(2, 2);
  ASSERT_EQ(s.parts.size(), 2u) << s.stop_reason;
  for (const tc::PartRecord& rec : s.parts)
    EXPECT_EQ(rec.outcome, tc::PartOutcome::placed_correct) << rec.failure;
  ASSERT_GT(pause.t_pause, 0);
  EXPECT_EQ(s.pauses, 1);
  EXPECT_GT(s.paused_s, 3.0);  // from the flow's next step after the place to the resume
  EXPECT_LE(s.paused_s, 5.0 + 0.06);
  EXPECT_FALSE(pause.ran_while_held);  // the belt held while the cell did
  // the second part's pick began after the resume
  bool picked_after = false;
  for (const tc::PartTransition& t : rig.statics().parts().parts().at(1).timeline)
    if (t.state == PartState::approach) picked_after = t.t_s >= pause.t_resume;
  EXPECT_TRUE(picked_after);
}
