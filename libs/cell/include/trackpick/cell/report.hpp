#pragma once
/// @file The run report: `report.html` with the summary, plots made by matplotlib
/// (libs/cell/report/plots.py: joints and tool speed of one cycle from the control log, cycle
/// time per part, and for the tracking scenarios each tracked part's path against the tool's,
/// from the run's recording), the run's settings, the Kinect frame with the recognized models
/// overlaid, and a table of every part with its grasp check verdicts.
#include <filesystem>
#include <string>
#include <vector>

#include "trackpick/cell/run_summary.hpp"

namespace trackpick::cell {

/// What the report is made from.
struct ReportInputs {
  std::filesystem::path out_dir;      ///< where report.html and the plots go
  std::filesystem::path control_log;  ///< binary control log of the run ("" when none)
  double cycle_t0_s = -1.0;           ///< window of the cycle plotted [s, cell time] (-1: none)
  double cycle_t1_s = -1.0;
  std::string overlay_png;          ///< file in out_dir: Kinect frame with the models ("" none)
  std::string video;                ///< file in out_dir: overview video ("" none)
  std::filesystem::path recording;  ///< the run's run.mcap ("" none: no tracking plots)
};

/// The tracking plots' data: for every tracked part of `summary` (a part with tracking fields),
/// its true path (/tf_parts) and the tool's measured position (/tool_pose, the sample nearest in
/// time) over the part's time at the cell, one CSV row per part sample, into `csv`. @return
/// false (and `warning` set when something was wrong) when there is nothing to plot.
bool write_tracking_traces(const std::filesystem::path& recording, const RunSummary& summary,
                           const std::filesystem::path& csv, std::string& warning);

/// Write report.html and its plots into `in.out_dir`. Plots need python3 with matplotlib; when
/// that fails the report is written without them. @return warnings (one line each) about what
/// could not be made. @throws Error when report.html itself cannot be written.
std::vector<std::string> write_report(const RunSummary& summary, const ReportInputs& in);

/// `s` as HTML text (&, <, > and " escaped).
std::string html_escape(const std::string& s);

/// The report of a `trackpick eval tracking` sweep: `html` with the sweep's settings, a row per
/// point (strategy, belt speed, cap, measured ratio, placed, success, mean cycle, stops,
/// collisions, part contacts, the misses by cause, the point's run folder when the results name
/// it) and `plot` (a file name beside `html`; empty: none). @throws Error naming the file when
/// `results_json` cannot be read or lacks a field; nothing is written then.
void write_sweep_report(const std::filesystem::path& results_json,
                        const std::filesystem::path& html, const std::string& plot);

/// Path of the plotting script: env TRACKPICK_REPORT_SCRIPT, else share/trackpick/report/plots.py
/// above the executable (install prefix or build tree); "" when neither exists.
std::string report_script_path();

/// Plot success rate against velocity ratio from `trackpick eval tracking --json` files
/// (tracking_plot.py beside the report script) into `out` (.svg or .png). @throws Error naming
/// the problem (script missing, matplotlib failing, a bad results file) and leaves no partial
/// `out`: the plot is drawn beside it and renamed into place.
void write_tracking_plot(const std::vector<std::filesystem::path>& results_json,
                         const std::filesystem::path& out);
/// Success and parts per minute of `trackpick eval throughput` results (OUT/results.json) against
/// the belt speed, the best spacing of each speed, into `out` (SVG or PNG by the suffix;
/// report/throughput_plot.py). @throws Error naming the problem (no Python, a bad file).
void write_throughput_plot(const std::filesystem::path& results_json,
                           const std::filesystem::path& out);

/// The resident set and the queue depths of `trackpick eval soak` (OUT/soak.json) against the
/// parts served, into `out` (PNG or SVG by the suffix; report/soak_plot.py).
/// @throws Error naming the problem (no Python, a bad file).
void write_soak_plot(const std::filesystem::path& soak_json, const std::filesystem::path& out);

}  // namespace trackpick::cell
