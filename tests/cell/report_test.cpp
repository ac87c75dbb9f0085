#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/scratch.hpp"
#include "trackpick/cell/report.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/record/run_recording.hpp"

namespace trackpick::cell {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Report, HtmlListsEveryPartAndThePlotsExist) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("tp_report_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  RunSummary s;
  s.seed = 3;
  s.parts_requested = 2;
  for (int i = 0; i < 2; ++i) {
    PartRecord p;
    p.index = i + 1;
    p.true_type = i ? "hub" : "bracket<&>";  // escaped in the HTML
    p.recognized_type = p.true_type;
    p.outcome = i ? PartOutcome::placed_correct : PartOutcome::passed;
    p.failure = i ? "" : "recognition: unknown";
    p.cycle_s = 9.5;
    // the part registry's timeline of each
    p.states = {{PartState::arrived, 10.0 * i}, {PartState::recognized, 10.0 * i + 1.0}};
    p.states.push_back({i ? PartState::placed : PartState::passed, 10.0 * i + 9.5});
    s.parts.push_back(p);
  }
  finalize_counts(s);
  ReportInputs in;
  in.out_dir = dir;
  const auto warnings = write_report(s, in);
  const std::string html = slurp(dir / "report.html");
  // the states' timeline: every change a line of states.csv, drawn as states.png
  {
    std::ifstream states(dir / "states.csv");
    std::string line;
    std::getline(states, line);
    EXPECT_EQ(line, "index,state,t_s,outcome");
    std::vector<std::string> lines;
    while (std::getline(states, line)) lines.push_back(line);
    ASSERT_EQ(lines.size(), 6u);
    EXPECT_EQ(lines[0], "1,arrived,0.000,passed");
    EXPECT_EQ(lines[5], "2,placed,19.500,placed_correct");
  }
  EXPECT_NE(html.find("states.png"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "states.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "states.png"), 5000u);
  EXPECT_NE(html.find("parts per minute"), std::string::npos);
  EXPECT_NE(html.find("bracket&lt;&amp;&gt;"), std::string::npos);
  EXPECT_NE(html.find("recognition: unknown"), std::string::npos);
  EXPECT_NE(html.find("placed_correct"), std::string::npos);
  // the plots come from matplotlib (a Debian package the setup installs)
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  EXPECT_TRUE(std::filesystem::exists(dir / "cycles.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "cycles.png"), 1000u);
  std::filesystem::remove_all(dir);
}

// a run's recording with two tracked parts moving along the belt (+y, 0.1 m/s) and the tool
// closing on each, written with the recorder a run uses
void write_tracking_recording(const std::filesystem::path& path) {
  record::RunRecordingOptions o;
  o.mcap_path = path.string();
  record::RunRecording rec(o);
  for (int k = 0; k <= 400; ++k) {  // 0 .. 40 s at 10 Hz
    const double t = 0.1 * k;
    control::LogRecord r{};
    r.t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    r.seq = static_cast<std::uint64_t>(k);
    const double part_y = 0.1 * std::fmod(t, 20.0);  // part 1 from 0 s, part 2 from 20 s
    r.tool_pose[0] = 0.5;
    r.tool_pose[1] = part_y - 0.2 * std::exp(-std::fmod(t, 20.0));  // closes in on the part
    r.tool_pose[2] = 0.1;
    r.tool_pose[3] = 1;
    rec.control_sink()->on_records(&r, 1);
    std::vector<record::SceneItem> items(1);
    items[0].id = t < 20 ? "part_1" : "part_2";
    items[0].T_base = Eigen::Translation3d(0.5, part_y, 0.05) * Eigen::Isometry3d::Identity();
    rec.scene(static_cast<std::uint64_t>(r.t_ns), items);
    // part 1's interception from 2 s to 6 s at 50 Hz, between the scene's samples: its estimate
    // of the point 20 mm along the part's x (tracking_summary()'s tracked point) 1 mm across
    // the belt off the truth, moving with it; "lift" from 5.05 s
    for (int m = 0; m < 5 && t < 20; ++m) {
      const double te = t + 0.02 * m + 0.01;
      if (te < 2.0 || te > 6.0) continue;
      record::InterceptionRecord ir;
      ir.part = 1;
      ir.phase = te < 5.05 ? "approach" : "lift";
      ir.estimate_valid = true;
      ir.p_estimate = Eigen::Vector3d(0.5 + 0.02 + 0.001, 0.1 * te, 0.05);
      ir.v_estimate = Eigen::Vector3d(0, 0.1, 0);
      ir.p_target = ir.p_estimate + Eigen::Vector3d(0, 0, 0.06);
      ir.v_target = ir.v_estimate;
      rec.interception(static_cast<std::uint64_t>(std::llround(te * 1e9)), ir);
    }
  }
  rec.close();
}

RunSummary tracking_summary() {
  RunSummary s;
  s.scenario = Scenario::eye_to_hand;
  s.strategy = "rendezvous";
  s.belt_speed_mps = 0.1;
  s.velocity_ratio_cap = 1.4;
  s.parts_requested = 2;
  for (int i = 0; i < 2; ++i) {
    PartRecord p;
    p.index = i + 1;
    p.true_type = i ? "hub" : "hexbar";
    p.recognized_type = p.true_type;
    p.outcome = PartOutcome::placed_correct;
    p.arrival_s = 20.0 * i;
    p.cycle_s = 15.0;
    p.peak_tool_speed_mps = 0.14;
    p.verification = i ? "correct" : "skewed_cw, correct";
    if (i == 0) p.tracked_point_part = Eigen::Vector3d(0.02, 0, 0);
    s.parts.push_back(p);
  }
  finalize_counts(s);
  return s;
}

TEST(Report, TrackingTracesPairEachPartsTruePathWithTheToolFromTheRecording) {
  const auto dir = test::scratch_dir("report_tracks");
  write_tracking_recording(dir / "run.mcap");
  const RunSummary s = tracking_summary();
  std::string warning;
  ASSERT_TRUE(write_tracking_traces(dir / "run.mcap", s, dir / "tracks.csv", warning)) << warning;
  EXPECT_TRUE(warning.empty()) << warning;
  std::ifstream in(dir / "tracks.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "part,type,outcome,t_s,part_x,part_y,part_z,tool_x,tool_y,tool_z,phase,est_x,est_y,"
            "est_z,ref_x,ref_y,ref_z");
  std::map<int, int> rows, estimated;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string f[17];
    for (auto& x : f) std::getline(ls, x, ',');
    if (!f[11].empty()) {
      // the estimate against the true path of the point it stands for, at the same time
      ++estimated[std::stoi(f[0])];
      const double t = std::stod(f[3]);
      EXPECT_EQ(f[10], t < 5.05 ? "approach" : "lift") << line;
      EXPECT_NEAR(std::stod(f[14]), 0.52, 1e-5) << line;  // the part's x + 20 mm
      EXPECT_NEAR(std::stod(f[11]) - std::stod(f[14]), 0.001, 2e-5) << line;
      EXPECT_NEAR(std::stod(f[12]) - std::stod(f[15]), 0.0, 2e-5) << line;  // carried to t
    } else {
      EXPECT_TRUE(f[10].empty() || std::stoi(f[0]) == 1) << line;
    }
    const int part = std::stoi(f[0]);
    const double t = std::stod(f[3]), py = std::stod(f[5]), ty = std::stod(f[8]);
    ++rows[part];
    // inside the part's time at the cell (arrival .. arrival + cycle)
    EXPECT_GE(t, s.parts[part - 1].arrival_s - 1e-9);
    EXPECT_LE(t, s.parts[part - 1].arrival_s + s.parts[part - 1].cycle_s + 1e-9);
    EXPECT_EQ(f[1], part == 1 ? "hexbar" : "hub");
    // the part's true position and the tool's at the same time
    const double local = std::fmod(t + 1e-9, 20.0);
    EXPECT_NEAR(py, 0.1 * local, 1e-4) << line;
    EXPECT_NEAR(ty, 0.1 * local - 0.2 * std::exp(-local), 1e-4) << line;
  }
  EXPECT_EQ(rows.size(), 2u);
  EXPECT_GE(rows[1], 140);  // 15 s at 10 Hz
  EXPECT_GE(rows[2], 140);
  EXPECT_EQ(estimated.size(), 1u);  // part 2 has no interception in the recording
  EXPECT_GE(estimated[1], 39);      // 2 .. 6 s at the scene's 10 Hz
  // a static run (no tracked part) has nothing to plot; a missing recording neither
  RunSummary st = s;
  for (auto& p : st.parts) p.peak_tool_speed_mps = -1;
  EXPECT_FALSE(write_tracking_traces(dir / "run.mcap", st, dir / "none.csv", warning));
  EXPECT_FALSE(write_tracking_traces(dir / "missing.mcap", s, dir / "none.csv", warning));
  std::filesystem::remove_all(dir);
}

TEST(Report, ATrackingRunShowsItsSettingsTrackingPlotAndGraspChecks) {
  const auto dir = test::scratch_dir("report_tracking_html");
  write_tracking_recording(dir / "run.mcap");
  ReportInputs in;
  in.out_dir = dir;
  in.recording = dir / "run.mcap";
  const auto warnings = write_report(tracking_summary(), in);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("rendezvous"), std::string::npos);
  EXPECT_NE(html.find("0.100 m/s"), std::string::npos);  // belt speed
  EXPECT_NE(html.find("1.40"), std::string::npos);       // the cap
  EXPECT_NE(html.find("skewed_cw, correct"), std::string::npos);
  EXPECT_NE(html.find("tracking.png"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "tracking.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "tracking.png"), 10000u);
  EXPECT_NE(html.find("estimate.png"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "estimate.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "estimate.png"), 10000u);
  std::filesystem::remove_all(dir);
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

TEST(TrackingPlot, DrawsTheSuccessAgainstTheRatioOfEveryResultsFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("tp_tplot_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // the shape `trackpick eval tracking` writes (OUT/results.json); the second file has no cap
  // (measured ratio)
  write_text(dir / "a.json",
             R"({"mode":"eye-to-hand","faults":"none","results":[
               {"strategy":"rendezvous","belt_speed_mps":0.1,"velocity_ratio":1.41,"velocity_ratio_cap":1.4,"success_rate":0.98,"parts":50},
               {"strategy":"thesis","belt_speed_mps":0.1,"velocity_ratio":1.2,"velocity_ratio_cap":1.2,"success_rate":0.1,"parts":50}]})");
  write_text(dir / "b.json",
             R"({"mode":"eye-in-hand","faults":"drop=0.3","results":[
               {"strategy":"rendezvous","belt_speed_mps":0.05,"velocity_ratio":3.0,"velocity_ratio_cap":0,"success_rate":1.0,"parts":5}]})");
  write_tracking_plot({dir / "a.json", dir / "b.json"}, dir / "ratio.svg");
  const std::string svg = slurp(dir / "ratio.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("velocity ratio"), std::string::npos);  // the axis label is text in the SVG
  EXPECT_FALSE(std::filesystem::exists(dir / ".tmp.ratio.svg"));
  std::filesystem::remove_all(dir);
}

TEST(TrackingPlot, RefusesABadResultsFileByNameAndLeavesTheOldPlot) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("tp_tplot_bad_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  write_text(dir / "ratio.svg", "old");
  write_text(dir / "broken.json", R"({"mode":"eye-to-hand","results":[{"belt_speed_mps":0.1}]})");
  try {
    write_tracking_plot({dir / "broken.json"}, dir / "ratio.svg");
    FAIL() << "a result without its numbers was plotted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(write_tracking_plot({dir / "missing.json"}, dir / "ratio.svg"), Error);
  EXPECT_THROW(write_tracking_plot({}, dir / "ratio.svg"), Error);
  EXPECT_EQ(slurp(dir / "ratio.svg"), "old");
  EXPECT_FALSE(std::filesystem::exists(dir / ".tmp.ratio.svg"));
  std::filesystem::remove_all(dir);
}

TEST(SweepReport, ListsEveryPointWithItsFiguresAndRunAndRefusesABadFileByName) {
  const auto dir = test::scratch_dir("sweep_report");
  write_text(dir / "results.json",
             R"({"mode":"eye-to-hand","strategies":["rendezvous","thesis"],"seed":1,"parts":50,
               "faults":"none","complete":true,"results":[
               {"strategy":"rendezvous","belt_speed_mps":0.1,"velocity_ratio":1.41,"velocity_ratio_cap":1.4,
                "success_rate":0.98,"mean_cycle_s":12.49,"parts":50,"placed_correct":49,"safety_stops":0,
                "collisions":0,"part_contacts":0,"failures":{"unreachable":1},"run":"rendezvous_0.100_cap1.40"},
               {"strategy":"th<e>sis","belt_speed_mps":0.1,"velocity_ratio":1.21,"velocity_ratio_cap":0,
                "success_rate":0.78,"mean_cycle_s":21.2,"parts":50,"placed_correct":39,"safety_stops":1,
                "collisions":2,"part_contacts":3,"failures":{"window_too_short":8,"unreachable":3}}]})");
  write_sweep_report(dir / "results.json", dir / "report.html", "ratio.svg");
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("eye-to-hand"), std::string::npos);
  EXPECT_NE(html.find("49/50"), std::string::npos);
  EXPECT_NE(html.find("98.0 %"), std::string::npos);
  EXPECT_NE(html.find("12.49"), std::string::npos);
  EXPECT_NE(html.find("1 unreachable"), std::string::npos);
  EXPECT_NE(html.find("rendezvous_0.100_cap1.40/summary.json"), std::string::npos);
  EXPECT_NE(html.find("39/50"), std::string::npos);
  EXPECT_NE(html.find(">none<"), std::string::npos);  // no cap
  EXPECT_NE(html.find("8 window_too_short"), std::string::npos);
  EXPECT_NE(html.find("th&lt;e&gt;sis"), std::string::npos);
  EXPECT_NE(html.find("ratio.svg"), std::string::npos);
  // a point without a field: refused with the file, the point and the field; the report stays
  write_text(dir / "bad.json", R"({"mode":"eye-to-hand","results":[{"strategy":"rendezvous"}]})");
  try {
    write_sweep_report(dir / "bad.json", dir / "report.html", "");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find("results[0]"), std::string::npos) << m;
  }
  EXPECT_EQ(slurp(dir / "report.html"), html);
  write_text(dir / "broken.json", "{\"results\": [");
  EXPECT_THROW(write_sweep_report(dir / "broken.json", dir / "report.html", ""), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace trackpick::cell
