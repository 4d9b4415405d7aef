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
};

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
