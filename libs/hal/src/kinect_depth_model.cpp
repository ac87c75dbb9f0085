#include "trackpick/hal/kinect_depth_model.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace trackpick::hal {
namespace {

// SplitMix64 (Steele, Lea, Flood 2014): small, fast and fully specified, so the noise is the
// same on every platform and standard library
struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() noexcept {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() noexcept {
    return (static_cast<double>(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
};

// standard normal quantiles at (i + 0.5) / N: exact distribution, one table look-up per pixel
// (the sensor model runs on 307k pixels at 30 Hz)
constexpr int kTableBits = 16;
const std::vector<float>& gaussian_table() {
  static const std::vector<float> table = [] {
    const std::size_t n = std::size_t{1} << kTableBits;
    std::vector<float> t(n);
    for (std::size_t i = 0; i < n; ++i) {
      // inverse normal CDF by Newton on erfc from a rough start
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
      double x = 0.0;
      for (int k = 0; k < 60; ++k) {
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * 3.14159265358979323846);
        const double step = (cdf - p) / std::max(pdf, 1e-300);
        x -= std::clamp(step, -1.0, 1.0);
        if (std::abs(step) < 1e-12) break;
      }
      t[i] = static_cast<float>(x);
    }
    return t;
  }();
  return table;
}

}  // namespace

double kinect_sigma_m(const KinectDepthModel& cam, double z_m) noexcept {
  return cam.noise_at_1m_m * z_m * z_m;
}

void apply_kinect_depth_model(const KinectDepthModel& cam, double fx_px, int w, int h,
                              const float* z, float* o, std::uint64_t seed) {
  const double fb = fx_px * cam.baseline_m;  // [px m]
  const double sigma_d =
      cam.noise_at_1m_m * fb;  // disparity sigma [px]: sigma_z = z^2 sigma_d / (f b)
  const double tan_max = std::tan(cam.max_incidence_deg * 3.14159265358979 / 180.0);
  SplitMix64 rng{seed};
  const auto& table = gaussian_table();
  auto gauss = [&]() { return table[rng.next() >> (64 - kTableBits)]; };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const double zi = z[i];
      if (!(zi >= cam.min_range_m && zi <= cam.max_range_m)) {
        o[i] = 0.f;
        continue;
      }
      // incidence from the depth gradient: a plane seen at angle a from the ray changes depth by
      // about z tan(a) / f per pixel; depth edges look like grazing surfaces and drop out too
      const int ul = u > 0 ? u - 1 : u, ur = u + 1 < w ? u + 1 : u;
      const int vu = v > 0 ? v - 1 : v, vd = v + 1 < h ? v + 1 : v;
      const double zl = z[static_cast<std::size_t>(v) * w + ul],
                   zr = z[static_cast<std::size_t>(v) * w + ur];
      const double zu = z[static_cast<std::size_t>(vu) * w + u],
                   zd = z[static_cast<std::size_t>(vd) * w + u];
      const double gu = (zr - zl) / std::max(1, ur - ul), gv = (zd - zu) / std::max(1, vd - vu);
      const double tan_inc = std::sqrt(gu * gu + gv * gv) * fx_px / zi;
      if (tan_inc > tan_max) {
        o[i] = 0.f;
        continue;
      }
      double d = fb / zi;
      if (cam.depth_noise) d += sigma_d * gauss();
      if (cam.disparity_step_px > 0.0)
        d = std::round(d / cam.disparity_step_px) * cam.disparity_step_px;
      const double zo = d > 0.0 ? fb / d : 0.0;
      o[i] = (zo >= cam.min_range_m && zo <= cam.max_range_m) ? static_cast<float>(zo) : 0.f;
    }
  }
}

}  // namespace trackpick::hal
