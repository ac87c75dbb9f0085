// The held part's turn from its outline (see outline_angle.hpp).
#include "trackpick/grasp/outline_angle.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "trackpick/common/error.hpp"

namespace trackpick::grasp {
namespace {

constexpr double kBinDeg = 180.0 / kOutlineBins;
constexpr float kMinEdge = 0.05f;         // edge strength of a blurred 0/1 mask counted as outline
constexpr double kMaskBlurPx = 2.0;       // the mask's blur before its gradient
constexpr double kTensorSigmaPx = 6.0;    // the structure tensor's window (sigma)
constexpr int kSmoothBins = 8;            // the histogram's Gaussian smoothing, +-8 bins ...
constexpr double kSmoothSigmaBins = 2.0;  // ... sigma 2 bins (1 deg)

void check_sizes(std::size_t a, std::size_t b, std::size_t c) {
  if (a != b || a != c)
    throw Error("outline angle: " + std::to_string(a) + " histograms, " + std::to_string(b) +
                " skews and " + std::to_string(c) + " reference flags");
}

}  // namespace

OutlineSettings outline_variant(int variant) {
  OutlineSettings s;
  if (variant == 1) {
    s.finger_value = 0;
    s.largest_only = false;
  } else if (variant != 0) {
    throw Error("outline angle: no variant " + std::to_string(variant) + " (0 or 1)");
  }
  return s;
}

OutlineHistogram outline_histogram(const ImageView& rgb, const OutlineSettings& s) {
  if (rgb.channels != 3 || !rgb.data || rgb.width < 8 || rgb.height < 8)
    throw Error("outline angle: needs an RGB frame of at least 8 x 8 pixels");
  const cv::Mat img(rgb.height, rgb.width, CV_8UC3, const_cast<std::uint8_t*>(rgb.data),
                    rgb.stride);
  cv::Mat hsv;
  cv::cvtColor(img, hsv, cv::COLOR_RGB2HSV);
  cv::Mat ch[3];
  cv::split(hsv, ch);
  cv::Mat mask = (ch[1] > s.min_saturation) & (ch[2] > s.min_value);
  if (s.largest_only) {
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8);
    int best = 0, area = 0;
    for (int l = 1; l < n; ++l)
      if (stats.at<int>(l, cv::CC_STAT_AREA) > area) {
        area = stats.at<int>(l, cv::CC_STAT_AREA);
        best = l;
      }
    mask = labels == best;
    if (best == 0) mask.setTo(0);
  }
  cv::Mat near_dark;
  if (s.finger_value > 0)
    cv::dilate(ch[2] < s.finger_value, near_dark, cv::Mat(), cv::Point(-1, -1), 4);
  cv::Mat m, gx, gy;
  mask.convertTo(m, CV_32F, 1.0 / 255);
  cv::GaussianBlur(m, m, cv::Size(0, 0), kMaskBlurPx);
  cv::Sobel(m, gx, CV_32F, 1, 0, 3);
  cv::Sobel(m, gy, CV_32F, 0, 1, 3);
  // the edge's direction from the structure tensor averaged over a window: a straight edge a few
  // degrees off the pixel grid is a staircase whose local gradients point along the grid (they
  // would hold a small turn at zero); averaged over several steps the tensor points across the
  // edge itself
  cv::Mat jxx = gx.mul(gx), jyy = gy.mul(gy), jxy = gx.mul(gy);
  for (cv::Mat* j : {&jxx, &jyy, &jxy}) cv::GaussianBlur(*j, *j, cv::Size(0, 0), kTensorSigmaPx);
  std::array<double, kOutlineBins> raw{};
  constexpr int kBorder = 3;  // the frame's edge is not the part's
  for (int r = kBorder; r < m.rows - kBorder; ++r) {
    const float* x = gx.ptr<float>(r);
    const float* y = gy.ptr<float>(r);
    const float* txx = jxx.ptr<float>(r);
    const float* tyy = jyy.ptr<float>(r);
    const float* txy = jxy.ptr<float>(r);
    const std::uint8_t* dark = near_dark.empty() ? nullptr : near_dark.ptr<std::uint8_t>(r);
    for (int c = kBorder; c < m.cols - kBorder; ++c) {
      if (dark && dark[c]) continue;
      const float mag = std::hypot(x[c], y[c]);
      if (mag < kMinEdge) continue;
      // the tensor's main axis, an orientation in (-90, 90] deg, taken to [0, 180)
      double th = 0.5 * std::atan2(2.0 * txy[c], static_cast<double>(txx[c]) - tyy[c]);
      if (th < 0) th += M_PI;
      const double f = std::min(th / M_PI, 1.0 - 1e-12) * kOutlineBins;
      const int b = static_cast<int>(f);
      const double w = f - b;
      raw[static_cast<std::size_t>(b)] += mag * (1 - w);
      raw[static_cast<std::size_t>((b + 1) % kOutlineBins)] += mag * w;
    }
  }
  OutlineHistogram h{};
  double sum = 0;
  for (int b = 0; b < kOutlineBins; ++b) {
    double v = 0;
    for (int k = -kSmoothBins; k <= kSmoothBins; ++k)
      v += raw[static_cast<std::size_t>((b + k + kOutlineBins) % kOutlineBins)] *
           std::exp(-k * k / (2 * kSmoothSigmaBins * kSmoothSigmaBins));
    h[static_cast<std::size_t>(b)] = static_cast<float>(v);
    sum += v;
  }
  if (sum > 0)
    for (float& v : h) v = static_cast<float>(v / sum);
  return h;
}

double outline_turn_deg(const OutlineHistogram& h, const OutlineHistogram& ref, double range_deg,
                        double* match) {
  if (match) *match = 0;
  const int R =
      std::clamp(static_cast<int>(std::lround(range_deg / kBinDeg)), 1, kOutlineBins / 2 - 1);
  std::vector<double> c(static_cast<std::size_t>(2 * R + 1));
  for (int s = -R; s <= R; ++s) {
    double a = 0;
    for (int b = 0; b < kOutlineBins; ++b)
      a += static_cast<double>(h[static_cast<std::size_t>(b)]) *
           ref[static_cast<std::size_t>((b - s + 2 * kOutlineBins) % kOutlineBins)];
    c[static_cast<std::size_t>(s + R)] = a;
  }
  const auto k = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
  if (c[static_cast<std::size_t>(k)] <= 0) return 0.0;  // an empty histogram
  if (match) {
    double hh = 0, rr = 0;
    for (std::size_t b = 0; b < h.size(); ++b) {
      hh += static_cast<double>(h[b]) * h[b];
      rr += static_cast<double>(ref[b]) * ref[b];
    }
    *match = c[static_cast<std::size_t>(k)] / std::sqrt(hh * rr);
  }
  double off = 0;
  if (k > 0 && k < 2 * R) {
    const double y0 = c[static_cast<std::size_t>(k - 1)], y1 = c[static_cast<std::size_t>(k)],
                 y2 = c[static_cast<std::size_t>(k + 1)];
    const double d = y0 - 2 * y1 + y2;
    if (d < 0) off = 0.5 * (y0 - y2) / d;
  }
  return (k - R + off) * kBinDeg;
}

OutlineAngle fit_outline_angle(std::span<const OutlineHistogram> h,
                               std::span<const double> skew_deg, std::span<const bool> reference,
                               int variant, int without) {
  check_sizes(h.size(), skew_deg.size(), reference.size());
  OutlineAngle fit;
  fit.variant = variant;
  std::array<double, kOutlineBins> ref{};
  int n_ref = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (static_cast<int>(i) == without || !reference[i]) continue;
    ++n_ref;
    for (std::size_t b = 0; b < ref.size(); ++b) ref[b] += h[i][b];
  }
  if (n_ref == 0) throw Error("outline angle: no correctly held image to make the reference");
  for (std::size_t b = 0; b < ref.size(); ++b)
    fit.reference[b] = static_cast<float>(ref[b] / n_ref);
  // least squares of the skews on the turns
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (static_cast<int>(i) == without) continue;
    const double x = outline_turn_deg(h[i], fit.reference), y = skew_deg[i];
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++n;
  }
  if (n < 3) throw Error("outline angle: fewer than 3 images to fit");
  const double vx = sxx - sx * sx / n;
  if (!(vx > 1e-9 * n)) throw Error("outline angle: the turns of the images do not vary");
  fit.slope = (sxy - sx * sy / n) / vx;
  fit.bias = (sy - fit.slope * sx) / n;
  fit.n_train = n;
  return fit;
}

OutlineLoo outline_angle_loo(std::span<const OutlineHistogram> h, std::span<const double> skew_deg,
                             std::span<const bool> reference, int variant) {
  check_sizes(h.size(), skew_deg.size(), reference.size());
  OutlineLoo out;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const OutlineAngle fit =
        fit_outline_angle(h, skew_deg, reference, variant, static_cast<int>(i));
    double match = 0;
    const double t = outline_turn_deg(h[i], fit.reference, 30, &match);
    out.estimate_deg.push_back(fit.slope * t + fit.bias);
    out.match.push_back(match);
  }
  return out;
}

}  // namespace trackpick::grasp
