// `trackpick eval soak`: the long run of the continuous line (issue #29): N parts on the running
// belt with the normal recording on, watched from inside the process. While it runs: the resident
// set (/proc/self/status VmRSS) and the open descriptors (/proc/self/fd) after every part and
// every --sample-s of cell time, with the depth of every queue that could grow with the run (the
// line's queue, the registry's parts in flight, the light-sensor edges, the encoder trail, the
// control logger's ring and the recording's queue: their high-water marks) and the summary's
// size. At the end the control log and the MCAP recording are read back and checked record by
// record (counts against the writers', sequence and time order per channel). OUT/soak.json (the
// figures, the verdict and every sample), OUT/soak.png (RSS and queue depths against parts
// served), a short table on stdout; the run itself in OUT/run/. Exit code 1 when a check fails.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <sys/utsname.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "json_file.hpp"
#include "trackpick/cell/report.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/record/mcap.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace {

namespace fs = std::filesystem;
namespace tc = trackpick::cell;

struct EvalSoakArgs {
  std::string scenario = "eye-to-hand";
  int parts = 1000;
  std::uint64_t seed = 1;
  double belt_speed = 0.10;
  std::string spacing = "1.4";
  double sample_s = 10.0;
  int warmup = 50;
  double record_rate = 100.0;
  double max_growth_pct = 5.0;
  std::string out = "runs/soak";
  std::string config;
};

std::atomic<bool> g_stop{false};

extern "C" void eval_soak_on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);
}

// the resident set [kB] from /proc/self/status: all of it (VmRSS), and its anonymous part
// (RssAnon: the heap and the stacks; the rest are mapped files such as the libraries); 0 where
// there is no /proc
struct Rss {
  long total_kb = 0, anon_kb = 0;
};
Rss rss() {
  std::ifstream in("/proc/self/status");
  std::string line;
  Rss r;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) r.total_kb = std::stol(line.substr(6));
    if (line.rfind("RssAnon:", 0) == 0) r.anon_kb = std::stol(line.substr(8));
  }
  return r;
}
long rss_kb() { return rss().total_kb; }

int open_fds() {
  std::error_code ec;
  int n = 0;
  for (fs::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end; it.increment(ec)) ++n;
  return n - 1;  // the iterator's own descriptor
}

struct Sample {
  double t_s = 0, wall_s = 0;
  int parts = 0;  // parts served (records finished)
  long rss_kb = 0, anon_kb = 0;
  int fds = 0;
  std::uintmax_t summary_bytes = 0;
  tc::RunGauges g;
};

nlohmann::json sample_json(const Sample& s) {
  return {{"t_s", s.t_s},
          {"wall_s", s.wall_s},
          {"parts", s.parts},
          {"rss_kb", s.rss_kb},
          {"rss_anon_kb", s.anon_kb},
          {"fds", s.fds},
          {"summary_bytes", s.summary_bytes},
          {"line_parts", s.g.line.line_parts},
          {"in_flight", s.g.line.in_flight},
          {"arrivals", s.g.line.arrivals},
          {"registry_records", s.g.line.records},
          {"trail_samples", s.g.line.trail_samples},
          {"log_written", s.g.log_written},
          {"log_ring_high_water", s.g.log_ring_high_water},
          {"record_queue_high_water_messages", s.g.record_queue_high_water_messages},
          {"record_queue_high_water_bytes", s.g.record_queue_high_water_bytes}};
}

// least-squares slope of y over x
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  if (n < 2) return 0.0;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) mx += x[i], my += y[i];
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  return sxx > 0 ? sxy / sxx : 0.0;
}

// the control log read back record by record
nlohmann::json check_control_log(const std::string& path, const tc::RunGauges& final_gauges,
                                 double sim_time_s, bool& ok) {
  if (path.empty() || !fs::exists(path)) {
    ok = false;
    return {{"error", "no control log"}};
  }
  std::uint64_t n = 0, seq_gaps = 0, seq_back = 0, t_back = 0, first_seq = 0;
  std::uint64_t last_seq = 0;
  std::int64_t last_t = 0;
  const trackpick::control::LogFileInfo info =
      trackpick::control::read_log(path, [&](const unsigned char* bytes) {
        const trackpick::control::LogRecord r = trackpick::control::decode_record(bytes);
        if (n == 0) {
          first_seq = r.seq;
        } else {
          if (r.seq <= last_seq)
            ++seq_back;
          else if (r.seq != last_seq + 1)
            seq_gaps += r.seq - last_seq - 1;
          if (r.t_ns < last_t) ++t_back;
        }
        last_seq = r.seq;
        last_t = r.t_ns;
        ++n;
      });
  const auto cycles = static_cast<std::int64_t>(sim_time_s * 1000.0 + 0.5);
  const bool good = info.has_trailer && info.dropped == 0 && info.sequence_gaps == 0 &&
                    seq_gaps == 0 && seq_back == 0 && t_back == 0 && first_seq == 0 &&
                    n == info.trailer_records && n == final_gauges.log_written;
  ok = ok && good;
  return {{"file", path},
          {"bytes", fs::file_size(path)},
          {"records_read", n},
          {"trailer", info.has_trailer},
          {"trailer_records", info.trailer_records},
          {"writer_written", final_gauges.log_written},
          {"dropped", info.dropped},
          {"trailer_sequence_gaps", info.sequence_gaps},
          {"first_seq", first_seq},
          {"sequence_gaps_read", seq_gaps},
          {"sequence_backwards", seq_back},
          {"time_backwards", t_back},
          {"control_cycles_of_the_run", cycles},
          {"ring_high_water", final_gauges.log_ring_high_water},
          {"ring_capacity", final_gauges.log_ring_capacity},
          {"ok", good}};
}

// the MCAP recording read back: per channel the writer's sequence without gaps and the log times
// in order
nlohmann::json check_recording(const std::string& path, const tc::RunGauges& final_gauges,
                               bool& ok) {
  if (path.empty() || !fs::exists(path)) {
    ok = false;
    return {{"error", "no recording"}};
  }
  struct Channel {
    std::uint64_t n = 0, seq_gaps = 0, seq_back = 0, t_back = 0;
    std::uint32_t last_seq = 0;
    std::uint64_t last_t = 0;
  };
  std::map<std::string, Channel> channels;
  const trackpick::record::McapFileInfo info =
      trackpick::record::read_mcap(path, [&](const trackpick::record::McapMessage& m) {
        Channel& c = channels[m.channel->topic];
        if (c.n > 0) {
          if (m.sequence <= c.last_seq)
            ++c.seq_back;
          else if (m.sequence != c.last_seq + 1)
            c.seq_gaps += m.sequence - c.last_seq - 1;
          if (m.log_time < c.last_t) ++c.t_back;
        } else if (m.sequence != 0) {
          c.seq_gaps += m.sequence;
        }
        c.last_seq = m.sequence;
        c.last_t = m.log_time;
        ++c.n;
      });
  nlohmann::json per = nlohmann::json::object();
  std::uint64_t gaps = 0, back = 0;
  for (const auto& [topic, c] : channels) {
    per[topic] = {{"messages", c.n},
                  {"sequence_gaps", c.seq_gaps},
                  {"sequence_backwards", c.seq_back},
                  {"time_backwards", c.t_back}};
    gaps += c.seq_gaps;
    back += c.seq_back + c.t_back;
  }
  const bool good = final_gauges.record_dropped == 0 && gaps == 0 && back == 0 &&
                    info.messages == final_gauges.record_messages &&
                    (!info.has_statistics || info.statistics_messages == info.messages);
  ok = ok && good;
  return {{"file", path},
          {"bytes", info.file_bytes},
          {"messages_read", info.messages},
          {"writer_messages", final_gauges.record_messages},
          {"dropped", final_gauges.record_dropped},
          {"sequence_gaps", gaps},
          {"out_of_order", back},
          {"queue_high_water_messages", final_gauges.record_queue_high_water_messages},
          {"queue_high_water_bytes", final_gauges.record_queue_high_water_bytes},
          {"channels", per},
          {"ok", good}};
}

// the resident set after the warm-up (per-part samples only: one point per part served)
struct MemoryFigures {
  long rss_w = 0, rss_max = 0, rss_end = 0, anon_w = 0, anon_max = 0, anon_end = 0;
  double growth_pct = 0, max_growth_pct = 0, slope_kb_per_100 = 0, anon_slope_kb_per_100 = 0;
  bool judged = false;  // enough parts after the warm-up for a trend (else reported only)
  bool ok = true;
};

MemoryFigures memory_figures(const std::vector<Sample>& samples, int warmup,
                             double max_growth_limit_pct) {
  MemoryFigures m;
  std::vector<double> px, py, ay;
  for (const Sample& x : samples)
    if (x.parts >= warmup && x.parts > 0) {
      if (px.empty() || x.parts != static_cast<int>(px.back())) {
        px.push_back(x.parts);
        py.push_back(static_cast<double>(x.rss_kb));
        ay.push_back(static_cast<double>(x.anon_kb));
      }
      if (m.rss_w == 0) m.rss_w = x.rss_kb, m.anon_w = x.anon_kb;
      m.rss_max = std::max(m.rss_max, x.rss_kb);
      m.rss_end = x.rss_kb;
      m.anon_max = std::max(m.anon_max, x.anon_kb);
      m.anon_end = x.anon_kb;
    }
  m.growth_pct = m.rss_w > 0 ? 100.0 * (m.rss_end - m.rss_w) / m.rss_w : 0.0;
  m.max_growth_pct = m.rss_w > 0 ? 100.0 * (m.rss_max - m.rss_w) / m.rss_w : 0.0;
  m.slope_kb_per_100 = 100.0 * slope(px, py);
  m.anon_slope_kb_per_100 = 100.0 * slope(px, ay);
  m.judged = static_cast<int>(px.size()) >= 20;
  m.ok = !m.judged || m.max_growth_pct <= max_growth_limit_pct;
  return m;
}

// the queues: the most after the warm-up in the second half against the first half
struct QueueFigures {
  nlohmann::json json = nlohmann::json::object();
  double line_parts = 0, in_flight = 0;  // the most in the second half
  bool ok = true;
};

QueueFigures queue_figures(const std::vector<Sample>& samples, int warmup, int parts_served,
                           const tc::RunGauges& fg) {
  struct Peak {
    double first = 0, second = 0;
  };
  std::map<std::string, Peak> peaks;
  const int half = warmup + (parts_served - warmup) / 2;
  auto peak = [&](const char* name, double v, int parts) {
    if (parts < warmup) return;
    Peak& p = peaks[name];
    (parts <= half ? p.first : p.second) = std::max(parts <= half ? p.first : p.second, v);
  };
  for (const Sample& x : samples) {
    peak("line_parts", static_cast<double>(x.g.line.line_parts), x.parts);
    peak("in_flight", x.g.line.in_flight, x.parts);
    peak("arrivals", static_cast<double>(x.g.line.arrivals), x.parts);
    peak("trail_samples", static_cast<double>(x.g.line.trail_samples), x.parts);
  }
  QueueFigures q;
  for (const auto& [name, p] : peaks) {
    const bool bounded = p.second <= std::max(p.first, 1.0) ||
                         (name == "trail_samples" && p.second <= fg.line.trail_capacity);
    q.ok = q.ok && bounded;
    q.json[name] = {{"max_first_half", p.first}, {"max_second_half", p.second}, {"ok", bounded}};
  }
  q.json["trail_capacity"] = fg.line.trail_capacity;
  q.json["log_ring_high_water"] = fg.log_ring_high_water;
  q.json["log_ring_capacity"] = fg.log_ring_capacity;
  q.json["record_queue_high_water_messages"] = fg.record_queue_high_water_messages;
  q.json["record_queue_high_water_bytes"] = fg.record_queue_high_water_bytes;
  q.ok = q.ok && fg.log_ring_high_water < fg.log_ring_capacity;
  q.json["ok"] = q.ok;
  q.line_parts = peaks["line_parts"].second;
  q.in_flight = peaks["in_flight"].second;
  return q;
}

// the run's, memory, files, queues, logs' figures and the samples into the soak document
void add_figures(nlohmann::json& doc, const tc::RunSummary& s, const nlohmann::json& by_reason,
                 double wall_s, const fs::path& summary_path, long rss0, int warmup,
                 const MemoryFigures& mem, int fds0, int fds1, std::uintmax_t summary_bytes,
                 bool fds_ok, const QueueFigures& queues, const nlohmann::json& log_check,
                 const nlohmann::json& rec_check, const nlohmann::json& samples_json) {
  const nlohmann::json figures = {
      {"run",
       {{"parts_fed", s.parts_fed},
        {"parts_served", s.parts.size()},
        {"placed_correct", s.parts_placed_correct},
        {"placed_wrong", s.parts_placed_wrong},
        {"missed", s.parts_missed},
        {"dropped", s.parts_dropped},
        {"not_placed", by_reason},
        {"parts_per_minute", s.parts_per_minute},
        {"safety_stops", s.safety_stops},
        {"collisions", s.collisions},
        {"belt_stops", s.belt_stops},
        {"sim_time_s", s.sim_time_s},
        {"wall_time_s", wall_s},
        {"summary", summary_path.string()}}},
      {"memory",
       {{"rss_start_kb", rss0},
        {"warmup_parts", warmup},
        {"rss_after_warmup_kb", mem.rss_w},
        {"rss_max_kb", mem.rss_max},
        {"rss_end_kb", mem.rss_end},
        {"growth_pct", mem.growth_pct},
        {"max_growth_pct", mem.max_growth_pct},
        {"slope_kb_per_100_parts", mem.slope_kb_per_100},
        {"anon_after_warmup_kb", mem.anon_w},
        {"anon_max_kb", mem.anon_max},
        {"anon_end_kb", mem.anon_end},
        {"anon_max_growth_pct",
         mem.anon_w > 0 ? 100.0 * (mem.anon_max - mem.anon_w) / mem.anon_w : 0.0},
        {"anon_slope_kb_per_100_parts", mem.anon_slope_kb_per_100},
        {"judged", mem.judged},
        {"ok", mem.ok}}},
      {"files",
       {{"fds_start", fds0},
        {"fds_end", fds1},
        {"summary_bytes", summary_bytes},
        {"summary_bytes_per_part",
         s.parts.empty() ? 0.0 : static_cast<double>(summary_bytes) / s.parts.size()},
        {"ok", fds_ok}}},
      {"queues", queues.json},
      {"control_log", log_check},
      {"recording", rec_check},
      {"samples", samples_json}};
  doc.update(figures);
}

// the short table on stdout
void print_table(const tc::RunSummary& s, const std::map<std::string, int>& missed, double wall_s,
                 int warmup, const MemoryFigures& mem, int fds0, int fds1,
                 const nlohmann::json& log_check, const nlohmann::json& rec_check,
                 const QueueFigures& queues, const tc::RunGauges& fg,
                 std::uintmax_t summary_bytes) {
  std::printf("%-34s %s\n", "parts served / placed",
              fmt::format("{} / {} ({:.1f} parts/min)", s.parts.size(), s.parts_placed_correct,
                          s.parts_per_minute)
                  .c_str());
  std::string reasons;
  for (const auto& [k, n] : missed)
    reasons += fmt::format("{}{} {}", reasons.empty() ? "" : ", ", n, k);
  std::printf("%-34s %s\n", "not placed", reasons.empty() ? "-" : reasons.c_str());
  std::printf("%-34s %d / %d\n", "safety stops / collisions", s.safety_stops, s.collisions);
  std::printf("%-34s %.0f s / %.0f s\n", "cell time / wall time", s.sim_time_s, wall_s);
  std::printf("%-34s %.1f -> %.1f MB (max %.1f), %+.2f %% (max %+.2f %%)%s\n",
              fmt::format("RSS after {} parts -> end", warmup).c_str(), mem.rss_w / 1024.0,
              mem.rss_end / 1024.0, mem.rss_max / 1024.0, mem.growth_pct, mem.max_growth_pct,
              mem.judged ? "" : "  (too few parts to judge)");
  std::printf("%-34s %.1f kB per 100 parts\n", "RSS slope after the warm-up", mem.slope_kb_per_100);
  std::printf("%-34s %.1f -> %.1f MB (max %.1f), %.1f kB per 100 parts\n",
              "anonymous (heap) part of it", mem.anon_w / 1024.0, mem.anon_end / 1024.0,
              mem.anon_max / 1024.0, mem.anon_slope_kb_per_100);
  std::printf("%-34s %d -> %d\n", "open files start -> end", fds0, fds1);
  std::printf("%-34s %llu read, %llu dropped, %llu gaps, %llu out of order\n", "control log",
              static_cast<unsigned long long>(log_check.value("records_read", 0ull)),
              static_cast<unsigned long long>(log_check.value("dropped", 0ull)),
              static_cast<unsigned long long>(log_check.value("sequence_gaps_read", 0ull)),
              static_cast<unsigned long long>(log_check.value("sequence_backwards", 0ull) +
                                              log_check.value("time_backwards", 0ull)));
  std::printf("%-34s %llu read, %llu dropped, %llu gaps, %llu out of order\n", "recording",
              static_cast<unsigned long long>(rec_check.value("messages_read", 0ull)),
              static_cast<unsigned long long>(rec_check.value("dropped", 0ull)),
              static_cast<unsigned long long>(rec_check.value("sequence_gaps", 0ull)),
              static_cast<unsigned long long>(rec_check.value("out_of_order", 0ull)));
  std::printf("%-34s line %g, in flight %g, trail %zu/%zu, log ring %zu/%zu, record queue %llu\n",
              "queues: most after the warm-up", queues.line_parts, queues.in_flight,
              fg.line.trail_samples, fg.line.trail_capacity, fg.log_ring_high_water,
              fg.log_ring_capacity,
              static_cast<unsigned long long>(fg.record_queue_high_water_messages));
  std::printf("%-34s %.0f bytes per part\n", "summary.json",
              s.parts.empty() ? 0.0 : static_cast<double>(summary_bytes) / s.parts.size());
}

std::string machine() {
  utsname u{};
  if (uname(&u) != 0) return "?";
  return fmt::format("{} {} {}", u.sysname, u.release, u.machine);
}

// the command's options and help
void add_options(CLI::App* c, EvalSoakArgs& args) {
  EvalSoakArgs* a = &args;
  c->add_option("--scenario", a->scenario, "eye-to-hand | eye-in-hand")->capture_default_str();
  c->add_option("--parts", a->parts, "parts to serve")->capture_default_str();
  c->add_option("--seed", a->seed, "seed of the cell")->capture_default_str();
  c->add_option("--belt-speed", a->belt_speed, "belt speed [m/s]")->capture_default_str();
  c->add_option("--spacing", a->spacing,
                "the feeder's part spacing along the belt [m]: METRES or MIN:MAX")
      ->capture_default_str();
  c->add_option("--sample-s", a->sample_s,
                "a sample every this many seconds of cell time, besides one after every part")
      ->capture_default_str();
  c->add_option("--warmup", a->warmup,
                "parts of warm-up left out of the memory figures (at most a tenth of --parts)")
      ->capture_default_str();
  c->add_option("--record-rate", a->record_rate,
                "run.mcap's control channels [Hz] (1..1000; the run's normal recording)")
      ->capture_default_str();
  c->add_option("--max-growth", a->max_growth_pct,
                "the resident set may grow this much after the warm-up [%]")
      ->capture_default_str();
  c->add_option("--out", a->out,
                "output folder: soak.json, soak.png, the run in run/ (control.tplog, run.mcap, "
                "summary.json)")
      ->capture_default_str();
  c->add_option("--config", a->config, "cell file (default data/cell.yaml)");
  c->footer(
      "Examples:\n"
      "  trackpick eval soak --parts 1000 --out /data/soak\n"
      "  trackpick eval soak --parts 30 --sample-s 5 --out runs/soak30\n"
      "The control log takes 0.44 MB per second of cell time (6 MB per part at 0.10 m/s, 1.4 m\n"
      "apart), run.mcap about 0.65 MB per part at 100 Hz. Progress goes to stderr; Ctrl-C stops\n"
      "after the current part and checks what was written. Exit code 1 when a check fails.");
}

const trackpick::app::CommandRegistrar reg(63, [](CLI::App& root) {
  auto* ev = trackpick::app::group(root, "eval", "evaluations that print figures");
  auto a = std::make_shared<EvalSoakArgs>();
  auto* c = ev->add_subcommand(
      "soak",
      "the continuous line for many parts: memory, open files, queue depths over the run and "
      "every control-log and recording record read back");
  add_options(c, *a);
  c->callback([a] {
    const auto scenario = tc::parse_scenario(a->scenario);
    if (scenario == tc::Scenario::static_fetch)
      throw trackpick::Error("--scenario static: the soak runs the continuous line");
    if (!(a->sample_s >= 0.1 && a->sample_s <= 3600))
      throw trackpick::Error(fmt::format("--sample-s {} out of range 0.1..3600 s", a->sample_s));
    if (a->warmup < 0) throw trackpick::Error("--warmup must not be negative");
    if (a->record_rate == 0)
      throw trackpick::Error("--record-rate 0: the soak checks the recording; give 1..1000 Hz");
    tc::RunOptions o;
    o.scenario = scenario;
    o.continuous = true;
    o.belt_speed_mps = a->belt_speed;
    tc::parse_spacing(a->spacing, o);
    o.parts = a->parts;
    o.seed = a->seed;
    o.config = a->config;
    o.report = false;
    o.record_rate_hz = a->record_rate;
    o.velocity_ratio = std::nullopt;  // as `trackpick run`: the tuning file's
    o.max_yaw_correction_deg = std::nullopt;
    o.out_dir = (fs::path(a->out) / "run").string();
    tc::validate_run_options(o);
    const int warmup = std::min(a->warmup, a->parts / 10);
    const fs::path json_path = fs::path(a->out) / "soak.json";

    std::vector<Sample> samples;
    std::optional<tc::RunGauges> final_gauges;
    const auto wall0 = std::chrono::steady_clock::now();
    const int fds0 = open_fds();
    const long rss0 = rss_kb();
    double next_sample_t = 0;
    std::size_t parts_seen = 0;
    const fs::path summary_path = fs::path(o.out_dir) / "summary.json";
    const auto monitor = [&](const tc::RunSummary& s, const tc::RunGauges& g) {
      if (s.parts.size() == parts_seen && g.t_s < next_sample_t) return;
      const bool new_part = s.parts.size() != parts_seen;
      parts_seen = s.parts.size();
      if (g.t_s >= next_sample_t) next_sample_t = g.t_s + a->sample_s;
      Sample x;
      x.t_s = g.t_s;
      x.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      x.parts = static_cast<int>(s.parts.size());
      const Rss now = rss();
      x.rss_kb = now.total_kb;
      x.anon_kb = now.anon_kb;
      x.fds = open_fds();
      std::error_code ec;
      x.summary_bytes = fs::file_size(summary_path, ec);
      if (ec) x.summary_bytes = 0;
      x.g = g;
      samples.push_back(x);
      if (new_part && (x.parts % 10 == 0 || x.parts == a->parts))
        std::fprintf(stderr,
                     "part %d/%d  t %.0f s  wall %.0f s  rss %.1f MB  fds %d  line %zu  "
                     "log ring hw %zu\n",
                     x.parts, a->parts, x.t_s, x.wall_s, x.rss_kb / 1024.0, x.fds,
                     g.line.line_parts, g.log_ring_high_water);
    };
    // the last call comes after the backend finished: the writers' final counts
    const auto watch = [&](const tc::RunSummary& s, const tc::RunGauges& g) {
      final_gauges = g;
      monitor(s, g);
    };
    g_stop.store(false);
    std::signal(SIGINT, eval_soak_on_sigint);
    tc::RunArtifacts art;
    const tc::RunSummary s =
        tc::run_cell(o, trackpick::simcell::sim_backend_factory(), &g_stop, {}, &art, watch);
    std::signal(SIGINT, SIG_DFL);
    const int fds1 = open_fds();
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    const tc::RunGauges fg = final_gauges.value_or(tc::RunGauges{});

    bool ok = true;
    const MemoryFigures mem = memory_figures(samples, warmup, a->max_growth_pct);
    ok = ok && mem.ok;
    const QueueFigures queues =
        queue_figures(samples, warmup, static_cast<int>(s.parts.size()), fg);
    ok = ok && queues.ok;
    const bool fds_ok = fds1 <= fds0;
    ok = ok && fds_ok;

    const nlohmann::json log_check = check_control_log(art.control_log, fg, s.sim_time_s, ok);
    const nlohmann::json rec_check =
        check_recording((fs::path(o.out_dir) / "run.mcap").string(), fg, ok);

    std::map<std::string, int> missed;
    for (const auto& p : s.parts)
      if (p.outcome != tc::PartOutcome::placed_correct) ++missed[tc::to_string(p.cause)];
    nlohmann::json by_reason = nlohmann::json::object();
    for (const auto& [k, n] : missed) by_reason[k] = n;
    std::error_code ec;
    const std::uintmax_t summary_bytes = fs::file_size(summary_path, ec);
    const bool complete = !s.interrupted && static_cast<int>(s.parts.size()) == a->parts;

    nlohmann::json samples_json = nlohmann::json::array();
    for (const Sample& x : samples) samples_json.push_back(sample_json(x));
    nlohmann::json doc = {{"scenario", a->scenario},
                          {"seed", a->seed},
                          {"belt_speed_mps", a->belt_speed},
                          {"spacing", a->spacing},
                          {"parts_requested", a->parts},
                          {"record_rate_hz", a->record_rate},
                          {"sample_s", a->sample_s},
                          {"machine", machine()},
                          {"complete", complete},
                          {"stop_reason", s.stop_reason},
                          {"ok", ok}};
    add_figures(doc, s, by_reason, wall_s, summary_path, rss0, warmup, mem, fds0, fds1,
                summary_bytes, fds_ok, queues, log_check, rec_check, samples_json);
    trackpick::app::write_json_atomically(doc, json_path);

    print_table(s, missed, wall_s, warmup, mem, fds0, fds1, log_check, rec_check, queues, fg,
                summary_bytes);
    std::printf("verdict: %s%s\n", ok ? "pass" : "FAIL", complete ? "" : " (run incomplete)");
    std::printf("results: %s\n", json_path.string().c_str());
    try {
      const fs::path plot = fs::path(a->out) / "soak.png";
      tc::write_soak_plot(json_path, plot);
      std::printf("plot: %s\n", plot.string().c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s\n", e.what());
    }
    if (g_stop.load())
      trackpick::app::exit_code() = 130;
    else if (!ok)
      trackpick::app::exit_code() = 1;
  });
});

}  // namespace
