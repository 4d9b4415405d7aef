#pragma once
// The image perturbations (episode.perturbation.image), one file each under
// harness/image_perturbations/, registering itself as a law does:
//
//   [[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(
//       ImagePerturbationEntryFor<Defocus>("defocus", "a Gaussian defocus blur", ImageStage::kOptics));
//
// where Defocus has a nested `Params` (Describe with each field's range), a static
// `bool Active(const Params&)` (whether it changes anything), optionally a static
// `bool DrawsFromSeed(const Params&)`, and a constructor (const Params&, uint64_t seed)
// that makes its seeded streams (EpisodeStream). Its fields are then keys of
// perturbation.image (flat: each key belongs to one perturbation), read with their ranges,
// in records, episode ids, group keys and `describe`; the loop applies the active ones
// to every rendered image a law or perception sees (never the desired image), in the
// imaging chain's order.

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "config/json_archive.h"
#include "config/registry.h"

namespace servobench {

class World;

/// A seeded stream of its own for one source of randomness of an episode: tag is four
/// letters ("shot", "eras"), so that switching one perturbation on or off never shifts
/// another's draws.
std::mt19937_64 EpisodeStream(uint64_t seed, const char (&tag)[5]);

/// Where in the making of an image a perturbation acts: the order they are applied in
/// (within a stage, by name).
enum class ImageStage {
  kScene,      // the scene before it renders (its lights)
  kMotion,     // the camera's motion during the exposure
  kOptics,     // the lens (defocus)
  kExposure,   // exposure and gain
  kSensor,     // the sensor's noise
  kOcclusion,  // what covers parts of the image
  kEncoding,   // compression on the way to the law
};

/// The stage's name, as describe prints it ("optics").
const char* ImageStageName(ImageStage stage);

/// What a perturbation may ask of the image it is given.
struct ImageContext {
  int camera_id = -1;
  /// The principal point's image motion over an exposure of exposure_s seconds, px (u, v),
  /// from the camera's velocity and the depth on its axis.
  std::function<Eigen::Vector2d(double exposure_s)> motion_px;
};

/// One perturbation, made for one episode.
class ImageEffect {
 public:
  virtual ~ImageEffect() = default;
  /// Once a cycle, before its images render, at simulated time t_s: may change the scene.
  virtual void BeforeRender(double /*t_s*/, World& /*world*/) {}
  /// On each rendered image (BGR, CV_8UC3) a law or perception sees.
  virtual void Apply(cv::Mat* /*bgr*/, const ImageContext& /*context*/) {}
};

struct ImagePerturbationEntry {
  std::string name;
  std::string description;
  ImageStage stage = ImageStage::kScene;
  Json defaults;                          // its fields at their defaults
  std::vector<ParameterDoc> parameters;   // each, for describe
  /// Its fields given in params (a subset of the defaults' keys) resolved: every field,
  /// type- and range-checked; ConfigError with path.
  std::function<Json(const Json& params, const std::string& path)> resolve;
  std::function<bool(const Json& resolved)> active;
  std::function<bool(const Json& resolved)> draws_from_seed;
  std::function<std::unique_ptr<ImageEffect>(const Json& resolved, uint64_t seed)> make;
};

namespace image_perturbation_detail {
template <typename T, typename = void>
struct HasDrawsFromSeed : std::false_type {};
template <typename T>
struct HasDrawsFromSeed<T, std::void_t<decltype(T::DrawsFromSeed(std::declval<const typename T::Params&>()))>>
    : std::true_type {};
}  // namespace image_perturbation_detail

template <typename T>
ImagePerturbationEntry ImagePerturbationEntryFor(std::string name, std::string description, ImageStage stage) {
  using Params = typename T::Params;
  ImagePerturbationEntry e;
  e.name = std::move(name);
  e.description = std::move(description);
  e.stage = stage;
  e.defaults = ToJson(Params{});
  e.parameters = DocumentParameters<Params>();
  e.resolve = [](const Json& params, const std::string& path) { return ToJson(ConfigFromJson<Params>(params, path)); };
  e.active = [](const Json& resolved) { return T::Active(ConfigFromJson<Params>(resolved)); };
  e.draws_from_seed = [](const Json& resolved) {
    if constexpr (image_perturbation_detail::HasDrawsFromSeed<T>::value) {
      return T::DrawsFromSeed(ConfigFromJson<Params>(resolved));
    } else {
      (void)resolved;
      return false;
    }
  };
  e.make = [](const Json& resolved, uint64_t seed) -> std::unique_ptr<ImageEffect> {
    return std::make_unique<T>(ConfigFromJson<Params>(resolved), seed);
  };
  return e;
}

/// The registry refuses a field name another perturbation already has: the keys of
/// perturbation.image are flat.
class ImagePerturbationRegistry : public Registry<ImagePerturbationEntry> {
 public:
  ImagePerturbationRegistry() : Registry("image perturbation") {}
  bool Register(ImagePerturbationEntry entry);
  /// The entry a field of perturbation.image belongs to, or nullptr.
  const ImagePerturbationEntry* Owner(const std::string& field) const;
  /// Every entry in the imaging chain's order: by stage, by name within one.
  std::vector<const ImagePerturbationEntry*> Chain() const;
};

/// Every image perturbation, each registered from its own file (a test's too).
ImagePerturbationRegistry& ImagePerturbations();

/// perturbation.image: the fields of every registered perturbation, in one flat object.
/// A configuration keeps the fields it was given (resolved); the others are their
/// perturbation's defaults. It reads and writes itself (config/json_archive.h's
/// self-described types), so that specs, records and describe see the registered fields.
class ImagePerturbationConfig {
 public:
  static constexpr bool kSelfDescribed = true;

  /// Every registered field: given or at its default.
  Json ToJson() const;
  /// Reads the fields j gives, each by its perturbation's description; ConfigError with
  /// path for an unknown key or a value out of its range.
  void Read(const Json& j, const std::string& path);
  /// Every registered field, documented, under prefix ("perturbation.image.").
  static std::vector<ParameterDoc> Document(const std::string& prefix);

  /// Whether any image (or the scene) is changed.
  bool Any() const;
  /// Whether the episode's seed draws anything here.
  bool DrawsFromSeed() const;
  /// One perturbation's fields, resolved (its defaults where none were given).
  Json ParamsOf(const ImagePerturbationEntry& entry) const;
  /// The active perturbations, made for one episode, in the imaging chain's order.
  std::vector<std::unique_ptr<ImageEffect>> Make(uint64_t seed) const;

 private:
  Json given_ = Json::object();   // flat, each value as its perturbation's description writes it
};

}  // namespace servobench
