#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "trackpick/cell/report.hpp"
#include "trackpick/common/error.hpp"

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
    s.parts.push_back(p);
  }
  finalize_counts(s);
  ReportInputs in;
  in.out_dir = dir;
  const auto warnings = write_report(s, in);
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("bracket&lt;&amp;&gt;"), std::string::npos);
  EXPECT_NE(html.find("recognition: unknown"), std::string::npos);
  EXPECT_NE(html.find("placed_correct"), std::string::npos);
  // the plots come from matplotlib (a Debian package the setup installs)
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  EXPECT_TRUE(std::filesystem::exists(dir / "cycles.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "cycles.png"), 1000u);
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

}  // namespace
}  // namespace trackpick::cell
