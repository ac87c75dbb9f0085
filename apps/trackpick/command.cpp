#include "command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>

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

int& exit_code() {
  static int code = 0;
  return code;
}

}  // namespace trackpick::app
