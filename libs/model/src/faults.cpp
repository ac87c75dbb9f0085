#include "trackpick/model/faults.hpp"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <iterator>
#include <random>
#include <sstream>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/common/seed.hpp"

namespace trackpick::model {

namespace {

constexpr double kDeg = M_PI / 180.0;

// independent streams per use from one seed (splitmix64 of the seed and a salt)
constexpr std::uint64_t mix(std::uint64_t seed, std::uint64_t salt) noexcept {
  return stream_seed(seed, salt);
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  while (v.norm() < 1e-6);
  return v.normalized();
}

hal::TimeNs to_ns(double s) { return static_cast<hal::TimeNs>(std::llround(s * 1e9)); }

double number(const std::string& item, const std::string& key, const std::string& text, double lo,
              double hi, const char* unit) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v))
    throw Error(
        fmt::format("--faults: '{}': {} needs a number in [{}, {}]{}", item, key, lo, hi, unit));
  if (v < lo || v > hi)
    throw Error(fmt::format("--faults: '{}': {} {} out of range [{}, {}]{}", item, key, text, lo,
                            hi, unit));
  return v;
}

// the timed device faults (issue #29): key, field, what the value after the slash is (nullptr:
// none), its YAML key, range and unit; a duration must be > 0, counts a nonzero integer
enum class ValueKind { none, duration, counts, factor };
struct TimedKey {
  const char* key;
  TimedFault FaultConfig::*field;
  ValueKind kind;
  const char* value_name;  // in errors and in the grammar (T/D, T/COUNTS, T/FACTOR)
  const char* yaml_value;  // the value's key in the faults: section's map
  double lo, hi;
  const char* unit;
};
constexpr double kMaxStopS = 3600.0;    // a camera stopped for up to an hour
constexpr double kMaxSilentS = 60.0;    // the gripper silent for up to a minute
constexpr double kMaxLinkS = 10.0;      // the arm's link lost for up to 10 s
constexpr double kMaxCounts = 1e6;      // encoder jump range [-1e6, 1e6] counts
constexpr double kMaxStepFactor = 2.0;  // belt step factor range [0, 2]
constexpr TimedKey kTimed[] = {
    {"kinect_stop", &FaultConfig::kinect_stop, ValueKind::duration, "D", "duration_s", 0, kMaxStopS,
     " s"},
    {"webcam_stop", &FaultConfig::webcam_stop, ValueKind::duration, "D", "duration_s", 0, kMaxStopS,
     " s"},
    {"gripper_silent", &FaultConfig::gripper_silent, ValueKind::duration, "D", "duration_s", 0,
     kMaxSilentS, " s"},
    {"gripper_fault", &FaultConfig::gripper_fault, ValueKind::none, "", "", 0, 0, ""},
    {"encoder_glitch", &FaultConfig::encoder_glitch, ValueKind::counts, "COUNTS", "counts",
     -kMaxCounts, kMaxCounts, " counts"},
    {"belt_step", &FaultConfig::belt_step, ValueKind::factor, "FACTOR", "factor", 0, kMaxStepFactor,
     ""},
    {"arm_link", &FaultConfig::arm_link, ValueKind::duration, "D", "duration_s", 0, kMaxLinkS,
     " s"},
    {"safety_stop", &FaultConfig::safety_stop, ValueKind::none, "", "", 0, 0, ""},
};
constexpr const char* kValidKeys =
    "drop, latency, belt, extrinsic, seed, kinect_stop, webcam_stop, gripper_silent, "
    "gripper_fault, encoder_glitch, belt_step, arm_link, safety_stop";

std::string grammar(const TimedKey& k) {
  return k.kind == ValueKind::none ? fmt::format("{}=T", k.key)
                                   : fmt::format("{}=T/{}", k.key, k.value_name);
}

// the value after the slash: a duration > 0, a nonzero integer count, or a factor
void check_value(const TimedKey& k, double v, const std::function<void(const std::string&)>& fail) {
  if (k.kind == ValueKind::duration && !(v > 0))
    fail(fmt::format("{} duration {} must be > 0 s", k.key, v));
  if (k.kind == ValueKind::counts && (v == 0 || v != std::floor(v)))
    fail(fmt::format("{} counts {} must be a nonzero integer", k.key, v));
}

TimedFault parse_timed(const TimedKey& k, const std::string& item, const std::string& value) {
  const auto slash = value.find('/');
  const bool has_value = k.kind != ValueKind::none;
  if (has_value != (slash != std::string::npos))
    throw Error(
        fmt::format("--faults: '{}': {} needs {} (T: cell time [s] from the start of the "
                    "run{})",
                    item, k.key, grammar(k),
                    k.kind == ValueKind::duration ? ", D: duration [s]"
                    : k.kind == ValueKind::counts ? ", COUNTS: encoder jump"
                    : k.kind == ValueKind::factor ? ", FACTOR: belt speed factor"
                                                  : ""));
  TimedFault t;
  t.at_s = number(item, std::string(k.key) + " time", has_value ? value.substr(0, slash) : value, 0,
                  FaultConfig::kMaxAtS, " s");
  if (has_value) {
    t.value = number(item, std::string(k.key) + " " + k.value_name, value.substr(slash + 1), k.lo,
                     k.hi, k.unit);
    check_value(k, t.value, [&](const std::string& m) {
      throw Error(fmt::format("--faults: '{}': {}", item, m));
    });
  }
  return t;
}

}  // namespace

bool FaultConfig::timed() const noexcept {
  for (const TimedKey& k : kTimed)
    if ((this->*k.field).on()) return true;
  return false;
}

bool FaultConfig::any() const noexcept {
  return drop_fraction > 0 || latency_s > 0 || belt_speed_change > 0 ||
         extrinsic_translation_m > 0 || extrinsic_rotation_deg > 0 || timed();
}

FaultConfig parse_fault_spec(const std::string& text) {
  FaultConfig f;
  if (text.empty() || text == "none") return f;
  std::stringstream ss(text);
  std::string item;
  bool seen[5 + std::size(kTimed)] = {};
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error(
          fmt::format("--faults: '{}' is not key=value (keys: {}; e.g. "
                      "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1,kinect_stop=20/3)",
                      item, kValidKeys));
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    int which = -1;
    if (key == "drop") {
      which = 0;
      f.drop_fraction =
          number(item, "drop (fraction of frames lost)", value, 0, FaultConfig::kMaxDrop, "");
    } else if (key == "latency") {
      which = 1;
      f.latency_s = number(item, "latency", value, 0, FaultConfig::kMaxLatencyS, " s");
    } else if (key == "belt") {
      which = 2;
      f.belt_speed_change =
          number(item, "belt (relative speed change)", value, 0, FaultConfig::kMaxBeltChange, "");
    } else if (key == "extrinsic") {
      which = 3;
      const auto slash = value.find('/');
      if (slash == std::string::npos)
        throw Error(fmt::format(
            "--faults: '{}': extrinsic needs METRES/DEGREES, e.g. extrinsic=0.005/1", item));
      f.extrinsic_translation_m = number(item, "extrinsic translation", value.substr(0, slash), 0,
                                         FaultConfig::kMaxExtrinsicM, " m");
      f.extrinsic_rotation_deg = number(item, "extrinsic rotation", value.substr(slash + 1), 0,
                                        FaultConfig::kMaxExtrinsicDeg, " deg");
    } else if (key == "seed") {
      which = 4;
      std::size_t used = 0;
      long long v = -1;
      try {
        v = std::stoll(value, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (value.empty() || used != value.size() || v < 0 || v > 2147483647)
        throw Error(fmt::format(
            "--faults: '{}': seed needs an integer in [0, 2147483647] (0: the run's seed)", item));
      f.seed = static_cast<std::uint64_t>(v);
    } else {
      for (std::size_t i = 0; i < std::size(kTimed); ++i)
        if (key == kTimed[i].key) {
          which = static_cast<int>(5 + i);
          f.*kTimed[i].field = parse_timed(kTimed[i], item, value);
        }
      if (which < 0)
        throw Error(
            fmt::format("--faults: unknown fault '{}' in '{}' (valid: {})", key, item, kValidKeys));
    }
    if (seen[which]) throw Error(fmt::format("--faults: '{}' given twice", key));
    seen[which] = true;
  }
  return f;
}

std::string to_spec(const FaultConfig& f) {
  if (!f.any() && f.seed == 0) return "none";
  std::string out;
  auto add = [&out](const std::string& s) { out += (out.empty() ? "" : ",") + s; };
  if (f.drop_fraction > 0) add(fmt::format("drop={}", f.drop_fraction));
  if (f.latency_s > 0) add(fmt::format("latency={}", f.latency_s));
  if (f.belt_speed_change > 0) add(fmt::format("belt={}", f.belt_speed_change));
  if (f.extrinsic_translation_m > 0 || f.extrinsic_rotation_deg > 0)
    add(fmt::format("extrinsic={}/{}", f.extrinsic_translation_m, f.extrinsic_rotation_deg));
  for (const TimedKey& k : kTimed) {
    const TimedFault& t = f.*k.field;
    if (!t.on()) continue;
    if (k.kind == ValueKind::none)
      add(fmt::format("{}={}", k.key, t.at_s));
    else
      add(fmt::format("{}={}/{}", k.key, t.at_s, t.value));
  }
  if (f.seed != 0) add(fmt::format("seed={}", f.seed));
  return out;
}

FaultConfig read_fault_config(const ConfigNode& n) {
  n.allow_only({"drop_fraction", "latency_s", "belt_speed_change", "extrinsic_translation_m",
                "extrinsic_rotation_deg", "seed", "kinect_stop", "webcam_stop", "gripper_silent",
                "gripper_fault", "encoder_glitch", "belt_step", "arm_link", "safety_stop"});
  FaultConfig f;
  f.drop_fraction = n.get_double("drop_fraction", 0.0, FaultConfig::kMaxDrop, 0.0);
  f.latency_s = n.get_double("latency_s", 0.0, FaultConfig::kMaxLatencyS, 0.0);
  f.belt_speed_change = n.get_double("belt_speed_change", 0.0, FaultConfig::kMaxBeltChange, 0.0);
  f.extrinsic_translation_m =
      n.get_double("extrinsic_translation_m", 0.0, FaultConfig::kMaxExtrinsicM, 0.0);
  f.extrinsic_rotation_deg =
      n.get_double("extrinsic_rotation_deg", 0.0, FaultConfig::kMaxExtrinsicDeg, 0.0);
  f.seed = static_cast<std::uint64_t>(n.get_int("seed", 0, 2147483647, 0));
  for (const TimedKey& k : kTimed) {
    if (!n.has(k.key)) continue;
    const ConfigNode m = n.at(k.key);
    if (!m.is_map())
      m.fail(fmt::format("{} needs a map {{at_s: T{}}}", k.key,
                         k.kind == ValueKind::none ? "" : fmt::format(", {}: ...", k.yaml_value)));
    TimedFault t;
    if (k.kind == ValueKind::none) {
      m.allow_only({"at_s"});
    } else {
      m.allow_only({"at_s", k.yaml_value});
      t.value = m.get_double(k.yaml_value, k.lo, k.hi);
      check_value(k, t.value, [&](const std::string& msg) { m.at(k.yaml_value).fail(msg); });
    }
    t.at_s = m.get_double("at_s", 0.0, FaultConfig::kMaxAtS);
    f.*k.field = t;
  }
  return f;
}

std::uint64_t fault_seed(const FaultConfig& f, std::uint64_t cell_seed) noexcept {
  return f.seed != 0 ? f.seed : cell_seed;
}

hal::CameraFaults camera_faults(const FaultConfig& f, std::uint64_t seed, int camera_index) {
  hal::CameraFaults c;
  c.drop_fraction = f.drop_fraction;
  c.latency_ns = static_cast<hal::TimeNs>(std::llround(f.latency_s * 1e9));
  c.seed = mix(seed, 10 + static_cast<std::uint64_t>(camera_index));
  const TimedFault& stop = camera_index == 0 ? f.kinect_stop : f.webcam_stop;
  if (stop.on()) {
    c.stop_from_ns = to_ns(stop.at_s);
    c.stop_until_ns = to_ns(stop.at_s + stop.value);
  }
  return c;
}

hal::GripperFaults gripper_faults(const FaultConfig& f) {
  hal::GripperFaults g;
  if (f.gripper_silent.on()) {
    g.silent.from_ns = to_ns(f.gripper_silent.at_s);
    g.silent.until_ns = to_ns(f.gripper_silent.at_s + f.gripper_silent.value);
  }
  if (f.gripper_fault.on()) g.fault_at_ns = to_ns(f.gripper_fault.at_s);
  return g;
}

hal::ConveyorFaults conveyor_faults(const FaultConfig& f) {
  hal::ConveyorFaults c;
  if (f.encoder_glitch.on()) {
    c.glitch_at_ns = to_ns(f.encoder_glitch.at_s);
    c.glitch_counts = std::llround(f.encoder_glitch.value);
  }
  if (f.belt_step.on()) {
    c.step_at_ns = to_ns(f.belt_step.at_s);
    c.step_factor = f.belt_step.value;
  }
  return c;
}

hal::JointLinkFaults arm_link_faults(const FaultConfig& f) {
  hal::JointLinkFaults j;
  if (f.arm_link.on()) {
    j.lost.from_ns = to_ns(f.arm_link.at_s);
    j.lost.until_ns = to_ns(f.arm_link.at_s + f.arm_link.value);
  }
  return j;
}

hal::BeltSpeedFaults belt_faults(const FaultConfig& f, std::uint64_t seed) {
  hal::BeltSpeedFaults b;
  b.change = f.belt_speed_change;
  b.seed = mix(seed, 20);
  return b;
}

Eigen::Isometry3d extrinsic_error(const FaultConfig& f, std::uint64_t seed) {
  std::mt19937_64 rng(mix(seed, 30));
  const Eigen::Vector3d t_dir = random_unit(rng), r_axis = random_unit(rng);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = f.extrinsic_translation_m * t_dir;
  T.linear() = Eigen::AngleAxisd(f.extrinsic_rotation_deg * kDeg, r_axis).toRotationMatrix();
  return T;
}

}  // namespace trackpick::model
