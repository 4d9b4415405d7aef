// The loop's image perturbations (episode.perturbation.image), measured on the rendered
// images a law receives: a probe law that declares images keeps what it was given on the
// first cycle, and an episode without perturbation gives the same pose's clean image (the
// renderer is deterministic). Each perturbation against its independent truth: the noise's
// σ, the shot noise's variance against the clean mean (slope: the gain), defocus as OpenCV's
// Gaussian blur of the clean image, exposure, the erased fraction, JPEG as OpenCV's round
// trip, the light change as a darker image; the desired image is never perturbed.

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "controllers/controller.h"
#include "controllers/registry.h"
#include "harness/episode.h"
#include "perception/image_corruption.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

// what the probe saw on its last cycle
struct Seen {
  cv::Mat current, desired;
};
Seen& LastSeen() {
  static Seen seen;
  return seen;
}

// declares images, keeps them, commands nothing
class ImageProbe : public Controller {
 public:
  using Params = TwistLawParams;
  ImageProbe(const Params& p, double period) : Controller(p, period) {}
  static ObservationNeeds Needs(const Params&) { return {true, DepthNeed::kNone}; }
  Eigen::VectorXd Features(const StereoBlobObservation&) const override { return Eigen::VectorXd::Zero(1); }
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation&, const StereoCalibration&) const override {
    return Eigen::MatrixXd::Identity(1, 6);
  }
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override { return s - s_star; }
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration&) const override {
    LastSeen() = {current.images.at(0).clone(), desired.images.at(0).clone()};
    ControlStep step;
    step.features = step.error = Eigen::VectorXd::Zero(1);
    step.interaction = Eigen::MatrixXd::Identity(1, 6);
    return step;
  }
};
[[maybe_unused]] const bool kRegistered = Controllers().Register(
    LawEntryFor<ImageProbe>("test_image_probe", "keeps the images it sees (tests/harness/image_perturbation_test.cc)"));

// the same, moving sideways at 5 cm/s along E's x whatever it sees (for the motion blur)
class MovingImageProbe : public ImageProbe {
 public:
  using ImageProbe::ImageProbe;
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override {
    ControlStep step = ImageProbe::Compute(current, desired, calibration);
    step.twist_E << 0.05, 0, 0, 0, 0, 0;
    return step;
  }
};
[[maybe_unused]] const bool kRegisteredMoving = Controllers().Register(LawEntryFor<MovingImageProbe>(
    "test_image_probe_moving", "moves at 5 cm/s along x, keeps its images (tests/harness/image_perturbation_test.cc)"));

// the image the law sees on cycle `cycles` − 1 of a poster episode under `image` perturbations
Seen SeenUnder(const Json& image, int cycles = 1, int seed = 1) {
  const Json config = {{"scenario", "poster"},
                       {"seed", seed},
                       {"controller", {{"name", "test_image_probe"}}},
                       {"episode", {{"max_cycles_per_phase", cycles}, {"perturbation", {{"image", image}}}}}};
  RunEpisode(EpisodeConfigFromJson(config), &testing::SharedRenderer());
  return LastSeen();
}

cv::Mat Signed(const cv::Mat& a) {
  cv::Mat f;
  a.convertTo(f, CV_64F);
  return f;
}

TEST(ImagePerturbationTest, EachIsMeasuredOnTheRenderedImagesTheLawSees) {
  const Seen clean = SeenUnder(Json::object());
  ASSERT_FALSE(clean.current.empty());

  {  // read noise: σ of the difference (away from 0 and 255, where it clips)
    const cv::Mat d = Signed(SeenUnder({{"read_noise_dn", 4}}).current) - Signed(clean.current);
    cv::Mat mask = (clean.current > 20) & (clean.current < 235);
    cv::Scalar mean, sigma;
    cv::meanStdDev(d.reshape(1), mean, sigma, mask.reshape(1));
    EXPECT_NEAR(sigma[0], 4, 0.2);
    EXPECT_NEAR(mean[0], 0, 0.1);
  }
  {  // shot noise: the variance against the clean value is a line of slope gain
    const double gain = 0.5;
    const cv::Mat noisy = SeenUnder({{"shot_noise_gain", gain}}).current;
    std::vector<double> sum(256, 0), sq(256, 0), n(256, 0);
    const cv::Mat c = clean.current.reshape(1), x = noisy.reshape(1);
    for (int r = 0; r < c.rows; ++r) {
      for (int k = 0; k < c.cols; ++k) {
        const int v = c.at<uchar>(r, k);
        const double d = x.at<uchar>(r, k) - v;
        sum[v] += d, sq[v] += d * d, n[v] += 1;
      }
    }
    // the least-squares slope of variance on mean over the well-populated grey levels
    double sxx = 0, sxy = 0, sx = 0, sy = 0, m = 0;
    for (int v = 30; v < 200; ++v) {
      if (n[v] < 200) continue;
      const double var = sq[v] / n[v] - std::pow(sum[v] / n[v], 2);
      sx += v, sy += var, sxx += v * v, sxy += v * var, m += 1;
    }
    ASSERT_GT(m, 20);
    EXPECT_NEAR((m * sxy - sx * sy) / (m * sxx - sx * sx), gain, 0.05 * gain);
  }
  {  // defocus: the clean image through OpenCV's Gaussian (4σ kernel, reflected border)
    cv::Mat expected;
    cv::GaussianBlur(clean.current, expected, cv::Size(2 * 8 + 1, 2 * 8 + 1), 2, 2, cv::BORDER_REFLECT);
    cv::Mat diff;
    cv::absdiff(SeenUnder({{"defocus_sigma_px", 2}}).current, expected, diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LE(worst, 2);
  }
  {  // exposure: every value halved
    cv::Mat expected;
    clean.current.convertTo(expected, CV_8U, 0.5);
    cv::Mat diff;
    cv::absdiff(SeenUnder({{"exposure_gain", 0.5}}).current, expected, diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LE(worst, 1);
  }
  {  // erasing: 4 patches of 40 px change no more than their area and most of it
    cv::Mat diff;
    cv::absdiff(SeenUnder({{"erase_count", 4}, {"erase_size_px", 40}}).current, clean.current, diff);
    cv::Mat changed;
    cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
    const double fraction = cv::countNonZero(changed) / static_cast<double>(changed.total());
    EXPECT_LE(fraction, 4 * 40 * 40 / static_cast<double>(changed.total()) + 1e-9);
    EXPECT_GT(fraction, 0.5 * 40 * 40 / static_cast<double>(changed.total()));
  }
  {  // JPEG: OpenCV's own round trip of the clean image, and a smaller file at a lower quality
    std::vector<uchar> bytes;
    cv::imencode(".jpg", clean.current, bytes, {cv::IMWRITE_JPEG_QUALITY, 30});
    const cv::Mat expected = cv::imdecode(bytes, cv::IMREAD_COLOR);
    cv::Mat diff;
    cv::absdiff(SeenUnder({{"jpeg_quality", 30}}).current, expected, diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  }
  {  // a light change at t = 0: every light at 40%, a darker image, the goal's as it was
    const Seen dimmed = SeenUnder({{"light_change_at_s", 0}, {"light_change_factor", 0.4}});
    EXPECT_LT(cv::mean(dimmed.current)[1], 0.6 * cv::mean(clean.current)[1]);
    cv::Mat diff;
    cv::absdiff(dimmed.desired, clean.desired, diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << "the desired image is rendered unperturbed";
  }
}

// motion blur from the camera's own velocity: the free camera 0.5 m above the poster,
// looking straight down and moving at 5 cm/s along E's x; over a 0.1 s exposure the
// principal point's image moves by −fu · 0.1 · 0.05 / 0.5 px along u. The blurred image is
// the clean one (same cycle, same pose) blurred along that, and not across it
TEST(ImagePerturbationTest, MotionBlurFollowsTheCamerasVelocity) {
  auto seen = [](const Json& image) {
    const Json config = {{"scenario", "poster"},
                         {"controller", {{"name", "test_image_probe_moving"}}},
                         {"scenario_params", {{"start", {{"t_m", {0, 0, 0.5}}, {"thetau_deg", {0, 0, 0}}}}}},
                         {"episode", {{"max_cycles_per_phase", 4}, {"perturbation", {{"image", image}}}}}};
    RunEpisode(EpisodeConfigFromJson(config), &testing::SharedRenderer());
    return LastSeen().current;
  };
  const cv::Mat clean = seen(Json::object()), blurred = seen({{"motion_blur_exposure_s", 0.1}});
  const double f = 120 / std::tan(22.5 * M_PI / 180);   // fovy 45° at 240 rows (square pixels)
  const double along_px = f * 0.1 * 0.05 / 0.5;   // about 2.9 px
  auto worst_against = [&](const Eigen::Vector2d& d) {
    cv::Mat expected = clean.clone(), diff;
    MotionBlur(&expected, d);
    cv::absdiff(blurred, expected, diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    return worst;
  };
  EXPECT_LE(worst_against({-along_px, 0}), 3);   // the depth from a ray, the twist as carried
  EXPECT_GT(worst_against({0, along_px}), 20);    // across the motion: not what was done
}

TEST(ImagePerturbationTest, TheSameSeedGivesTheSameImageAnotherSeedAnother) {
  const Json noisy = {{"read_noise_dn", 3}, {"erase_count", 2}};
  auto differing = [](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    return cv::countNonZero(diff.reshape(1));
  };
  EXPECT_EQ(differing(SeenUnder(noisy).current, SeenUnder(noisy).current), 0);
  EXPECT_GT(differing(SeenUnder(noisy).current, SeenUnder(noisy, 1, 2).current), 0);
}

}  // namespace
}  // namespace servobench
