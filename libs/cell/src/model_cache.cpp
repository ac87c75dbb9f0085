#include "trackpick/cell/model_cache.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "trackpick/common/error.hpp"

namespace trackpick::cell {

std::string default_cache_dir() {
  if (const char* e = std::getenv("TRACKPICK_CACHE"); e && *e) return e;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/trackpick";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/trackpick";
  return ".trackpick-cache";
}

namespace {

// FNV-1a over the bytes
void mix(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
}

std::uint64_t cache_key(const std::vector<std::string>& files, const perception::DbParams& params) {
  std::uint64_t h = 1469598103934665603ull;
  const std::string p =
      fmt::format("v{} r{} s{} d{} u{} vox{} n{} K{} {} {} {} {}x{}",
                  perception::ModelDb::kFormatVersion, params.radius_m, params.step_deg,
                  perception::descriptor_name(params.descriptor), static_cast<int>(params.units),
                  params.voxel_m, params.normal_radius_m, params.camera.fx, params.camera.fy,
                  params.camera.cx, params.camera.cy, params.camera.width, params.camera.height);
  mix(h, p.data(), p.size());
  for (const auto& f : files) {
    const std::string name = std::filesystem::path(f).filename().string();
    mix(h, name.data(), name.size());
    std::ifstream in(f, std::ios::binary);
    if (!in) throw Error("cannot read mesh " + f);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    mix(h, bytes.data(), bytes.size());
  }
  return h;
}

}  // namespace

perception::ModelDb load_or_build_model_db(const std::string& models_dir,
                                           const perception::DbParams& params,
                                           const std::string& cache_dir,
                                           const perception::ProgressFn& progress, bool* built) {
  const auto files = perception::list_mesh_files(models_dir);
  if (files.empty()) throw Error("no CAD meshes (STL, PLY, OBJ) in " + models_dir);
  const std::string key = fmt::format("{:016x}", cache_key(files, params));
  const std::filesystem::path path = std::filesystem::path(cache_dir) / ("models-" + key + ".tpdb");
  if (built) *built = false;
  if (std::filesystem::exists(path)) {
    try {
      return perception::load_model_db(path.string(), params);
    } catch (const std::exception& e) {
      spdlog::warn("model DB cache {} unusable ({}); rebuilding", path.string(), e.what());
    }
  }
  perception::ModelDb db = perception::build_model_db(models_dir, params, progress);
  if (built) *built = true;
  std::error_code ec;
  std::filesystem::create_directories(cache_dir, ec);
  const std::string tmp = path.string() + ".tmp." + std::to_string(::getpid());
  try {
    perception::save_model_db(tmp, db);
    std::filesystem::rename(tmp, path);
  } catch (const std::exception& e) {
    std::filesystem::remove(tmp, ec);
    spdlog::warn("model DB not cached in {}: {}", cache_dir, e.what());
  }
  return db;
}

}  // namespace trackpick::cell
