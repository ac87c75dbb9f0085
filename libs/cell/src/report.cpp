#include "trackpick/cell/report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "trackpick/common/error.hpp"
#include "trackpick/common/install_dirs.hpp"
#include "trackpick/control/logger.hpp"

namespace trackpick::cell {

std::string report_script_path() {
  if (const char* env = std::getenv("TRACKPICK_REPORT_SCRIPT"); env && *env) return env;
  const std::string dir = find_share_dir("report");
  return dir.empty() ? std::string() : (std::filesystem::path(dir) / "plots.py").string();
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

// Debian's python3 (with python3-matplotlib from scripts/packages.txt), not whichever python3
// comes first in PATH (pyenv and venvs lack matplotlib); TRACKPICK_PYTHON overrides
std::string python_interpreter() {
  if (const char* env = std::getenv("TRACKPICK_PYTHON"); env && *env) return env;
  if (std::filesystem::exists("/usr/bin/python3")) return "/usr/bin/python3";
  return "python3";
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

// one cycle of the control log, decimated to 100 Hz: t, q, qd, tool speed
bool write_trace(const std::filesystem::path& log, double t0, double t1,
                 const std::filesystem::path& csv, std::string& warning) {
  std::ofstream out(csv);
  if (!out) {
    warning = "cannot write " + csv.string();
    return false;
  }
  out << "t_s";
  for (int j = 0; j < 7; ++j) out << ",q" << j;
  for (int j = 0; j < 7; ++j) out << ",qd" << j;
  out << ",tool_speed_mps\n";
  if (log.empty() || t0 < 0) return true;
  try {
    bool have_prev = false;
    double prev_t = 0, prev_p[3] = {};
    std::int64_t next_ns = static_cast<std::int64_t>(t0 * 1e9);
    const auto end_ns = static_cast<std::int64_t>(t1 * 1e9);
    const auto info = control::read_log(log.string(), [&](const unsigned char* bytes) {
      const control::LogRecord r = control::decode_record(bytes);
      if (r.t_ns < next_ns || r.t_ns > end_ns) return;
      next_ns = r.t_ns + 10'000'000;
      const double t = static_cast<double>(r.t_ns) * 1e-9;
      double speed = 0;
      if (have_prev && t > prev_t) {
        const double dx = r.tool_pose[0] - prev_p[0], dy = r.tool_pose[1] - prev_p[1],
                     dz = r.tool_pose[2] - prev_p[2];
        speed = std::sqrt(dx * dx + dy * dy + dz * dz) / (t - prev_t);
      }
      prev_t = t;
      for (int k = 0; k < 3; ++k) prev_p[k] = r.tool_pose[k];
      have_prev = true;
      out << fmt::format("{:.3f}", t);
      for (int j = 0; j < 7; ++j) out << fmt::format(",{:.5f}", r.q[j]);
      for (int j = 0; j < 7; ++j) out << fmt::format(",{:.5f}", r.qd[j]);
      out << fmt::format(",{:.5f}\n", speed);
    });
    if (info.dof != 7) warning = fmt::format("control log has {} joints, plots expect 7", info.dof);
  } catch (const std::exception& e) {
    warning = std::string("control log not plotted: ") + e.what();
    return false;
  }
  return true;
}

}  // namespace

namespace {

// a plot script of the report folder drawing `inputs` into `out` (the format by its suffix):
// drawn beside its name and renamed into place; a failure names the script's last line
void run_plot_script(const char* script_name, const char* what,
                     const std::vector<std::filesystem::path>& inputs,
                     const std::filesystem::path& out) {
  const std::filesystem::path script =
      std::filesystem::path(report_script_path()).parent_path() / script_name;
  if (!std::filesystem::exists(script))
    throw Error(fmt::format("{}: script not found ({})", what, script.string()));
  const std::filesystem::path tmp = out.parent_path() / (".tmp." + out.filename().string());
  const std::filesystem::path log = out.parent_path() / (out.stem().string() + ".plot.log");
  std::string cmd = fmt::format("{} {} {}", shell_quote(python_interpreter()),
                                shell_quote(script.string()), shell_quote(tmp.string()));
  for (const auto& j : inputs) cmd += fmt::format(" {}", shell_quote(j.string()));
  cmd += fmt::format(" 2>{}", shell_quote(log.string()));
  const int rc = std::system(cmd.c_str());
  std::error_code ec;
  if (rc != 0 || !std::filesystem::exists(tmp)) {
    std::filesystem::remove(tmp, ec);
    std::string why;
    {
      std::ifstream in(log);
      std::getline(in, why, '\0');
    }
    while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
    if (const auto nl = why.rfind('\n'); nl != std::string::npos)
      why = why.substr(nl + 1);  // the last line says why
    throw Error(fmt::format("{}: {} failed{} (log {})", what, script.filename().string(),
                            why.empty() ? "" : ": " + why, log.string()));
  }
  std::filesystem::rename(tmp, out, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(fmt::format("{}: cannot write {}", what, out.string()));
  }
  std::filesystem::remove(log, ec);
}

}  // namespace

void write_tracking_plot(const std::vector<std::filesystem::path>& results_json,
                         const std::filesystem::path& out) {
  if (results_json.empty()) throw Error("tracking plot: no results file given");
  run_plot_script("tracking_plot.py", "tracking plot", results_json, out);
}

void write_throughput_plot(const std::filesystem::path& results_json,
                           const std::filesystem::path& out) {
  run_plot_script("throughput_plot.py", "throughput plot", {results_json}, out);
}

void write_soak_plot(const std::filesystem::path& soak_json, const std::filesystem::path& out) {
  run_plot_script("soak_plot.py", "soak plot", {soak_json}, out);
}

namespace {

// what plots.py made
struct Plots {
  bool any = false, cycle = false, tracks = false, estimates = false, states = false;
};

// every part's state changes (the part registry's timeline in its record), a line each; false
// when no part has one
bool write_states(const RunSummary& s, const std::filesystem::path& path) {
  std::ofstream out(path);
  out << "index,state,t_s,outcome\n";
  bool any = false;
  for (const auto& p : s.parts)
    for (const PartTransition& x : p.states) {
      out << p.index << ',' << to_string(x.state) << ',' << fmt::format("{:.3f}", x.t_s) << ','
          << to_string(p.outcome) << '\n';
      any = true;
    }
  return any && static_cast<bool>(out);
}

// the speed limits the tool-speed plot draws: the arm's, and the tracking cap when one was set
std::string limit_args(const RunSummary& s) {
  std::string a = " --limit " + shell_quote("0.5:tool speed limit 0.5 m/s (table 4-1)");
  if (s.velocity_ratio_cap > 0 && s.belt_speed_mps > 0) {
    const double v = s.velocity_ratio_cap * s.belt_speed_mps;
    a += " --limit " + shell_quote(fmt::format("{:.4f}:tracking cap {:.2f} x belt {:.3f} m/s = "
                                               "{:.3f} m/s",
                                               v, s.velocity_ratio_cap, s.belt_speed_mps, v));
  }
  return a;
}

Plots make_plots(const RunSummary& s, const ReportInputs& in, std::vector<std::string>& warnings) {
  const auto& dir = in.out_dir;
  std::string w;
  const bool trace_ok =
      write_trace(in.control_log, in.cycle_t0_s, in.cycle_t1_s, dir / "cycle_trace.csv", w);
  if (!w.empty()) warnings.push_back(w);
  {
    std::ofstream cyc(dir / "cycles.csv");
    cyc << "index,type,outcome,cycle_s\n";
    for (const auto& p : s.parts)
      cyc << p.index << ',' << (p.true_type.empty() ? p.recognized_type : p.true_type) << ','
          << to_string(p.outcome) << ',' << fmt::format("{:.3f}", p.cycle_s) << '\n';
  }
  const bool states = write_states(s, dir / "states.csv");
  w.clear();
  const bool tracks = write_tracking_traces(in.recording, s, dir / "tracks.csv", w);
  if (!w.empty()) warnings.push_back(w);
  Plots made;
  const std::string script = report_script_path();
  if (script.empty() || !std::filesystem::exists(script)) {
    warnings.push_back("plot script not found (" + script + "); report without plots");
    return made;
  }
  if (!trace_ok) return made;
  std::string cmd = shell_quote(python_interpreter()) + " " + shell_quote(script) + " " +
                    shell_quote((dir / "cycle_trace.csv").string()) + " " +
                    shell_quote((dir / "cycles.csv").string()) + " " + shell_quote(dir.string()) +
                    limit_args(s);
  if (tracks) cmd += " --tracks " + shell_quote((dir / "tracks.csv").string());
  if (states) cmd += " --states " + shell_quote((dir / "states.csv").string());
  cmd += " 2>" + shell_quote((dir / "plots.log").string());
  if (std::system(cmd.c_str()) != 0) {
    warnings.push_back("python3 with matplotlib failed (see " + (dir / "plots.log").string() +
                       "); report without plots");
    return made;
  }
  made.any = true;
  made.cycle = in.cycle_t0_s >= 0 && !in.control_log.empty();
  made.tracks = tracks && std::filesystem::exists(dir / "tracking.png");
  made.estimates = tracks && std::filesystem::exists(dir / "estimate.png");
  made.states = states && std::filesystem::exists(dir / "states.png");
  return made;
}

void html_counts(std::ostringstream& h, const RunSummary& s) {
  h << "<table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    h << "<tr><th>" << k << "</th><td>" << v << "</td></tr>\n";
  };
  row("parts requested", std::to_string(s.parts_requested));
  row("parts fed", std::to_string(s.parts_fed));
  row("parts picked", std::to_string(s.parts_picked));
  row("placed on the correct platform", std::to_string(s.parts_placed_correct));
  row("placed on the wrong platform", std::to_string(s.parts_placed_wrong));
  row("missed / let pass", std::to_string(s.parts_missed));
  row("dropped", std::to_string(s.parts_dropped));
  row("grasp retries", std::to_string(s.grasp_retries));
  row("recognition retries", std::to_string(s.recognition_retries));
  row("safety stops", std::to_string(s.safety_stops));
  row("collisions", std::to_string(s.collisions));
  row("unplanned part contacts", std::to_string(s.part_contacts));
  row("mean cycle time", fmt::format("{:.2f} s", s.mean_cycle_s));
  row("parts per minute (placed correctly, first arrival to last outcome)",
      fmt::format("{:.2f}", s.parts_per_minute));
  row("belt stops", std::to_string(s.belt_stops));
  row("cell time / wall time", fmt::format("{:.1f} s / {:.1f} s", s.sim_time_s, s.wall_time_s));
  row("grasp checks (correct / skewed / corrected)",
      fmt::format("{} / {} / {}", s.verified_correct, s.verified_skewed, s.corrected));
  h << "</table>\n";
}

// how the run was set up: what a reader needs to reproduce or compare it
void html_settings(std::ostringstream& h, const RunSummary& s) {
  h << "<h2>Settings</h2><table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    h << "<tr><th>" << k << "</th><td class=\"l\">" << html_escape(v) << "</td></tr>\n";
  };
  row("scenario", to_string(s.scenario));
  row("seed", std::to_string(s.seed));
  if (!s.strategy.empty()) {
    row("interception strategy", s.strategy);
    row("belt speed", fmt::format("{:.3f} m/s", s.belt_speed_mps));
    row("velocity ratio cap",
        s.velocity_ratio_cap > 0 ? fmt::format("{:.2f}", s.velocity_ratio_cap) : "none");
    row("velocity ratio measured", fmt::format("{:.2f}", s.velocity_ratio));
  }
  row("faults", s.faults.spec);
  h << "</table>\n";
}

void html_parts(std::ostringstream& h, const RunSummary& s) {
  h << "<h2>Parts</h2>\n<table><tr><th>#</th><th>type</th><th>recognized</th><th>pose</"
       "th><th>confidence</th>"
       "<th>t err [mm]</th><th>R err [°]</th><th>attempts "
       "(rec/grasp)</th><th>grasp check</th><th>outcome</th><th>cycle [s]</th><th>failure</th></"
       "tr>\n";
  for (const auto& p : s.parts) {
    const bool ok = p.outcome == PartOutcome::placed_correct;
    h << "<tr><td>" << p.index << "</td><td class=\"l\">" << html_escape(p.true_type)
      << "</td><td class=\"l\">" << html_escape(p.recognized_type) << "</td><td>" << p.stable_pose
      << "</td><td>" << fmt::format("{:.2f}", p.confidence) << "</td><td>"
      << (p.translation_error_mm < 0 ? std::string("–")
                                     : fmt::format("{:.2f}", p.translation_error_mm))
      << "</td><td>"
      << (p.rotation_error_deg < 0 ? std::string("–") : fmt::format("{:.2f}", p.rotation_error_deg))
      << "</td><td>" << p.recognition_attempts << " / " << p.grasp_attempts
      << "</td><td class=\"l\">" << (p.verification.empty() ? "–" : html_escape(p.verification))
      << (p.corrected ? " (corrected)" : "") << "</td><td class=\"l" << (ok ? "" : " bad") << "\">"
      << to_string(p.outcome) << "</td><td>" << fmt::format("{:.2f}", p.cycle_s)
      << "</td><td class=\"l\">" << html_escape(p.failure) << "</td></tr>\n";
  }
  h << "</table>\n";
}

}  // namespace

std::vector<std::string> write_report(const RunSummary& s, const ReportInputs& in) {
  std::vector<std::string> warnings;
  const Plots plots = make_plots(s, in, warnings);
  std::ostringstream h;
  h << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>trackpick run</title>\n"
       "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px "
       "8px;text-align:right}"
       "th{background:#eee}td.l{text-align:left}.bad{color:#b00}</style></head><body>\n";
  h << "<h1>trackpick run — " << to_string(s.scenario) << " scenario, seed " << s.seed << "</h1>\n";
  if (s.interrupted)
    h << "<p class=\"bad\">Interrupted: " << html_escape(s.stop_reason)
      << " — the figures cover what was done.</p>\n";
  html_counts(h, s);
  html_settings(h, s);
  if (!s.failures.empty()) {
    h << "<h2>Failures</h2><table><tr><th>cause</th><th>count</th></tr>\n";
    for (const auto& [cause, n] : s.failures)
      h << "<tr><td class=\"l\">" << html_escape(to_string(cause)) << "</td><td>" << n
        << "</td></tr>\n";
    h << "</table>\n";
  }
  if (!in.overlay_png.empty()) {
    h << "<h2>Recognition (Kinect frame, recognized models overlaid; cf. thesis Fig. "
         "7.4)</h2>\n<img src=\""
      << html_escape(in.overlay_png) << "\" width=\"640\">\n";
  }
  if (plots.tracks)
    h << "<h2>Tracking (each tracked part's true path against the tool, from the recording)</h2>\n"
         "<img src=\"tracking.png\">\n";
  if (plots.estimates)
    h << "<h2>The filter's estimate against the truth (each tracked part, its interception's "
         "phases shaded)</h2>\n<img src=\"estimate.png\">\n";
  if (plots.cycle)
    h << "<h2>One cycle (from the control log)</h2>\n<img src=\"joints.png\"><br><img "
         "src=\"tool_speed.png\">\n";
  if (plots.any) h << "<h2>Cycle times</h2>\n<img src=\"cycles.png\">\n";
  if (plots.states)
    h << "<h2>Part states (each part's way through the cell, from the part registry)</h2>\n"
         "<img src=\"states.png\">\n";
  if (!in.video.empty())
    h << "<p>Overview video: <a href=\"" << html_escape(in.video) << "\">" << html_escape(in.video)
      << "</a></p>\n";
  html_parts(h, s);
  h << "<p>Files: <a href=\"summary.json\">summary.json</a>, control log "
       "<code>control.tplog</code> "
       "(<code>trackpick log to-csv</code> converts it)"
    << (in.recording.empty() ? "" : ", recording <code>run.mcap</code> (Foxglove, MCAP)")
    << ".</p>\n</body></html>\n";

  const auto path = in.out_dir / "report.html";
  const auto tmp = in.out_dir / "report.html.tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw Error("cannot write " + tmp.string());
    out << h.str();
    if (!out) throw Error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error("cannot write " + path.string() + ": " + ec.message());
  return warnings;
}

}  // namespace trackpick::cell
