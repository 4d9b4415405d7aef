#pragma once
// summary.json of a sweep (servobench.summary/3), documented in docs/sweeps.md:
// - groups (GroupKey: the law with its parameters and what the scenario groups by): the
//   success rate with its 95% Wilson interval and, over converged episodes, the median,
//   quartiles, interquartile mean and a 95% bootstrap interval of the median of every
//   metric they measured;
// - episodes: each episode's outcome and key metrics, what compare pairs episode by
//   episode;
// - comparisons: for two groups that ran the same episodes (the same start, seed and
//   noise, another law), the probability that the first beats the second, per metric; at
//   most kMaxComparisons pairs of groups (metadata.comparisons_omitted counts the rest).

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/sweep_spec.h"

namespace servobench {

/// The most pairs of groups a summary compares: they grow with the square of the groups
/// (a spec of 1000 laws has 499,500), about 0.1 ms and 300 bytes each.
constexpr int kMaxComparisons = 2000;

/// {median, q1, q3, n} of the values, quartiles by linear interpolation between order
/// statistics (Hyndman and Fan's type 7, numpy's default); null quartiles without values.
nlohmann::json Quartiles(std::vector<double> values);

/// Quartiles plus the interquartile mean ("iqm") and the 95% bootstrap interval of the
/// median ("median_ci95").
nlohmann::json Distribution(const std::vector<double>& values);

/// Builds a summary one record at a time, keeping only what it reports: 10^5 records
/// need not be in memory at once, nor 10^5 episodes' configurations (it keeps each
/// episode's id, group, seed and setting, and one configuration per group). Records that
/// are not episodes of this spec (another spec, another code version) are left out;
/// episodes without a record count as missing.
class SummaryBuilder {
 public:
  explicit SummaryBuilder(const SweepSpec& spec);
  /// The spec's episodes as it expands (a spec of 10^5 is never held whole).
  SummaryBuilder(const nlohmann::json& spec_source, const std::string& code_version, int64_t max_episodes);
  /// where names the record (a file, a line) in errors: a second record of one episode
  /// whose outcome differs from the first is an EnvironmentError naming both.
  void Add(const nlohmann::json& record, const std::string& where);
  /// The whole summary, its episodes included.
  nlohmann::json Finish() const;
  /// The summary but its episodes list: the schema, the metadata (extra_metadata merged
  /// in), the groups and the comparisons.
  nlohmann::json Head(const nlohmann::json& extra_metadata = nlohmann::json::object()) const;
  /// Each recorded episode's entry of the episodes list, in order: what a summary of 10^5
  /// episodes writes as it goes (WriteSummaryFile).
  void ForEachEpisode(const std::function<void(const nlohmann::json&)>& episode) const;
  int64_t episodes() const { return static_cast<int64_t>(planned_.size()); }

 private:
  struct Outcome {
    bool recorded = false, converged = false;
    std::string reason, where;
    std::vector<std::pair<int, double>> values;   // (MetricId, value) of what it measured
    const double* Find(int metric) const;
  };
  struct Planned {          // what the summary reads of a spec's episode
    std::string id;
    int group = 0;          // index into groups_
    uint64_t seed = 0;
    int setting = 0;
  };
  struct PlannedGroup {
    std::string key;
    SweepEpisode first;     // its first episode: its configuration, part and tags
    std::string law;        // a spec of parts: the law's key (LawKey), for each episode entry
  };
  void Plan(SweepEpisode&& e);
  void TakeSpec(const SweepSpec& spec);
  int MetricId(const std::string& name);
  nlohmann::json EpisodeJson(size_t i) const;
  nlohmann::json Comparisons(const std::vector<int>& group_of, int* omitted) const;
  // groups a and b over their paired episodes, per metric (MetricId, higher is better;
  // -1: success)
  nlohmann::json ComparisonJson(const std::string& a, const std::string& b,
                                const std::vector<std::pair<int, int>>& pairs,
                                const std::vector<std::pair<int, bool>>& metrics) const;

  std::string spec_name_;
  nlohmann::json spec_source_;
  int collapsed_ = 0;
  std::vector<Planned> planned_;           // per spec episode, in order
  std::vector<PlannedGroup> groups_;       // in the order their first episodes come
  std::unordered_map<std::string, int> group_of_key_;
  std::unordered_map<std::string, int> index_of_id_;
  std::vector<Outcome> outcomes_;          // per spec episode
  std::vector<std::string> metric_names_;  // metric (task.NAME for the scenario's) by id
  std::map<std::string, int> metric_ids_;
  std::map<std::string, int> builds_;      // every build whose records were summarised
  int foreign_records_ = 0;                // records of no episode of the spec
  std::string first_foreign_;              // where the first of them is
  nlohmann::json metadata_;                // the first record's
};

/// Writes a summary as SummaryBuilder::Finish makes it into path, whole or not at all,
/// each episode's entry on a line of its own as it comes (the episodes list last); returns
/// the summary without its episodes.
nlohmann::json WriteSummaryFile(const SummaryBuilder& builder, const std::string& path,
                                const nlohmann::json& extra_metadata = nlohmann::json::object());

/// The summary as a table for people: one row per group (its key, converged of recorded,
/// the success rate with its 95% Wilson interval, the medians of the metrics it measured
/// over its converged episodes). With pool a field (a path of the groups' law, parameters,
/// scenario settings, perturbation or tags, e.g. "calibration", "task", "perturbation"),
/// groups that differ only in it are pooled into one row, named by what tells the rows
/// apart; a field no group has is a UsageError listing those they have.
std::string SummaryTable(const nlohmann::json& summary, const std::string& pool = "");

/// What tells a summary group from the others, flattened to "path=value" pairs: law (its
/// name), parameters.*, scenario, settings.*, perturbation.*, tags.* (a spec of parts').
std::map<std::string, std::string> GroupFields(const nlohmann::json& group);

/// Whether a flattened field's path is named by `field`: the whole path, a path it begins
/// ("perturbation" names perturbation.pixel_noise_px) or a last part ("gains" names
/// parameters.gains, "task" tags.task).
bool FieldNames(const std::string& path, const std::string& field);

/// DIR/summary.json as JSON (UsageError where it is not JSON, EnvironmentError where it
/// cannot be read).
nlohmann::json ReadSummaryFile(const std::string& dir);

/// The summary of these records (SummaryBuilder over them).
nlohmann::json Summarize(const SweepSpec& spec, const std::vector<nlohmann::json>& records);

}  // namespace servobench
