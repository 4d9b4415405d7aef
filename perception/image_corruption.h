#pragma once
// Image-level corruptions of a rendered BGR image (CV_8UC3), applied in place before
// perception or a law sees it: sensor noise, defocus and motion blur, an exposure change,
// random erasing and JPEG compression. A render is noiseless, sharp and lossless, which no
// camera is; these put the camera's faults back one at a time so that a law's robustness
// to each can be measured. They are pure functions of the image, their parameters and, for
// the random ones, the engine they draw from: the caller keeps one seeded stream per
// corruption, so that switching one corruption on or off does not change another's draws.
//
// Each throws std::invalid_argument for an image that is empty or not CV_8UC3, or a
// parameter out of its range: those are programming errors (the config layer validates
// user values), not conditions to carry on from.

#include <cstddef>
#include <random>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

/// Sensor noise in digital numbers (DN, 0..255): Poisson shot noise of a sensor whose
/// conversion gain is gain_dn_per_electron (DN per photo-electron; the variance of a pixel
/// of mean m is gain·m), plus zero-mean Gaussian read noise of σ read_noise_dn; each
/// channel of each pixel drawn independently, rounded and clamped to [0, 255]. 0 turns each off.
/// The mean is the value before noise: a value v is gain·N + n, N ~ Poisson(v / gain),
/// n ~ N(0, read_noise_dn²), rounded half to even (so that quantisation adds no bias).
/// One 64-bit draw a value, its halves two 32-bit uniforms inverted through N's and n's
/// distribution functions: probabilities are exact to 2⁻³² (n is cut at ±6.3σ), and a
/// 640×480 image takes ~15 ms where std::poisson_distribution alone takes ~90. Means wide
/// enough to need over 4096 counts (gain under ~0.0035 DN/e near 255 DN) draw from
/// std::poisson_distribution instead, as many draws again and slower.
/// \param[in,out] bgr The image (CV_8UC3).
/// \param[in] read_noise_dn σ of the read noise, DN; ≥ 0.
/// \param[in] gain_dn_per_electron DN per electron; 0 or ≥ 1e-6 (a smaller gain would
///     need more than an int's electrons, and its shot noise is under 0.01 DN anyway).
void AddSensorNoise(cv::Mat* bgr, double read_noise_dn, double gain_dn_per_electron, std::mt19937_64& rng);

/// Defocus: a Gaussian blur of σ sigma_px (kernel size from σ, ≥ 3σ each side, BORDER_REFLECT); 0: none.
/// The kernel reaches 4σ each side and is applied in floating point, so that its second
/// moment is σ² to 0.1% (OpenCV's 8-bit path rounds the kernel to multiples of 1/256).
void DefocusBlur(cv::Mat* bgr, double sigma_px);

/// Motion blur: the average of the image translated uniformly along the segment from
/// −d/2 to +d/2 (d = displacement_px, the image motion during the exposure), as a line
/// kernel with sub-pixel ends (filter2D with an anti-aliased line kernel whose weights sum to 1); |d| < 0.5 px: none.
/// The kernel is the segment sampled every 1/16 px, each sample splatted bilinearly: its
/// mean is 0, its second moment along d is |d|²/12 and the splatting adds under 1/4 px²
/// on each axis. BORDER_REFLECT, as DefocusBlur.
/// \param[in] displacement_px (u, v) in pixels, v down; finite.
void MotionBlur(cv::Mat* bgr, const Eigen::Vector2d& displacement_px);

/// An exposure or gain change: every value times `gain`, saturated to [0, 255].
/// Rounded half to even (OpenCV's saturate_cast).
void ScaleExposure(cv::Mat* bgr, double gain);

/// Random erasing (Zhong et al., AAAI 2020): `count` square patches of side size_px,
/// each centred uniformly in the image (clipped at its border; patches may overlap), filled
/// with one uniform random colour each. Returns the fraction of the image's pixels erased
/// (the union of the patches).
/// A patch centred on pixel (c, r) covers columns c − ⌊size/2⌋ … c − ⌊size/2⌋ + size − 1 and
/// the rows likewise; a later patch paints over an earlier one.
double EraseRandomPatches(cv::Mat* bgr, int count, int size_px, std::mt19937_64& rng);

/// A JPEG round trip at `quality` (1..100, cv::IMWRITE_JPEG_QUALITY) through memory
/// (imencode/imdecode); returns the encoded size in bytes.
/// The decoded image is copied into *bgr's own pixels (a view into a larger image stays one).
size_t JpegRoundTrip(cv::Mat* bgr, int quality);

}  // namespace servobench
