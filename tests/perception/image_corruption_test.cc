// Image corruptions measured on images against what each one is: the noise's moments
// against the sensor model, a blur's spread against its σ or displacement, erased pixels
// counted independently of the returned fraction, JPEG's size and error against quality.

#include "perception/image_corruption.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace servobench {
namespace {

struct Moments {
  double mean = 0, variance = 0;
};

// the mean and variance of every value (all channels) of an image
Moments ValueMoments(const cv::Mat& bgr) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(bgr.reshape(1), mean, stddev);
  return {mean[0], stddev[0] * stddev[0]};
}

// the weighted least-squares line y = slope·x + intercept
struct Line {
  double slope = 0, intercept = 0;
};
Line FitLine(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& w) {
  double s = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    s += w[i], sx += w[i] * x[i], sy += w[i] * y[i], sxx += w[i] * x[i] * x[i], sxy += w[i] * x[i] * y[i];
  }
  const double slope = (s * sxy - sx * sy) / (s * sxx - sx * sx);
  return {slope, (sy - slope * sx) / s};
}

// the variance of flat 640×480 images of each mean after AddSensorNoise, against those
// means (far enough from 0 and 255 that clamping moves nothing). Each variance is weighted
// by 1/variance² (a sample variance's own variance is 2σ⁴/n): unweighted, the largest
// variances' noise would put the intercept's standard error at 0.05 DN², against 0.005
Line NoiseVarianceAgainstMean(const std::vector<int>& values, double read_noise_dn, double gain, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> means, variances, weights;
  for (int value : values) {
    cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(value));
    AddSensorNoise(&image, read_noise_dn, gain, rng);
    const Moments m = ValueMoments(image);
    EXPECT_NEAR(m.mean, value, 0.1) << "the noise of a flat " << value << " image is biased";
    means.push_back(value);
    variances.push_back(m.variance);
    weights.push_back(1 / (m.variance * m.variance));
  }
  return FitLine(means, variances, weights);
}

TEST(ImageCorruption, ReadNoiseAloneHasItsSigmaAndNoBias) {
  std::mt19937_64 rng(1);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(128));
  AddSensorNoise(&image, 4.0, 0.0, rng);
  const Moments m = ValueMoments(image);
  EXPECT_NEAR(std::sqrt(m.variance), 4.0, 0.03 * 4.0);   // rounding adds 1/12 DN²: 0.26%
  EXPECT_NEAR(m.mean, 128, 0.1);
  // and Gaussian: P(|n| < 4.5 DN) = P(|z| < 1.125) = 0.73941, the values within 4 DN
  cv::Mat deviation;
  cv::absdiff(image, cv::Scalar::all(128), deviation);
  const double within = cv::countNonZero(deviation.reshape(1) <= 4) / static_cast<double>(image.total() * 3);
  EXPECT_NEAR(within, 0.73941, 0.002);
}

TEST(ImageCorruption, ShotNoiseVarianceIsALineInTheMeanOfSlopeGain) {
  const double gain = 0.5;   // DN per electron
  const Line shot = NoiseVarianceAgainstMean({5, 20, 60, 120, 200}, 0.0, gain, 2);
  EXPECT_NEAR(shot.slope, gain, 0.05 * gain);
  // quantisation only: gain·N lands on whole and half DNs alike, and rounding moves the
  // half ones by 1/2 DN, 1/8 DN² (rounding half up instead would also bias the mean)
  EXPECT_NEAR(shot.intercept, 0.125, 0.05);

  // read noise adds its variance, and smooths the quantisation to a uniform's 1/12 DN²
  const double read = 3.0;
  const Line both = NoiseVarianceAgainstMean({20, 40, 60, 120, 200}, read, gain, 3);
  EXPECT_NEAR(both.slope, gain, 0.05 * gain);
  EXPECT_NEAR(both.intercept, read * read + 1.0 / 12, 0.15);
}

// counts against Poisson's probabilities: at a gain of 1 DN per electron a value is its
// electrons' count
TEST(ImageCorruption, ShotNoiseCountsArePoisson) {
  for (int mean : {3, 40}) {
    std::mt19937_64 rng(mean);
    cv::Mat image(240, 320, CV_8UC3, cv::Scalar::all(mean));
    AddSensorNoise(&image, 0.0, 1.0, rng);
    const cv::Mat values = image.reshape(1, 1);
    const double n = static_cast<double>(values.total());
    for (int k = std::max(0, mean - 3 * static_cast<int>(std::sqrt(mean))); k <= mean + 4 * std::sqrt(mean); ++k) {
      const double p = std::exp(k * std::log(mean) - mean - std::lgamma(k + 1.0));
      const double frequency = cv::countNonZero(values == k) / n;
      EXPECT_NEAR(frequency, p, 5 * std::sqrt(p * (1 - p) / n) + 1e-5) << "mean " << mean << ", " << k << " electrons";
    }
  }
}

// a gain so small that a value's table of counts would be too wide (125000 electrons at
// 250 DN): the same moments from std::poisson_distribution
TEST(ImageCorruption, ShotNoiseOfATinyGainHasItsVariance) {
  std::mt19937_64 rng(9);
  cv::Mat image(100, 100, CV_8UC3, cv::Scalar::all(250));
  const double gain = 0.002;
  AddSensorNoise(&image, 0.0, gain, rng);
  const Moments m = ValueMoments(image);
  EXPECT_NEAR(m.mean, 250, 0.025);
  // σ 0.71 DN: rounding adds 1/12 DN² (Sheppard), exact but for e^−2π²σ² = 5e-5
  EXPECT_NEAR(m.variance, gain * 250 + 1.0 / 12, 0.03);
}

TEST(ImageCorruption, NoNoiseLeavesTheImageAndClampsAtTheEnds) {
  std::mt19937_64 rng(4);
  cv::Mat image(48, 64, CV_8UC3, cv::Scalar(0, 128, 255));
  const cv::Mat original = image.clone();
  AddSensorNoise(&image, 0.0, 0.0, rng);
  EXPECT_EQ(cv::norm(image, original, cv::NORM_INF), 0);
  // values at 0 and 255 with read noise only clamp: those whose noise rounds outwards or
  // to 0 stay, P(n < 1/2) = Φ(0.1) = 0.54 at σ 5
  AddSensorNoise(&image, 5.0, 0.0, rng);
  std::vector<cv::Mat> channels;
  cv::split(image, channels);
  const double zeros = image.total() - cv::countNonZero(channels[0]);
  const double saturated = cv::countNonZero(channels[2] == 255);
  EXPECT_NEAR(zeros / image.total(), 0.54, 0.03);
  EXPECT_NEAR(saturated / image.total(), 0.54, 0.03);
}

// the spread of an edge profile: each step's difference is the blur's line spread
// function there (the derivative of the edge spread function)
struct Spread {
  double centre = 0, second_moment = 0, width_10_90 = 0;
};
Spread EdgeSpread(const cv::Mat& bgr, int row) {
  const cv::Vec3b* values = bgr.ptr<cv::Vec3b>(row);
  double total = 0, first = 0;
  std::vector<double> profile(bgr.cols);
  for (int c = 0; c < bgr.cols; ++c) profile[c] = values[c][1];
  for (int c = 0; c + 1 < bgr.cols; ++c) {
    const double step = profile[c + 1] - profile[c];   // between c and c + 1
    total += step;
    first += step * (c + 0.5);
  }
  Spread s;
  s.centre = first / total;
  for (int c = 0; c + 1 < bgr.cols; ++c) {
    s.second_moment += (profile[c + 1] - profile[c]) * std::pow(c + 0.5 - s.centre, 2) / total;
  }
  // where the profile crosses a fraction f of its rise, interpolated linearly
  auto crossing = [&](double f) {
    const double level = profile.front() + f * (profile.back() - profile.front());
    for (int c = 0; c + 1 < bgr.cols; ++c) {
      if (profile[c] < level && profile[c + 1] >= level) {
        return c + (level - profile[c]) / (profile[c + 1] - profile[c]);
      }
    }
    return std::nan("");
  };
  s.width_10_90 = crossing(0.9) - crossing(0.1);
  return s;
}

TEST(ImageCorruption, DefocusSpreadsAnEdgeByItsSigma) {
  for (double sigma : {1.5, 3.0}) {
    cv::Mat image(60, 200, CV_8UC3, cv::Scalar::all(0));
    image.colRange(100, 200).setTo(cv::Scalar::all(255));   // the edge between 99 and 100
    DefocusBlur(&image, sigma);
    const Spread s = EdgeSpread(image, 30);
    EXPECT_NEAR(s.centre, 99.5, 0.02) << "σ " << sigma;
    EXPECT_NEAR(s.second_moment, sigma * sigma, 0.05 * sigma * sigma) << "σ " << sigma;
    // a Gaussian's 10–90% width: 2·Φ⁻¹(0.9)·σ
    EXPECT_NEAR(s.width_10_90, 2 * 1.2815516 * sigma, 0.05 * 2 * 1.2815516 * sigma) << "σ " << sigma;
    // the blur is along rows too: no row differs (the edge is vertical)
    EXPECT_EQ(cv::norm(image.row(0), image.row(59), cv::NORM_INF), 0);
  }
  cv::Mat image(20, 20, CV_8UC3, cv::Scalar::all(0));
  image.at<cv::Vec3b>(10, 10) = {255, 255, 255};
  const cv::Mat original = image.clone();
  DefocusBlur(&image, 0.0);
  EXPECT_EQ(cv::norm(image, original, cv::NORM_INF), 0);
}

// the intensity-weighted moments of a single-channel image: its sum, its centroid and its
// second moments along and across a direction
struct PointSpread {
  double sum = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double along = 0, across = 0;
};
PointSpread PointSpreadMoments(const cv::Mat& gray, const Eigen::Vector2d& direction) {
  PointSpread p;
  for (int r = 0; r < gray.rows; ++r) {
    for (int c = 0; c < gray.cols; ++c) {
      const double w = gray.at<uchar>(r, c);
      p.sum += w;
      p.centroid += w * Eigen::Vector2d(c, r);
    }
  }
  p.centroid /= p.sum;
  const Eigen::Vector2d along = direction.normalized(), across(-along.y(), along.x());
  for (int r = 0; r < gray.rows; ++r) {
    for (int c = 0; c < gray.cols; ++c) {
      const double w = gray.at<uchar>(r, c) / p.sum;
      const Eigen::Vector2d p_CP = Eigen::Vector2d(c, r) - p.centroid;
      p.along += w * std::pow(p_CP.dot(along), 2);
      p.across += w * std::pow(p_CP.dot(across), 2);
    }
  }
  return p;
}

TEST(ImageCorruption, MotionBlurSpreadsAPixelAlongTheDisplacement) {
  for (const Eigen::Vector2d& d_px : {Eigen::Vector2d(8, 6), Eigen::Vector2d(-3, 12.5), Eigen::Vector2d(15.3, 0)}) {
    cv::Mat image(81, 81, CV_8UC3, cv::Scalar::all(0));
    image.at<cv::Vec3b>(40, 40) = {255, 255, 255};
    MotionBlur(&image, d_px);
    std::vector<cv::Mat> channels;
    cv::split(image, channels);
    const PointSpread p = PointSpreadMoments(channels[0], d_px);
    // the sum is kept but for the rounding of each lit pixel to a whole DN
    EXPECT_LE(std::abs(p.sum - 255), 0.5 * cv::countNonZero(channels[0])) << "d " << d_px.transpose();
    EXPECT_NEAR(p.centroid.x(), 40, 0.1) << "d " << d_px.transpose();
    EXPECT_NEAR(p.centroid.y(), 40, 0.1) << "d " << d_px.transpose();
    // a uniform segment of length |d|: |d|²/12 along it
    EXPECT_NEAR(p.along, d_px.squaredNorm() / 12, 0.1 * d_px.squaredNorm() / 12) << "d " << d_px.transpose();
    EXPECT_LT(p.across, 0.3) << "d " << d_px.transpose();
    // and its ends: nothing beyond |d|/2 + 1 px of the pixel
    for (int r = 0; r < image.rows; ++r) {
      for (int c = 0; c < image.cols; ++c) {
        if ((Eigen::Vector2d(c, r) - Eigen::Vector2d(40, 40)).norm() > d_px.norm() / 2 + 1.5) {
          ASSERT_EQ(channels[0].at<uchar>(r, c), 0) << "d " << d_px.transpose() << " at " << c << ", " << r;
        }
      }
    }
  }
  // the weights sum to 1: a flat image stays flat, to the DN
  cv::Mat flat(40, 40, CV_8UC3, cv::Scalar(7, 100, 250));
  MotionBlur(&flat, Eigen::Vector2d(-9.7, 4.2));
  EXPECT_EQ(cv::norm(flat, cv::Mat(40, 40, CV_8UC3, cv::Scalar(7, 100, 250)), cv::NORM_INF), 0);

  cv::Mat image(20, 20, CV_8UC3, cv::Scalar::all(0));
  image.at<cv::Vec3b>(10, 10) = {255, 255, 255};
  const cv::Mat original = image.clone();
  MotionBlur(&image, Eigen::Vector2d(0.3, -0.35));   // under half a pixel: none
  EXPECT_EQ(cv::norm(image, original, cv::NORM_INF), 0);
}

TEST(ImageCorruption, ExposureScalesAndSaturates) {
  cv::Mat ramp(1, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v) ramp.at<cv::Vec3b>(0, v) = cv::Vec3b(v, v, v);
  cv::Mat half = ramp.clone(), twice = ramp.clone();
  ScaleExposure(&half, 0.5);
  ScaleExposure(&twice, 2.0);
  for (int v = 0; v < 256; ++v) {
    for (int k = 0; k < 3; ++k) {
      const int h = half.at<cv::Vec3b>(0, v)[k];
      EXPECT_LE(std::abs(h - v / 2.0), 0.5) << v;
      if (v % 2 == 0) {
        EXPECT_EQ(h, v / 2) << v;
      }
      EXPECT_EQ(twice.at<cv::Vec3b>(0, v)[k], std::min(2 * v, 255)) << v;
    }
  }
}

// the pixels where two images differ in any channel
cv::Mat Changed(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff, any;
  cv::absdiff(a, b, diff);
  cv::transform(diff, any, cv::Matx13f(1, 1, 1));   // saturated: non-zero iff any channel is
  return any > 0;
}

// the pixels EraseRandomPatches erases with a seed, found without its answer: the same
// seed on a black and on a white image draws the same patches and colours, and no colour
// equals both black and white, so a pixel is erased iff it changed in one of the two
struct Erasure {
  cv::Mat erased;    // CV_8U, 255 where erased
  double fraction_returned = 0;
  cv::Mat black;     // the black image after erasing
};
Erasure EraseOnBlackAndWhite(cv::Size size, int count, int size_px, uint64_t seed) {
  Erasure e;
  e.black = cv::Mat(size, CV_8UC3, cv::Scalar::all(0));
  cv::Mat white(size, CV_8UC3, cv::Scalar::all(255));
  std::mt19937_64 rng_black(seed), rng_white(seed);
  e.fraction_returned = EraseRandomPatches(&e.black, count, size_px, rng_black);
  EXPECT_EQ(EraseRandomPatches(&white, count, size_px, rng_white), e.fraction_returned);
  e.erased = Changed(e.black, cv::Mat(size, CV_8UC3, cv::Scalar::all(0))) |
             Changed(white, cv::Mat(size, CV_8UC3, cv::Scalar::all(255)));
  return e;
}

TEST(ImageCorruption, ErasedFractionIsTheUnionOfThePatches) {
  const cv::Size size(320, 240);
  const Erasure e = EraseOnBlackAndWhite(size, 25, 40, 5);
  const double erased = cv::countNonZero(e.erased);
  EXPECT_EQ(e.fraction_returned, erased / size.area());
  // overlapping: less than 25 whole patches, and patches of one colour each
  EXPECT_GT(e.fraction_returned, 0.2);
  EXPECT_LT(e.fraction_returned, 25.0 * 40 * 40 / size.area());

  // one patch is a square of side size_px, clipped at the border
  int inside = 0, clipped = 0;
  for (uint64_t seed = 10; seed < 30; ++seed) {
    const Erasure one = EraseOnBlackAndWhite(size, 1, 100, seed);
    const cv::Rect box = cv::boundingRect(one.erased);
    EXPECT_EQ(cv::countNonZero(one.erased), box.area()) << "seed " << seed << ": not a rectangle";
    EXPECT_EQ(one.fraction_returned, static_cast<double>(box.area()) / size.area()) << "seed " << seed;
    const bool at_border = box.x == 0 || box.y == 0 || box.br().x == size.width || box.br().y == size.height;
    if (at_border) {
      ++clipped;
      EXPECT_LE(box.width, 100);
      EXPECT_LE(box.height, 100);
    } else {
      ++inside;
      EXPECT_EQ(box.size(), cv::Size(100, 100)) << "seed " << seed;
      EXPECT_EQ(one.fraction_returned, 100.0 * 100 / size.area()) << "seed " << seed;
    }
    // one colour: every erased pixel of the black image is the same
    cv::Scalar mean, stddev;
    cv::meanStdDev(one.black, mean, stddev, one.erased);
    EXPECT_LT(cv::norm(stddev), 1e-3) << "seed " << seed;   // meanStdDev's rounding
  }
  // a centre at most 50 px from the border clips; about 60% of centres are
  EXPECT_GT(inside, 0);
  EXPECT_GT(clipped, 0);

  cv::Mat image(24, 32, CV_8UC3, cv::Scalar::all(9));
  std::mt19937_64 rng(6);
  EXPECT_EQ(EraseRandomPatches(&image, 0, 5, rng), 0.0);
  EXPECT_EQ(cv::countNonZero(image.reshape(1) != 9), 0);
}

// a smooth random texture with sharp edges: what JPEG spends its bits on
cv::Mat TexturedImage() {
  cv::Mat image(240, 320, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 2.0);
  cv::rectangle(image, {40, 30}, {120, 200}, cv::Scalar(20, 200, 240), cv::FILLED);
  cv::circle(image, {230, 120}, 50, cv::Scalar(250, 40, 10), 3);
  return image;
}

TEST(ImageCorruption, JpegSizeAndFidelityGrowWithQuality) {
  const cv::Mat original = TexturedImage();
  std::vector<size_t> sizes;
  std::vector<double> psnrs;
  for (int quality : {10, 50, 90}) {
    cv::Mat image = original.clone();
    sizes.push_back(JpegRoundTrip(&image, quality));
    ASSERT_EQ(image.size(), original.size());
    ASSERT_EQ(image.type(), CV_8UC3);
    psnrs.push_back(cv::PSNR(image, original));
  }
  EXPECT_LT(sizes[0], sizes[1]);
  EXPECT_LT(sizes[1], sizes[2]);
  EXPECT_LT(psnrs[0], psnrs[1]);
  EXPECT_LT(psnrs[1], psnrs[2]);
  EXPECT_LT(sizes[2], original.total() * 3);   // compressed, at 90 too

  // a view into a larger image is written in place, and only it
  cv::Mat canvas(100, 100, CV_8UC3, cv::Scalar::all(0));
  original(cv::Rect(0, 0, 40, 40)).copyTo(canvas(cv::Rect(30, 30, 40, 40)));
  cv::Mat view = canvas(cv::Rect(30, 30, 40, 40));
  JpegRoundTrip(&view, 50);
  EXPECT_EQ(view.data, canvas.ptr(30, 30));
  EXPECT_EQ(cv::countNonZero(canvas(cv::Rect(0, 0, 100, 30)).reshape(1)), 0);
  EXPECT_LT(cv::norm(canvas(cv::Rect(30, 30, 40, 40)), original(cv::Rect(0, 0, 40, 40)), cv::NORM_L1) /
                (40 * 40 * 3), 10.0);
}

TEST(ImageCorruption, TheSameSeedGivesTheSameImage) {
  const cv::Mat original = TexturedImage();
  auto corrupt = [&](uint64_t seed) {
    cv::Mat image = original.clone();
    std::mt19937_64 noise(seed), erasing(seed + 1000);
    AddSensorNoise(&image, 2.0, 0.5, noise);
    EraseRandomPatches(&image, 3, 20, erasing);
    return image;
  };
  const cv::Mat a = corrupt(1), b = corrupt(1), c = corrupt(2);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0);
  EXPECT_GT(cv::countNonZero(a.reshape(1) != c.reshape(1)), 0.5 * a.total() * 3);   // the noise differs almost everywhere
}

TEST(ImageCorruption, ProgrammingErrorsThrow) {
  std::mt19937_64 rng(8);
  cv::Mat image(10, 10, CV_8UC3, cv::Scalar::all(100));
  cv::Mat gray(10, 10, CV_8UC1, cv::Scalar::all(100)), empty;
  EXPECT_THROW(AddSensorNoise(&image, -1, 0.5, rng), std::invalid_argument);
  EXPECT_THROW(AddSensorNoise(&image, 1, -0.5, rng), std::invalid_argument);
  EXPECT_THROW(AddSensorNoise(&image, std::nan(""), 0.5, rng), std::invalid_argument);
  EXPECT_THROW(AddSensorNoise(&image, 1, 1e-9, rng), std::invalid_argument);
  EXPECT_THROW(AddSensorNoise(&gray, 1, 0.5, rng), std::invalid_argument);
  EXPECT_THROW(AddSensorNoise(&empty, 1, 0.5, rng), std::invalid_argument);
  EXPECT_THROW(DefocusBlur(&image, -0.1), std::invalid_argument);
  EXPECT_THROW(DefocusBlur(&gray, 1), std::invalid_argument);
  EXPECT_THROW(MotionBlur(&image, Eigen::Vector2d(std::nan(""), 1)), std::invalid_argument);
  EXPECT_THROW(MotionBlur(&gray, Eigen::Vector2d(3, 1)), std::invalid_argument);
  EXPECT_THROW(ScaleExposure(&image, -1), std::invalid_argument);
  EXPECT_THROW(ScaleExposure(&gray, 1), std::invalid_argument);
  EXPECT_THROW(EraseRandomPatches(&image, -1, 3, rng), std::invalid_argument);
  EXPECT_THROW(EraseRandomPatches(&image, 1, 0, rng), std::invalid_argument);
  EXPECT_THROW(EraseRandomPatches(&gray, 1, 3, rng), std::invalid_argument);
  EXPECT_THROW(JpegRoundTrip(&image, 0), std::invalid_argument);
  EXPECT_THROW(JpegRoundTrip(&image, 101), std::invalid_argument);
  EXPECT_THROW(JpegRoundTrip(&gray, 50), std::invalid_argument);
  // a refused call leaves the image
  EXPECT_EQ(cv::countNonZero(image.reshape(1) != 100), 0);
}

}  // namespace
}  // namespace servobench
