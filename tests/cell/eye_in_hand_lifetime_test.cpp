// The eye-in-hand cell never leaves the control core running a skill it no longer holds: on the
// time-out of the move to the part, the move (a local of the interception) was left running when
// the interception returned (ControlCore::start: a skill must live until it finished).
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <vector>

#include "trackpick/cell/eye_in_hand_cell.hpp"
#include "trackpick/cell/model_cache.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

// the eye-in-hand cell with the core's state noted each time an interception returns
class ProbedEyeInHandCell : public EyeInHandCell {
 public:
  using EyeInHandCell::EyeInHandCell;
  std::vector<control::CoreState> core_after;

 protected:
  InterceptRun intercept_task(int part, const Pose& T_base_part, const grasp::GraspChoice& choice,
                              const ReachWindow& window) override {
    InterceptRun run = EyeInHandCell::intercept_task(part, T_base_part, choice, window);
    // read once the task finished: the core's state as the interception ends
    run.outcome = [this, inner = std::move(run.outcome)] {
      core_after.push_back(backend().core().core_state());
      return inner();
    };
    return run;
  }
};

TEST(EyeInHandCell, AnInterceptionThatTimesOutLeavesNoSkillRunning) {
  namespace fs = std::filesystem;
  const std::string cell_file = robot::data_path("cell.yaml");
  model::CellConfig cell = model::load_cell_config(cell_file);
  cell.seed = 1;
  simcell::SimBackendOptions bo;
  bo.seed = 1;
  simcell::SimBackend backend(cell, bo);
  const grasp::OperationDb opdb = grasp::OperationDb::load(robot::data_path("grasps.yaml"));
  perception::DbParams params;
  params.units = perception::MeshUnits::metres;
  const perception::ModelDb db = load_or_build_model_db(
      (fs::path(cell.data_dir) / cell.parts_dir).string(), params, default_cache_dir(), {});
  const Pose T_base_world = backend.model().T_world_base.inverse();
  const CellSettings settings = load_cell_settings(cell);
  perception::Recognizer recognizer(
      db, run_recognizer_config(cell, T_base_world * model::T_world_belt(cell.conveyor), settings));
  PickPlace pick_place(backend, opdb, load_sequence_config(cell_file, cell), cell,
                       part_stable_up(cell));
  RunOptions o;
  o.belt_speed_mps = 0.05;
  o.out_dir = (fs::temp_directory_path() / ("tp_eih_life_" + std::to_string(::getpid()))).string();
  const StaticCellConfig sc = run_static_config(cell, cell_file, T_base_world, o, settings);
  TrackingCellConfig tc = run_tracking_config(cell, T_base_world, sc, "rendezvous", 0.0, settings);
  tc.belt_plane_correction = true;
  tc.track_timeout_s = 0.3;  // the move over the part takes longer: the time-out path
  ProbedEyeInHandCell probe(backend, recognizer, pick_place, tc, EyeInHandConfig{});
  RunSummary summary;
  probe.run(1, summary);
  ASSERT_EQ(summary.parts.size(), 1u);
  const PartRecord& p = summary.parts[0];
  SCOPED_TRACE(p.failure);
  EXPECT_EQ(p.failure.rfind("to the part", 0), 0u);  // the time-out of the move to the part
  ASSERT_FALSE(probe.core_after.empty());
  for (control::CoreState st : probe.core_after) EXPECT_NE(st, control::CoreState::active);
  EXPECT_EQ(summary.safety_stops, 0);
  fs::remove_all(o.out_dir);
}

}  // namespace
}  // namespace trackpick::cell
