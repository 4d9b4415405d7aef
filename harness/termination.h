#pragma once
// How an episode ends short of its goal. A scenario's hooks and the loop's phases return
// the end (they never throw it): an episode is a sequence of steps, any of which may end
// it, and the end is data the record keeps, not an error. Exceptions stay for what is not
// an episode's end: a bad configuration (UsageError), the machine (EnvironmentError), a
// programming error (std::logic_error).
//
//   Outcome<Measurement> m = phase.Observe();
//   if (!m.ok()) return m.end();        // the caller's MaybeEnd or Outcome<…> carries it up

#include <optional>
#include <string>
#include <utility>

namespace servobench {

/// The reason (EpisodeMetrics::reason's list: features_lost, unreachable, timeout …) and a
/// detail for the record.
struct EpisodeEnd {
  std::string reason, detail;
};

/// A step that produces nothing: nullopt to go on, or the episode's end.
using MaybeEnd = std::optional<EpisodeEnd>;

/// A step's value, or the episode's end that prevented it (in the way of absl::StatusOr).
template <typename T>
class [[nodiscard]] Outcome {
 public:
  Outcome(T value) : value_(std::move(value)) {}        // NOLINT: implicit, as a return value
  Outcome(EpisodeEnd end) : end_(std::move(end)) {}     // NOLINT
  bool ok() const { return !end_.has_value(); }
  /// The end (only when !ok()).
  const EpisodeEnd& end() const { return *end_; }
  /// The value (only when ok()).
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }

 private:
  std::optional<T> value_;
  std::optional<EpisodeEnd> end_;
};

}  // namespace servobench
