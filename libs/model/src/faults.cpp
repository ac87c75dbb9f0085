#include "trackpick/model/faults.hpp"

#include <fmt/format.h>

#include <cmath>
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

}  // namespace

bool FaultConfig::any() const noexcept {
  return drop_fraction > 0 || latency_s > 0 || belt_speed_change > 0 ||
         extrinsic_translation_m > 0 || extrinsic_rotation_deg > 0;
}

FaultConfig parse_fault_spec(const std::string& text) {
  FaultConfig f;
  if (text.empty() || text == "none") return f;
  std::stringstream ss(text);
  std::string item;
  bool seen[5] = {false, false, false, false, false};
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error(fmt::format(
          "--faults: '{}' is not key=value (keys: drop, latency, belt, extrinsic, seed; e.g. "
          "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1)",
          item));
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
      throw Error(fmt::format(
          "--faults: unknown fault '{}' in '{}' (valid: drop, latency, belt, extrinsic, seed)", key,
          item));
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
  if (f.seed != 0) add(fmt::format("seed={}", f.seed));
  return out;
}

FaultConfig read_fault_config(const ConfigNode& n) {
  n.allow_only({"drop_fraction", "latency_s", "belt_speed_change", "extrinsic_translation_m",
                "extrinsic_rotation_deg", "seed"});
  FaultConfig f;
  f.drop_fraction = n.get_double("drop_fraction", 0.0, FaultConfig::kMaxDrop, 0.0);
  f.latency_s = n.get_double("latency_s", 0.0, FaultConfig::kMaxLatencyS, 0.0);
  f.belt_speed_change = n.get_double("belt_speed_change", 0.0, FaultConfig::kMaxBeltChange, 0.0);
  f.extrinsic_translation_m =
      n.get_double("extrinsic_translation_m", 0.0, FaultConfig::kMaxExtrinsicM, 0.0);
  f.extrinsic_rotation_deg =
      n.get_double("extrinsic_rotation_deg", 0.0, FaultConfig::kMaxExtrinsicDeg, 0.0);
  f.seed = static_cast<std::uint64_t>(n.get_int("seed", 0, 2147483647, 0));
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
  return c;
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
