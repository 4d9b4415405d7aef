#include "perception/image_corruption.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace servobench {
namespace {

void RequireBgr(const cv::Mat* bgr, const char* who) {
  if (bgr == nullptr || bgr->empty() || bgr->type() != CV_8UC3) {
    throw std::invalid_argument(std::string(who) + ": the image must be a non-empty CV_8UC3 (BGR) image");
  }
}

// a finite, non-negative parameter; the message names it and its value
void RequireNonNegative(double value, const char* who, const char* name) {
  if (!(value >= 0 && std::isfinite(value))) {
    throw std::invalid_argument(std::string(who) + ": " + name + " (" + std::to_string(value) +
                                ") must be finite and non-negative");
  }
}

uchar RoundToDn(double value) {
  // lrint rounds half to even in the default rounding mode: shot noise at a gain of 1/2 DN
  // lands on half DNs, and rounding those always up would bias the mean by 1/4 DN
  return static_cast<uchar>(std::clamp<long>(std::lrint(value), 0, 255));
}

// the standard normal's quantile, Acklam's rational approximation (relative error under
// 1.2e-9, far below a DN): one uniform a draw and no rejection, under half of
// std::normal_distribution's time
double StandardNormalQuantile(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double kTail = 0.02425;
  if (p < kTail || p > 1 - kTail) {
    const double q = std::sqrt(-2 * std::log(p < kTail ? p : 1 - p));
    const double z = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
                     ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    return p < kTail ? z : -z;
  }
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

// Poisson(mean) by inverse transform of a 32-bit uniform u: the count is k_first + i for
// the first i with u ≤ last_u[i] (P(N ≤ k_first + i)·2³² − 1, the last 2³² − 1), found
// from guide[u·size/2³²] (Chen & Asau's guide table) in about one step. Exact but for
// probabilities rounded to 2⁻³² and tails below 2⁻⁴⁰ cut: std::poisson_distribution's
// rejection takes ~100 ns a draw, 90 ms for a 640×480 image.
struct PoissonTable {
  int k_first = 0;
  std::vector<uint32_t> last_u, guide;
  // too wide a table (a tiny gain): std::poisson_distribution instead
  bool use_std = false;
  std::poisson_distribution<int> std_poisson;
};

// wider tables (means beyond ~7e4 electrons, a gain under 0.0035 DN/e at 255 DN) would cost
// more to build and hold than the slow draws they save
constexpr int kMaxPoissonTable = 4096;

PoissonTable MakePoissonTable(double mean) {
  PoissonTable t;
  constexpr double kNegligible = 0x1p-40;   // under 2⁻³²'s resolution
  const int mode = static_cast<int>(std::floor(mean));
  const double p_mode = std::exp(mode * std::log(mean) - mean - std::lgamma(mode + 1.0));
  // down from the mode to the first negligible count, then up, by P(k+1) = P(k)·mean/(k+1)
  int k = mode;
  double p = p_mode;
  while (k > 0 && p * k / mean >= kNegligible && mode - k < kMaxPoissonTable) p *= k / mean, --k;
  std::vector<double> pmf;
  for (; k <= mode || p >= kNegligible; p *= mean / (k + 1), ++k) {
    if (pmf.empty()) t.k_first = k;
    pmf.push_back(p);
    if (static_cast<int>(pmf.size()) > kMaxPoissonTable) {
      t.use_std = true;
      t.std_poisson = std::poisson_distribution<int>(mean);
      return t;
    }
  }
  double total = 0;
  for (double q : pmf) total += q;
  // cumulative thresholds; counts that no u reaches (a mass rounded to 0) are dropped at
  // the start and end
  double cumulative = 0;
  for (size_t i = 0; i < pmf.size(); ++i) {
    cumulative += pmf[i] / total;
    const double threshold = std::min(std::round(cumulative * 0x1p32), 0x1p32);
    if (threshold < 1) {
      ++t.k_first;
      continue;
    }
    t.last_u.push_back(static_cast<uint32_t>(threshold - 1));
    if (threshold == 0x1p32) break;
  }
  t.last_u.back() = UINT32_MAX;
  const uint64_t size = t.last_u.size();
  t.guide.resize(size);
  size_t i = 0;
  for (uint64_t m = 0; m < size; ++m) {
    const uint64_t first_u = ((m << 32) + size - 1) / size;   // the bucket's smallest u
    while (t.last_u[i] < first_u) ++i;
    t.guide[m] = static_cast<uint32_t>(i);
  }
  return t;
}

int DrawPoisson(PoissonTable& t, uint32_t u, std::mt19937_64& rng) {
  if (t.use_std) return t.std_poisson(rng);
  uint32_t i = t.guide[(static_cast<uint64_t>(u) * t.last_u.size()) >> 32];
  while (u > t.last_u[i]) ++i;
  return t.k_first + static_cast<int>(i);
}

}  // namespace

void AddSensorNoise(cv::Mat* bgr, double read_noise_dn, double gain_dn_per_electron, std::mt19937_64& rng) {
  RequireBgr(bgr, "AddSensorNoise");
  RequireNonNegative(read_noise_dn, "AddSensorNoise", "read_noise_dn");
  RequireNonNegative(gain_dn_per_electron, "AddSensorNoise", "gain_dn_per_electron");
  const double gain = gain_dn_per_electron;
  if (gain > 0 && gain < 1e-6) {
    throw std::invalid_argument("AddSensorNoise: gain_dn_per_electron (" + std::to_string(gain) +
                                ") must be 0 or at least 1e-6 (255 DN would exceed an int's electrons)");
  }
  if (read_noise_dn == 0 && gain == 0) return;
  const int values_per_row = bgr->cols * 3;
  // one table per 8-bit value that occurs (a value of 0 has no electrons to count)
  std::vector<PoissonTable> shot(256);
  if (gain > 0) {
    std::array<bool, 256> occurs{};
    for (int r = 0; r < bgr->rows; ++r) {
      const uchar* row = bgr->ptr<uchar>(r);
      for (int i = 0; i < values_per_row; ++i) occurs[row[i]] = true;
    }
    for (int v = 1; v < 256; ++v) {
      if (occurs[v]) shot[v] = MakePoissonTable(v / gain);
    }
  }
  for (int r = 0; r < bgr->rows; ++r) {
    uchar* row = bgr->ptr<uchar>(r);
    for (int i = 0; i < values_per_row; ++i) {
      // one draw a value: its high half counts the electrons, its low half the read noise
      const uint64_t draw = rng();
      const int v = row[i];
      double signal = v;
      if (gain > 0) signal = v > 0 ? gain * DrawPoisson(shot[v], static_cast<uint32_t>(draw >> 32), rng) : 0.0;
      if (read_noise_dn > 0) {
        signal += read_noise_dn * StandardNormalQuantile((static_cast<uint32_t>(draw) + 0.5) * 0x1p-32);
      }
      row[i] = RoundToDn(signal);
    }
  }
}

void DefocusBlur(cv::Mat* bgr, double sigma_px) {
  RequireBgr(bgr, "DefocusBlur");
  RequireNonNegative(sigma_px, "DefocusBlur", "sigma_px");
  if (sigma_px == 0) return;
  // 4σ each side: a 3σ kernel keeps only 97% of the Gaussian's second moment. In float:
  // OpenCV's 8-bit Gaussian rounds the kernel to multiples of 1/256, which bends a wide
  // one's tails (at σ 3 its 3σ weight 0.0015 becomes 1/256)
  const int half = static_cast<int>(std::ceil(4 * sigma_px));
  const int size = 2 * half + 1;
  cv::Mat image;
  bgr->convertTo(image, CV_32F);
  cv::GaussianBlur(image, image, cv::Size(size, size), sigma_px, sigma_px, cv::BORDER_REFLECT);
  image.convertTo(*bgr, CV_8U);
}

void MotionBlur(cv::Mat* bgr, const Eigen::Vector2d& displacement_px) {
  RequireBgr(bgr, "MotionBlur");
  if (!displacement_px.allFinite()) {
    throw std::invalid_argument("MotionBlur: the displacement must be finite");
  }
  const double length = displacement_px.norm();
  if (length < 0.5) return;
  // the segment sampled every 1/16 px at the midpoints of equal pieces (symmetric about 0,
  // so the kernel is point-symmetric and filter2D's correlation equals the convolution);
  // each sample is splatted bilinearly onto the kernel's grid, which keeps its mean at the
  // centre and anti-aliases the ends
  const int samples = std::max(2, static_cast<int>(std::ceil(16 * length)));
  const int half_u = static_cast<int>(std::ceil(std::abs(displacement_px.x()) / 2)) + 1;
  const int half_v = static_cast<int>(std::ceil(std::abs(displacement_px.y()) / 2)) + 1;
  const int rows = 2 * half_v + 1, cols = 2 * half_u + 1;
  std::vector<double> weights(rows * cols, 0.0);   // accumulated in double, then stored
  const double w = 1.0 / samples;
  for (int s = 0; s < samples; ++s) {
    const double t = (s + 0.5) / samples - 0.5;   // in (−1/2, 1/2)
    const double u = t * displacement_px.x() + half_u, v = t * displacement_px.y() + half_v;
    const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
    const double fu = u - u0, fv = v - v0;
    // u0 + 1 and v0 + 1 stay inside: |t·d| ≤ half − 1
    weights[v0 * cols + u0] += w * (1 - fu) * (1 - fv);
    weights[v0 * cols + u0 + 1] += w * fu * (1 - fv);
    weights[(v0 + 1) * cols + u0] += w * (1 - fu) * fv;
    weights[(v0 + 1) * cols + u0 + 1] += w * fu * fv;
  }
  cv::Mat kernel;
  cv::Mat(weights).reshape(1, rows).convertTo(kernel, CV_32F);
  cv::filter2D(*bgr, *bgr, -1, kernel, cv::Point(half_u, half_v), 0, cv::BORDER_REFLECT);
}

void ScaleExposure(cv::Mat* bgr, double gain) {
  RequireBgr(bgr, "ScaleExposure");
  RequireNonNegative(gain, "ScaleExposure", "gain");
  bgr->convertTo(*bgr, CV_8U, gain);
}

double EraseRandomPatches(cv::Mat* bgr, int count, int size_px, std::mt19937_64& rng) {
  RequireBgr(bgr, "EraseRandomPatches");
  if (count < 0) {
    throw std::invalid_argument("EraseRandomPatches: count (" + std::to_string(count) + ") must be non-negative");
  }
  if (size_px < 1) {
    throw std::invalid_argument("EraseRandomPatches: size_px (" + std::to_string(size_px) + ") must be at least 1");
  }
  std::uniform_int_distribution<int> column(0, bgr->cols - 1), row(0, bgr->rows - 1), channel(0, 255);
  const cv::Rect image(0, 0, bgr->cols, bgr->rows);
  cv::Mat erased = cv::Mat::zeros(bgr->size(), CV_8U);   // the union, for the fraction
  for (int i = 0; i < count; ++i) {
    // drawn in a fixed order (centre, then colour), so that a seed gives one image
    const int c = column(rng), r = row(rng);
    const int b = channel(rng), g = channel(rng), red = channel(rng);
    const cv::Rect patch = cv::Rect(c - size_px / 2, r - size_px / 2, size_px, size_px) & image;
    (*bgr)(patch).setTo(cv::Scalar(b, g, red));
    erased(patch).setTo(1);
  }
  return static_cast<double>(cv::countNonZero(erased)) / static_cast<double>(image.area());
}

size_t JpegRoundTrip(cv::Mat* bgr, int quality) {
  RequireBgr(bgr, "JpegRoundTrip");
  if (quality < 1 || quality > 100) {
    throw std::invalid_argument("JpegRoundTrip: quality (" + std::to_string(quality) + ") must be in [1, 100]");
  }
  std::vector<uchar> encoded;
  if (!cv::imencode(".jpg", *bgr, encoded, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("JpegRoundTrip: OpenCV could not encode the image as JPEG");
  }
  const cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_COLOR);
  if (decoded.size() != bgr->size() || decoded.type() != CV_8UC3) {
    throw std::runtime_error("JpegRoundTrip: the decoded JPEG is not the encoded image's size and type");
  }
  decoded.copyTo(*bgr);
  return encoded.size();
}

}  // namespace servobench
