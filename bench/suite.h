#pragma once
// Suites (docs/suite.md): a versioned, content-hashed list of tasks × conditions × pinned
// starts (suites/NAME.json), run as one ordinary sweep (a spec of parts, sweep_spec.h) and
// scored from its summary.
// - A task is a scenario with its pinned starts, each tagged with its third of the task's
//   initial-rotation range; a condition is a calibration and a perturbation bundle.
// - suite run: the spec of parts for the given laws (each part one task × condition ×
//   third, tagged so), the tasks a law cannot run left out for it and named; the folder
//   resumes, shards and merges as any sweep's.
// - the scorecard: per law, task and condition the success rate (the task's own criterion)
//   and the loose and strict pose criteria with Wilson intervals, the IQM of the time to
//   converge with a stratified-bootstrap interval; per rotation third; one aggregate score
//   with its interval; the probability of improvement of each law over each other.

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/sweep.h"

namespace servobench {

/// A controller given on the command line: a law's name, or a spec's controller entry as
/// JSON; a twist law given without gains gets its default gains. UsageError for bad JSON.
nlohmann::json ControllerEntry(const std::string& text);

/// Where the suite files are: $SERVOBENCH_SUITES, an installed PREFIX/share/servobench/suites,
/// else the source tree's suites/.
std::string SuitesDir();

/// A suite by name (SuitesDir()/NAME.json) or by path, checked: its fields, each task's
/// scenario, each task's starts against the hash the file gives them (a start edited by
/// hand is refused: a suite's starts are pinned). UsageError naming the problem;
/// EnvironmentError for a file that cannot be read.
nlohmann::json LoadSuite(const std::string& name_or_path);

/// The suite's content hash: StableHash of its compact JSON (what a folder records).
std::string SuiteHash(const nlohmann::json& suite);

/// The spec of parts that runs the suite's full or quick form for these controller
/// entries (as a spec gives them). A task whose scenario refuses a law leaves that law
/// out of the task's parts; not_applicable gets "task: law: why". A law no task takes is a
/// UsageError.
nlohmann::json SuiteSpec(const nlohmann::json& suite, const nlohmann::json& controllers, bool quick,
                         std::vector<std::string>* not_applicable);

/// The scorecard of a suite's sweep folder: from DIR/spec.json and DIR/summary.json.
nlohmann::json Scorecard(const std::string& dir);

/// The scorecard as text: one table per law.
std::string ScorecardText(const nlohmann::json& scorecard);

struct SuiteCommandOptions {
  std::string action;               // list | describe | run | score
  std::string suite = "servobench-v1";
  std::vector<std::string> controllers;   // names or JSON objects
  bool quick = false;
  SweepOptions sweep;               // run: the folder, jobs, shard, …
};

/// `servobench suite list|describe|run|score`.
void RunSuiteCommand(SuiteCommandOptions options);

}  // namespace servobench
