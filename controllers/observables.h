#pragma once
// What a scenario's observation holds, as far as a law's working depends on it: so that a
// law and scenario that cannot work together (a stereo law on one camera, stereo depth
// without a second camera, a pose from three dots) are refused before any episode runs,
// with one line naming both, instead of ending every episode on its first cycle.
//
// A scenario states what its parameters give it (ScenarioEntry::observables); a law may
// define
//   static std::optional<std::string> Refuses(const Params&, const Observables&);
// returning why it cannot work on that (nullopt: it can). Laws without one (external laws)
// are never refused.

#include <optional>
#include <string>
#include <type_traits>

namespace servobench {

struct Observables {
  int cameras = 2;              // 1: mono; 2: a stereo pair
  int points = 0;               // image points per camera (dots, blob centroids)
  bool oriented_blobs = false;  // each point a blob with an axis (the pliers' handles)
  bool target_points = false;   // the target's model (for PnP) and each observation's true points
  bool planar_target = false;   // the target is one plane (a homography maps its images)
  // the points lie on a regular polygon (the dots' default layout): their second-order
  // moments are isotropic, so no orientation or out-of-plane invariant is defined at a
  // fronto-parallel view of them (Tahri & Chaumette 2005 take non-symmetric objects)
  bool regular_polygon = false;
};

/// The depth a law asks for: none; one scalar prior, the target's distance along the
/// optical axis at the goal (as photometric and feature-based IBVS take Z = Z*); or the
/// rendered depth map of each camera, in metres (privileged: no camera measures it, and
/// the record says the law had it).
enum class DepthNeed { kNone, kScalar, kDense };
inline const char* DepthNeedName(DepthNeed d) {
  return d == DepthNeed::kScalar ? "scalar" : d == DepthNeed::kDense ? "dense" : "none";
}

/// What a law declares it sees. The loop renders and passes only what is declared: the
/// scenario's features (the blobs or dots perception extracted) always, each camera's image
/// (after the episode's image perturbations) and the desired images rendered at the goal
/// when `images`, and the depth asked for. A law may define
///   static ObservationNeeds Needs(const Params&);
/// a law without one sees features only.
struct ObservationNeeds {
  bool images = false;
  DepthNeed depth = DepthNeed::kNone;
  // each blob's region as perception measured it on the rendered image (area and central
  // moments, BlobImageFeature): not the features alone, so ideal perception has none
  bool regions = false;
};

template <typename T, typename = void>
struct HasNeeds : std::false_type {};
template <typename T>
struct HasNeeds<T, std::void_t<decltype(T::Needs(std::declval<const typename T::Params&>()))>> : std::true_type {};

/// What law T with params declares it sees (features only when it declares nothing).
template <typename T>
ObservationNeeds NeedsOf(const typename T::Params& params) {
  if constexpr (HasNeeds<T>::value) {
    return T::Needs(params);
  } else {
    (void)params;
    return {};
  }
}

template <typename T, typename = void>
struct HasRefuses : std::false_type {};
template <typename T>
struct HasRefuses<T, std::void_t<decltype(T::Refuses(std::declval<const typename T::Params&>(),
                                                      std::declval<const Observables&>()))>> : std::true_type {};

/// Why law T with params cannot work on what a scenario observes, or nullopt.
template <typename T>
std::optional<std::string> RefusalOf(const typename T::Params& params, const Observables& o) {
  if constexpr (HasRefuses<T>::value) {
    return T::Refuses(params, o);
  } else {
    (void)params;
    (void)o;
    return std::nullopt;
  }
}

}  // namespace servobench
