// The CLI's conventions (docs/cli.md), checked on the command tree `trackpick` builds: every
// command has examples; --config is the cell file and nothing else names one; --seed is an integer
// random seed; --out is a folder; angles are in degrees; help texts cite no issue or section.
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "command.hpp"

namespace {

struct Leaf {
  std::string path;  // "eval tracking"
  const CLI::App* app;
};

void collect(const CLI::App* app, const std::string& path, std::vector<Leaf>& out) {
  const auto subs = app->get_subcommands([](const CLI::App*) { return true; });
  if (subs.empty() && !path.empty()) out.push_back({path, app});
  for (const CLI::App* s : subs)
    collect(s, path.empty() ? s->get_name() : path + " " + s->get_name(), out);
}

class CliConventions : public ::testing::Test {
 protected:
  static CLI::App& root() {
    static CLI::App app;
    static bool built = false;
    if (!built) {
      trackpick::app::configure_app(app);
      built = true;
    }
    return app;
  }
  static std::vector<Leaf> leaves() {
    std::vector<Leaf> out;
    collect(&root(), "", out);
    return out;
  }
  static std::vector<const CLI::Option*> options(const CLI::App* app) {
    std::vector<const CLI::Option*> out;
    // the hidden options are old spellings that only fail with the new name
    for (const CLI::Option* o : app->get_options())
      if (o != app->get_help_ptr() && o != app->get_help_all_ptr() && !o->get_group().empty())
        out.push_back(o);
    return out;
  }
  static bool has_long_name(const CLI::Option* o, const std::string& name) {
    for (const auto& n : o->get_lnames())
      if (n == name) return true;
    return false;
  }
};

TEST_F(CliConventions, TheTreeHasTheDocumentedCommands) {
  std::vector<std::string> paths;
  for (const auto& l : leaves()) paths.push_back(l.path);
  for (const char* expected : {"run", "eval tracking", "eval recognition", "eval verifier", "ik",
                               "move", "teach", "sim snapshot", "build-db", "recognize",
                               "calibrate extrinsics", "train-verifier", "version"})
    EXPECT_NE(std::find(paths.begin(), paths.end(), expected), paths.end()) << expected;
  EXPECT_GE(paths.size(), 25u);
}

TEST_F(CliConventions, EveryCommandHasExamplesThatCallIt) {
  for (const auto& l : leaves()) {
    const std::string footer = l.app->get_footer();
    EXPECT_NE(footer.find("Examples:"), std::string::npos) << l.path << ": no examples";
    EXPECT_NE(footer.find("trackpick " + l.path), std::string::npos)
        << l.path << ": no example runs 'trackpick " << l.path << "'";
  }
}

TEST_F(CliConventions, TheCellFileIsConfigEverywhere) {
  for (const auto& l : leaves())
    for (const CLI::Option* o : options(l.app)) {
      const std::string d = o->get_description();
      const bool names_cell_file = d.find("cell file") != std::string::npos;
      if (has_long_name(o, "config"))
        EXPECT_TRUE(names_cell_file) << l.path << " --config: '" << d << "' is not the cell file";
      else
        EXPECT_FALSE(names_cell_file && d.rfind("cell file", 0) == 0)
            << l.path << " " << o->get_name() << " takes the cell file: call it --config";
      EXPECT_FALSE(has_long_name(o, "cell")) << l.path << ": --cell is --config";
    }
}

TEST_F(CliConventions, SeedIsAnIntegerRandomSeed) {
  int seeds = 0;
  for (const auto& l : leaves())
    for (const CLI::Option* o : options(l.app))
      if (has_long_name(o, "seed")) {
        ++seeds;
        const std::string t = o->get_type_name();
        EXPECT_TRUE(t.rfind("UINT", 0) == 0 || t.rfind("INT", 0) == 0)
            << l.path << " --seed is " << t;
        EXPECT_EQ(o->get_items_expected_max(), 1) << l.path << " --seed takes one number";
      }
  EXPECT_GE(seeds, 10);
}

TEST_F(CliConventions, OutIsAFolder) {
  int outs = 0;
  for (const auto& l : leaves())
    for (const CLI::Option* o : options(l.app))
      if (has_long_name(o, "out")) {
        ++outs;
        EXPECT_NE(o->get_description().find("folder"), std::string::npos)
            << l.path << " --out: '" << o->get_description() << "' is not a folder";
      }
  EXPECT_GE(outs, 12);
}

TEST_F(CliConventions, AnglesAreInDegreesAndHelpCitesNoIssueOrSection) {
  const std::regex radians(R"(\[rad|rad\]|rad/)");
  const std::regex citation(R"(#[0-9]|§|\bissue\b)");
  for (const auto& l : leaves()) {
    EXPECT_FALSE(std::regex_search(l.app->get_description(), citation)) << l.path;
    for (const CLI::Option* o : options(l.app)) {
      const std::string d = o->get_description();
      EXPECT_FALSE(d.empty()) << l.path << " " << o->get_name() << ": no help text";
      EXPECT_FALSE(std::regex_search(d, radians))
          << l.path << " " << o->get_name() << ": '" << d << "' takes radians";
      EXPECT_FALSE(std::regex_search(d, citation))
          << l.path << " " << o->get_name() << ": '" << d << "' cites an issue or section";
    }
  }
}

TEST_F(CliConventions, TheTrackingCommandsShareTheirOptionNames) {
  const CLI::App* run = root().get_subcommand("run");
  const CLI::App* eval = root().get_subcommand("eval")->get_subcommand("tracking");
  for (const char* name :
       {"--scenario", "--strategy", "--parts", "--seed", "--config", "--out", "--faults"}) {
    EXPECT_NE(run->get_option_no_throw(name), nullptr) << "run " << name;
    EXPECT_NE(eval->get_option_no_throw(name), nullptr) << "eval tracking " << name;
  }
  // the sweep's lists are the plurals of run's single values
  EXPECT_NE(run->get_option_no_throw("--belt-speed"), nullptr);
  EXPECT_NE(eval->get_option_no_throw("--belt-speeds"), nullptr);
  EXPECT_NE(run->get_option_no_throw("--velocity-ratio"), nullptr);
  EXPECT_NE(eval->get_option_no_throw("--velocity-ratios"), nullptr);
  // --mode only survives as a hidden old spelling
  const CLI::Option* mode = eval->get_option_no_throw("--mode");
  EXPECT_TRUE(mode == nullptr || mode->get_group().empty());
}

TEST_F(CliConventions, AnOldSpellingFailsNamingTheNewOne) {
  CLI::App app;
  trackpick::app::configure_app(app);
  try {
    // reversed argv of `eval tracking --parts 0 --mode eye-to-hand`
    app.parse(
        std::vector<std::string>{"eye-to-hand", "--mode", "0", "--parts", "tracking", "eval"});
    ADD_FAILURE() << "--mode was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("--mode is now --scenario"), std::string::npos)
        << e.what();
  }
}

TEST_F(CliConventions, TheDataFolderIsAGlobalOption) {
  EXPECT_NE(root().get_option_no_throw("--data-dir"), nullptr);
}

}  // namespace
