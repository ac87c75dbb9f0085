#include "command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "trackpick/common/error.hpp"

namespace trackpick::app {

namespace {
struct Entry {
  int order;
  std::function<void(CLI::App&)> add;
};
std::vector<Entry>& registry() {
  static std::vector<Entry> r;
  return r;
}
}  // namespace

CommandRegistrar::CommandRegistrar(int order, std::function<void(CLI::App&)> add) {
  registry().push_back({order, std::move(add)});
}

void add_all_commands(CLI::App& root) {
  auto& r = registry();
  std::stable_sort(r.begin(), r.end(),
                   [](const Entry& a, const Entry& b) { return a.order < b.order; });
  for (auto& e : r) e.add(root);
}

CLI::App* group(CLI::App& root, const std::string& name, const std::string& help) {
  for (CLI::App* s : root.get_subcommands([&](CLI::App* a) { return a->get_name() == name; }))
    return s;
  CLI::App* s = root.add_subcommand(name, help);
  s->require_subcommand(1);
  return s;
}

std::vector<std::string> split_list(const std::string& text, const std::string& option) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = text.find(',', begin);
    std::string item =
        text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b == std::string::npos) throw Error(option + ": empty item in '" + text + "'");
    out.push_back(item.substr(b, e - b + 1));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return out;
}

std::vector<double> parse_number_list(const std::string& text, const std::string& option, double lo,
                                      double hi, const std::string& unit, const double* also) {
  std::vector<double> out;
  for (const std::string& item : split_list(text, option)) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    const bool number = end != item.c_str() && *end == '\0';
    if (!number || !((v > lo && v <= hi) || (also && v == *also)))
      throw Error(fmt::format("{}: '{}' is not in ({:g}, {:g}]{}{}", option, item, lo, hi,
                              unit.empty() ? "" : " " + unit,
                              also ? fmt::format(" (or {:g})", *also) : std::string()));
    out.push_back(v);
  }
  return out;
}

double tested_belt_speed(bool eye_in_hand) { return eye_in_hand ? 0.05 : 0.10; }

void configure_app(CLI::App& app) {
  app.description("trackpick - conveyor tracking and on-the-fly grasping of 3D industrial parts");
  app.require_subcommand(1);
  app.add_option_function<std::string>(
         "--data-dir",
         [](const std::string& dir) {
           if (!std::filesystem::is_directory(dir))
             throw Error("--data-dir " + dir + ": not a folder");
           ::setenv("TRACKPICK_DATA", dir.c_str(), 1);
         },
         "data folder (cell.yaml, robot/, parts/, grasps.yaml, verifier/); default: "
         "$TRACKPICK_DATA, else share/trackpick/data beside the executable")
      ->type_name("DIR");
  app.footer(
      "Examples:\n"
      "  trackpick run --scenario static --parts 10 --seed 1 --out runs/demo\n"
      "  trackpick run --scenario eye-to-hand --parts 5 --out runs/e2h\n"
      "  trackpick COMMAND --help\n"
      "Conventions: lengths in m, angles in deg (rotations as rotation vectors), --config is the "
      "cell file, --seed a random seed, --out a folder.");
  add_all_commands(app);
}

void renamed_option(CLI::App* cmd, const std::string& old_name, const std::string& now) {
  cmd->add_option_function<std::vector<std::string>>(
         old_name,
         [old_name, now](const std::vector<std::string>&) {
           throw Error(old_name + " is now " + now + " (see trackpick " + "--help)");
         },
         "")
      ->expected(0, 64)
      ->group("");
}

int& exit_code() {
  static int code = 0;
  return code;
}

}  // namespace trackpick::app
