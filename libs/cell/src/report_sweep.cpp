// The report of a `trackpick eval tracking` sweep (report.hpp): its settings and a row per point
// from OUT/results.json, with the success plot beside it.
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "trackpick/cell/report.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::cell {
namespace {

using nlohmann::json;

// a field of a point, or the error naming the file, the point and the field
const json& field(const json& point, const char* name, const std::filesystem::path& file,
                  std::size_t k) {
  if (!point.is_object() || !point.contains(name))
    throw Error(fmt::format("{}: results[{}] has no \"{}\"", file.string(), k, name));
  return point.at(name);
}

double number(const json& point, const char* name, const std::filesystem::path& file,
              std::size_t k) {
  const json& v = field(point, name, file, k);
  if (!v.is_number())
    throw Error(fmt::format("{}: results[{}].{} is not a number", file.string(), k, name));
  return v.get<double>();
}

std::string misses(const json& failures) {
  std::string out;
  if (!failures.is_object()) return out;
  for (const auto& [cause, n] : failures.items()) {
    if (!out.empty()) out += ", ";
    out += fmt::format("{} {}", n.is_number() ? n.get<int>() : 0, cause);
  }
  return out.empty() ? "—" : out;
}

void point_row(std::ostringstream& h, const json& p, const std::filesystem::path& file,
               std::size_t k) {
  const double cap = number(p, "velocity_ratio_cap", file, k);
  const int parts = static_cast<int>(number(p, "parts", file, k));
  const int placed = static_cast<int>(number(p, "placed_correct", file, k));
  const json& strategy = field(p, "strategy", file, k);
  h << "<tr><td class=\"l\">"
    << html_escape(strategy.is_string() ? strategy.get<std::string>() : "") << "</td><td>"
    << fmt::format("{:.3f}", number(p, "belt_speed_mps", file, k)) << "</td><td>"
    << (cap > 0 ? fmt::format("{:.2f}", cap) : std::string("none")) << "</td><td>"
    << fmt::format("{:.2f}", number(p, "velocity_ratio", file, k)) << "</td><td>" << placed << "/"
    << parts << "</td><td>" << fmt::format("{:.1f} %", 100.0 * number(p, "success_rate", file, k))
    << "</td><td>" << fmt::format("{:.2f}", number(p, "mean_cycle_s", file, k)) << "</td><td>"
    << static_cast<int>(number(p, "safety_stops", file, k)) << "</td><td>"
    << static_cast<int>(number(p, "collisions", file, k)) << "</td><td>"
    << static_cast<int>(number(p, "part_contacts", file, k)) << "</td><td class=\"l\">"
    << html_escape(misses(p.value("failures", json::object()))) << "</td><td class=\"l\">";
  if (p.contains("run") && p.at("run").is_string()) {
    const std::string run = html_escape(p.at("run").get<std::string>());
    h << "<a href=\"" << run << "/summary.json\">" << run << "</a>";
  }
  h << "</td></tr>\n";
}

}  // namespace

void write_sweep_report(const std::filesystem::path& results_json,
                        const std::filesystem::path& html, const std::string& plot) {
  json doc;
  {
    std::ifstream in(results_json);
    if (!in) throw Error("cannot read " + results_json.string());
    try {
      doc = json::parse(in);
    } catch (const json::exception& e) {
      throw Error(fmt::format("{}: not JSON ({})", results_json.string(), e.what()));
    }
  }
  if (!doc.is_object() || !doc.contains("results") || !doc.at("results").is_array())
    throw Error(results_json.string() + ": no \"results\" array");
  const auto text = [&](const char* k) {
    return doc.contains(k) ? html_escape(doc.at(k).is_string() ? doc.at(k).get<std::string>()
                                                               : doc.at(k).dump())
                           : std::string("—");
  };
  std::ostringstream h;
  h << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>trackpick eval "
       "tracking</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em "
       "auto;color:#222}table{border-collapse:collapse}td,th{border:1px solid "
       "#ccc;padding:3px 8px;text-align:right}th{background:#eee}td.l{text-align:left}</style>"
       "</head><body>\n";
  h << "<h1>trackpick eval tracking — " << text("mode") << "</h1>\n<table>\n"
    << "<tr><th>strategies</th><td class=\"l\">" << text("strategies") << "</td></tr>\n"
    << "<tr><th>parts per point</th><td class=\"l\">" << text("parts") << "</td></tr>\n"
    << "<tr><th>seed</th><td class=\"l\">" << text("seed") << "</td></tr>\n"
    << "<tr><th>faults</th><td class=\"l\">" << text("faults") << "</td></tr>\n"
    << "<tr><th>complete</th><td class=\"l\">" << text("complete") << "</td></tr>\n</table>\n";
  h << "<h2>Points</h2>\n<table>\n<tr><th>strategy</th><th>belt m/s</th><th>cap</th><th>measured "
       "ratio</th><th>placed</th><th>success</th><th>mean cycle s</th><th>safety "
       "stops</th><th>collisions</th><th>part contacts</th><th>misses</th><th>run</th></tr>\n";
  const json& results = doc.at("results");
  for (std::size_t k = 0; k < results.size(); ++k) point_row(h, results[k], results_json, k);
  h << "</table>\n";
  if (!plot.empty())
    h << "<h2>Success against the measured velocity ratio</h2>\n<img src=\"" << html_escape(plot)
      << "\">\n";
  h << "<p>Results: <a href=\"" << html_escape(results_json.filename().string()) << "\">"
    << html_escape(results_json.filename().string()) << "</a>.</p>\n</body></html>\n";
  const std::filesystem::path tmp = html.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << h.str();
    if (!out) throw Error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, html);
}

}  // namespace trackpick::cell
