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
  // incidence from the depth gradient: a plane seen at angle a from the ray changes depth by
  // about z tan(a) / f per pixel, so tan(a) > tan_max  <=>  |grad z|^2 f^2 > tan_max^2 z^2 (no
  // sqrt or division per pixel); depth edges look like grazing surfaces and drop out too
  const double k2 = tan_max * tan_max / (fx_px * fx_px);
  const bool quantize = cam.disparity_step_px > 0.0;
  const double step = quantize ? cam.disparity_step_px : 1.0, inv_step = 1.0 / step;
  const double zmin = cam.min_range_m, zmax = cam.max_range_m;
  SplitMix64 rng{seed};
  const float* table = gaussian_table().data();
  // quantized disparities n * step inside the range map to depths through a table (no division)
  const double n_lo = quantize ? std::ceil(fb / zmax * inv_step) : 0.0,
               n_hi = quantize ? std::floor(fb / zmin * inv_step) : -1.0;
  const bool use_table = quantize && n_hi >= n_lo && n_hi - n_lo < 65536.0;
  thread_local std::vector<float> depth_of;
  if (use_table) {
    depth_of.resize(static_cast<std::size_t>(n_hi - n_lo) + 1);
    for (std::size_t i = 0; i < depth_of.size(); ++i) {
      const double zo = fb / ((n_lo + static_cast<double>(i)) * step);
      depth_of[i] = (zo >= zmin && zo <= zmax) ? static_cast<float>(zo) : 0.f;
    }
  }
  const auto n0 = static_cast<std::int64_t>(n_lo), n1 = static_cast<std::int64_t>(n_hi);
  const std::size_t W = static_cast<std::size_t>(w);
  for (int v = 0; v < h; ++v) {
    const float* row = z + static_cast<std::size_t>(v) * W;
    const float* up = z + static_cast<std::size_t>(v > 0 ? v - 1 : v) * W;
    const float* down = z + static_cast<std::size_t>(v + 1 < h ? v + 1 : v) * W;
    const double sv =
        (v > 0 && v + 1 < h) ? 0.5 : 1.0;  // central difference inside, one-sided at the border
    float* out = o + static_cast<std::size_t>(v) * W;
    for (int u = 0; u < w; ++u) {
      const double zi = row[u];
      if (!(zi >= zmin && zi <= zmax)) {
        out[u] = 0.f;
        continue;
      }
      const int ul = u > 0 ? u - 1 : u, ur = u + 1 < w ? u + 1 : u;
      const double gu = (static_cast<double>(row[ur]) - row[ul]) * (ur - ul == 2 ? 0.5 : 1.0);
      const double gv = (static_cast<double>(down[u]) - up[u]) * sv;
      if (gu * gu + gv * gv > k2 * zi * zi) {
        out[u] = 0.f;
        continue;
      }
      double d = fb / zi;
      if (cam.depth_noise) d += sigma_d * table[rng.next() >> (64 - kTableBits)];
      if (use_table) {
        // round half up (d > 0 but for absurd noise: then n is out of the table, invalid)
        const auto n = static_cast<std::int64_t>(d * inv_step + 0.5);
        out[u] = (n >= n0 && n <= n1) ? depth_of[static_cast<std::size_t>(n - n0)] : 0.f;
        continue;
      }
      if (quantize) d = std::round(d * inv_step) * step;
      const double zo = d > 0.0 ? fb / d : 0.0;
      out[u] = (zo >= zmin && zo <= zmax) ? static_cast<float>(zo) : 0.f;
    }
  }
}

}  // namespace trackpick::hal
