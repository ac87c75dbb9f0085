// Grasp dataset folder: manifest I/O and validation, rendering through a GraspImageRenderer.
#include "trackpick/grasp/verifier_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "json_number.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/common/seed.hpp"

namespace trackpick::grasp {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr const char* kFormat = "trackpick-grasp-dataset";
constexpr int kRenderDraws = 3;  // draws of one request before it is skipped

constexpr std::uint64_t mix(std::uint64_t x) {
  return splitmix64(x);
}  // independent per-image seeds
// webcam sensor noise, seeded (OpenCV's RNG is fast enough for 300k pixels a frame)
void add_gaussian_noise(Image8& img, double sigma, std::uint64_t seed) {
  cv::Mat m(1, static_cast<int>(img.pixels.size()), CV_8UC1, img.pixels.data());
  cv::Mat noise(m.size(), CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  m.convertTo(f, CV_32FC1);
  f += noise;
  f.convertTo(m, CV_8UC1);  // saturating
}
}  // namespace

std::vector<std::string> GraspDataset::part_types() const {
  std::vector<std::string> out;
  for (const auto& s : samples)
    if (std::find(out.begin(), out.end(), s.part_type) == out.end()) out.push_back(s.part_type);
  return out;
}

std::string GraspDataset::image_path(std::size_t i) const {
  return (fs::path(dir) / samples.at(i).file).string();
}

GraspDataset load_grasp_dataset(const std::string& dir) {
  const std::string file = (fs::path(dir) / "manifest.json").string();
  std::ifstream in(file);
  if (!in)
    throw ConfigError(file, "",
                      "cannot open dataset manifest (is " + dir + " a grasp dataset folder?)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw ConfigError(file, "", std::string("malformed JSON: ") + e.what());
  }
  auto need = [&](const json& o, const char* key, const std::string& where) -> const json& {
    if (!o.is_object() || !o.contains(key)) throw ConfigError(file, where + key, "missing");
    return o.at(key);
  };
  try {
    if (need(j, "format", "") != kFormat)
      throw ConfigError(file, "format", "expected \"" + std::string(kFormat) + "\"");
    if (need(j, "version", "") != 1)
      throw ConfigError(file, "version", "unsupported version (expected 1)");
    GraspDataset ds;
    ds.dir = dir;
    ds.generator = need(j, "generator", "").get<std::string>();
    ds.synthetic = need(j, "synthetic", "").get<bool>();
    ds.seed = detail::json_number<std::uint64_t>(need(j, "seed", ""));
    const json& samples = need(j, "samples", "");
    if (!samples.is_array() || samples.empty())
      throw ConfigError(file, "samples", "must be a non-empty array");
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const json& s = samples[i];
      const std::string where = "samples[" + std::to_string(i) + "].";
      GraspSample g;
      g.file = need(s, "file", where).get<std::string>();
      g.part_type = need(s, "part_type", where).get<std::string>();
      if (g.part_type.empty()) throw ConfigError(file, where + "part_type", "empty");
      g.stable_pose = detail::json_number_or(s, "stable_pose", -1);
      g.pose_class = detail::json_number_or(s, "pose_class", -1);
      if ((g.stable_pose < 0) != (g.pose_class < 0))
        throw ConfigError(file, where + "pose_class",
                          "stable_pose and pose_class must both be given (>= 0) or both omitted");
      try {
        g.label = parse_grasp_label(need(s, "label", where).get<std::string>());
      } catch (const ConfigError&) {
        throw;
      } catch (const Error& e) {
        throw ConfigError(file, where + "label", e.what());
      }
      const json& skew = need(s, "skew_deg", where);
      g.skew_deg = skew.is_null() ? std::numeric_limits<double>::quiet_NaN()
                                  : detail::json_number<double>(skew);
      if (is_pose(g.label) && !std::isfinite(g.skew_deg))
        throw ConfigError(file, where + "skew_deg",
                          "a " + std::string(to_string(g.label)) + " sample needs a finite skew");
      if (g.label == GraspLabel::clockwise && !(g.skew_deg > 0))
        throw ConfigError(file, where + "skew_deg",
                          "cw sample with skew <= 0 (positive = clockwise)");
      if (g.label == GraspLabel::counter_clockwise && !(g.skew_deg < 0))
        throw ConfigError(file, where + "skew_deg",
                          "ccw sample with skew >= 0 (positive = clockwise)");
      if (s.contains("offset_m")) {
        const json& o = s.at("offset_m");
        if (!o.is_array() || o.size() != 2)
          throw ConfigError(file, where + "offset_m", "expected [x, y] in metres");
        g.offset_x_m = detail::json_number<double>(o[0]);
        g.offset_y_m = detail::json_number<double>(o[1]);
      }
      g.light = detail::json_number_or(s, "light", 1.0);
      g.noise_sigma = detail::json_number_or(s, "noise_sigma", 0.0);
      g.seed = detail::json_number_or(s, "seed", std::uint64_t{0});
      auto opt_num = [&](const char* key) {
        return s.contains(key) && s.at(key).is_number() ? s.at(key).get<double>()
                                                        : std::numeric_limits<double>::quiet_NaN();
      };
      g.commanded_skew_deg = opt_num("commanded_skew_deg");
      g.tilt_deg = opt_num("tilt_deg");
      g.grip_force = opt_num("grip_force");
      if (!fs::exists(fs::path(dir) / g.file))
        throw ConfigError(file, where + "file", "image '" + g.file + "' not found");
      ds.samples.push_back(std::move(g));
    }
    return ds;
  } catch (const json::exception& e) {
    throw ConfigError(file, "", std::string("wrong type: ") + e.what());
  }
}

void save_grasp_manifest(const GraspDataset& ds) {
  fs::create_directories(ds.dir);
  json j;
  j["format"] = kFormat;
  j["version"] = 1;
  j["generator"] = ds.generator;
  j["synthetic"] = ds.synthetic;
  j["seed"] = ds.seed;
  j["image_width"] = kWebcamWidth;
  j["image_height"] = kWebcamHeight;
  j["skew_convention"] =
      "skew_deg: part yaw in the gripper vs the taught grasp, positive = clockwise in the image";
  json arr = json::array();
  for (const auto& s : ds.samples) {
    json o;
    o["file"] = s.file;
    o["part_type"] = s.part_type;
    if (s.stable_pose >= 0) {
      o["stable_pose"] = s.stable_pose;
      o["pose_class"] = s.pose_class;
    }
    o["label"] = std::string(to_string(s.label));
    o["skew_deg"] = std::isfinite(s.skew_deg) ? json(s.skew_deg) : json(nullptr);
    o["offset_m"] = {s.offset_x_m, s.offset_y_m};
    o["light"] = s.light;
    o["noise_sigma"] = s.noise_sigma;
    o["seed"] = s.seed;
    if (std::isfinite(s.commanded_skew_deg)) o["commanded_skew_deg"] = s.commanded_skew_deg;
    if (std::isfinite(s.tilt_deg)) o["tilt_deg"] = s.tilt_deg;
    if (std::isfinite(s.grip_force)) o["grip_force"] = s.grip_force;
    arr.push_back(std::move(o));
  }
  j["samples"] = std::move(arr);
  if (!ds.skipped.empty()) j["skipped"] = ds.skipped;
  const std::string file = (fs::path(ds.dir) / "manifest.json").string();
  std::ofstream out(file);
  if (!out) throw Error(file + ": cannot write manifest");
  out << j.dump(1) << "\n";
  if (!out) throw Error(file + ": write failed");
}

namespace {
std::vector<std::pair<std::string, GraspRendererFactory>>& renderers() {
  static std::vector<std::pair<std::string, GraspRendererFactory>> r;
  return r;
}
}  // namespace

void register_grasp_renderer(const std::string& name, GraspRendererFactory factory) {
  for (auto& [n, f] : renderers())
    if (n == name) {
      f = std::move(factory);
      return;
    }
  renderers().emplace_back(name, std::move(factory));
}

std::unique_ptr<GraspImageRenderer> make_grasp_renderer(const std::string& name,
                                                        const std::string& config) {
  std::string known;
  for (auto& [n, f] : renderers()) {
    if (n == name) return f(config);
    known += (known.empty() ? "" : ", ") + n;
  }
  throw Error("no grasp image renderer '" + name +
              "' registered (available: " + (known.empty() ? "none" : known) + ")" +
              (name == "sim" ? "; the simulated cell's renderer is not wired in yet" : ""));
}

GraspDataset render_grasp_dataset(GraspImageRenderer& renderer, const GraspDatasetSpec& spec,
                                  const std::string& out_dir,
                                  const std::function<void(int, int)>& progress) {
  if (spec.per_type < 8)
    throw Error("dataset: --per-class must be at least 8 (got " + std::to_string(spec.per_type) +
                ")");
  if (!(spec.skew_min_deg > spec.correct_max_deg) || !(spec.skew_max_deg >= spec.skew_min_deg))
    throw Error("dataset: skew ranges must satisfy correct_max < skew_min <= skew_max");
  const std::vector<std::string> types = renderer.part_types();
  if (types.empty()) throw Error("dataset: renderer offers no part types");
  GraspDataset ds;
  ds.dir = out_dir;
  ds.generator = renderer.name();
  ds.synthetic = renderer.synthetic();
  ds.seed = spec.seed;
  const int n_neg =
      std::max(1, static_cast<int>(std::lround(spec.per_type * spec.negative_fraction)));
  const int total = static_cast<int>(types.size()) * spec.per_type;
  int done = 0;
  std::uint64_t serial = 0;
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (const std::string& type : types) {
    fs::create_directories(fs::path(out_dir) / type);
    // every pose class the renderer grasps gets the same share of each label (negatives too:
    // a negative is a grasp of some pose that holds nothing)
    const std::vector<std::vector<int>> classes = renderer.pose_classes(type);
    const int n_classes = std::max<int>(1, static_cast<int>(classes.size()));
    for (const auto& c : classes)
      if (c.empty()) throw Error("dataset: renderer gives an empty pose class for " + type);
    for (int i = 0; i < spec.per_type; ++i, ++serial) {
      GraspRenderRequest rq;
      rq.part_type = type;
      rq.label = i < n_neg ? GraspLabel::negative : kPoseLabels[(i - n_neg) % 3];
      const int cls = i < n_neg ? i % n_classes : ((i - n_neg) / 3) % n_classes;
      rq.seed = mix(spec.seed * 0x100000001b3ULL + serial);
      std::mt19937_64 rng(rq.seed);
      auto uni = [&](double a, double b) {
        return std::uniform_real_distribution<double>(a, b)(rng);
      };
      if (!classes.empty()) {
        const auto& poses = classes[static_cast<std::size_t>(cls)];
        rq.stable_pose =
            poses[std::uniform_int_distribution<std::size_t>(0, poses.size() - 1)(rng)];
        const int n_eq = std::max(1, renderer.equivalents(type, rq.stable_pose));
        rq.equivalent = std::uniform_int_distribution<int>(0, n_eq - 1)(rng);
      }
      double skew_deg = std::numeric_limits<double>::quiet_NaN();
      switch (rq.label) {
        case GraspLabel::negative:
          rq.negative =
              (i % 2 == 0) ? NegativeKind::empty_gripper : NegativeKind::part_outside_fingers;
          break;
        case GraspLabel::correct:
          skew_deg = uni(-spec.correct_max_deg, spec.correct_max_deg);
          break;
        case GraspLabel::clockwise:
          skew_deg = uni(spec.skew_min_deg, spec.skew_max_deg);
          break;
        case GraspLabel::counter_clockwise:
          skew_deg = -uni(spec.skew_min_deg, spec.skew_max_deg);
          break;
      }
      rq.skew_rad = std::isfinite(skew_deg) ? skew_deg * kDeg : 0.0;
      if (is_pose(rq.label) && renderer.yaw_symmetric(type, rq.stable_pose))
        rq.label = GraspLabel::correct;
      rq.offset_x_m = uni(-spec.offset_max_m, spec.offset_max_m);
      rq.offset_y_m = uni(-spec.offset_max_m, spec.offset_max_m);
      rq.light = uni(spec.light_min, spec.light_max);
      rq.belt_phase_m = uni(0.0, 1.0);
      rq.correct_max_rad = spec.correct_max_deg * kDeg;
      rq.skew_min_rad = spec.skew_min_deg * kDeg;
      rq.skew_max_rad = spec.skew_max_deg * kDeg;
      const double sigma = uni(spec.noise_min, spec.noise_max);
      // a physical renderer may fail to realise a request (the fingers knock the part into
      // another hold): new draws of the part's place on the belt, then the request is skipped
      // and listed in the manifest
      Image8 img;
      std::string failures;
      for (int draw = 0; draw < kRenderDraws && img.pixels.empty(); ++draw) {
        try {
          img = renderer.render(rq);
        } catch (const Error& e) {
          failures += (failures.empty() ? "" : " | ") + std::string(e.what());
          rq.seed = mix(rq.seed ^ 0xD1A7ull);
          rq.belt_phase_m = uni(0.0, 1.0);
        }
      }
      if (img.pixels.empty()) {
        ds.skipped.push_back(type + " pose " + std::to_string(rq.stable_pose) + " " +
                             std::string(to_string(rq.label)) + ": " + failures);
        if (progress) progress(++done, total);
        continue;
      }
      check_webcam_frame(img.view(), "renderer '" + renderer.name() + "'");
      add_gaussian_noise(img, sigma, rng());
      char name[64];
      if (rq.stable_pose >= 0)
        std::snprintf(name, sizeof name, "p%d_%s_%04d.png", rq.stable_pose,
                      std::string(to_string(rq.label)).c_str(), i);
      else
        std::snprintf(name, sizeof name, "%s_%04d.png", std::string(to_string(rq.label)).c_str(),
                      i);
      GraspSample s;
      s.file = (fs::path(type) / name).string();
      s.part_type = type;
      s.stable_pose = rq.stable_pose;
      s.pose_class = rq.stable_pose >= 0 ? renderer.pose_class(type, rq.stable_pose) : -1;
      if (rq.stable_pose >= 0 && s.pose_class < 0)
        throw Error("dataset: renderer gives no pose class for " + type + " stable pose " +
                    std::to_string(rq.stable_pose));
      s.label = rq.label;
      s.skew_deg = skew_deg;
      s.offset_x_m = rq.offset_x_m;
      s.offset_y_m = rq.offset_y_m;
      s.light = rq.light;
      s.noise_sigma = sigma;
      s.seed = rq.seed;
      GraspRenderTruth truth;
      if (renderer.last_truth(truth)) {
        if (truth.label != rq.label)
          throw Error("renderer '" + renderer.name() + "' showed a " +
                      std::string(to_string(truth.label)) + " grasp for a " +
                      std::string(to_string(rq.label)) + " request");
        if (is_pose(rq.label)) {
          s.skew_deg = truth.skew_rad / kDeg;
          s.offset_x_m = truth.offset_x_m;
          s.offset_y_m = truth.offset_y_m;
          s.commanded_skew_deg = truth.commanded_skew_rad / kDeg;
          s.tilt_deg = truth.tilt_rad / kDeg;
        }
        s.grip_force = truth.grip_force;
      }
      save_image((fs::path(out_dir) / s.file).string(), img);
      ds.samples.push_back(std::move(s));
      if (progress) progress(++done, total);
    }
  }
  save_grasp_manifest(ds);
  return ds;
}

}  // namespace trackpick::grasp
