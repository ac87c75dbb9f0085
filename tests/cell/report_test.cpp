#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "trackpick/cell/report.hpp"

namespace trackpick::cell {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Report, HtmlListsEveryPartAndThePlotsExist) {
  const auto dir = std::filesystem::temp_directory_path() / ("tp_report_" + std::to_string(::getpid()));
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

}  // namespace
}  // namespace trackpick::cell
