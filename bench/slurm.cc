#include "bench/slurm.h"

#include <sys/wait.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "bench/plugins.h"
#include "bench/record_store.h"
#include "bench/run_record.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "harness/errors.h"

namespace servobench {
namespace fs = std::filesystem;
namespace {

// a word for bash: single-quoted, its own single quotes closed and escaped
std::string Quote(const std::string& word) {
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Join(const std::set<int>& shards) {
  std::string s;
  for (int i : shards) s += (s.empty() ? "" : ",") + std::to_string(i);
  return s;
}

// A job script: its #SBATCH lines (time: its own; `directives` the job's others), then the
// set-up lines, then its command. sbatch reads directives only up to the first line that
// is a command, so every #SBATCH line comes before the first set-up line.
std::string JobScript(const std::string& job_name, const std::string& log, const std::string& time,
                      const std::string& directives, const std::string& command, const SlurmOptions& o) {
  std::string h = "#!/bin/bash\n#SBATCH --job-name=" + job_name + "\n#SBATCH --output=" + log + "\n";
  if (!o.partition.empty()) h += "#SBATCH --partition=" + o.partition + "\n";
  if (!time.empty()) h += "#SBATCH --time=" + time + "\n";
  for (const std::string& a : o.sbatch_args) h += "#SBATCH " + a + "\n";
  h += directives;
  for (const std::string& line : o.setup) h += line + "\n";
  return h + command;
}

// runs sbatch on a script and returns the job id it prints on stdout (--parsable:
// "id[;cluster]"); its warnings on stderr stay out of the id
std::string Submit(const fs::path& script, const std::string& extra) {
  const fs::path errors = script.string() + ".stderr";
  const std::string command = "sbatch --parsable " + extra + Quote(script.string()) + " 2>" + Quote(errors.string());
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw EnvironmentError("slurm: cannot run sbatch");
  std::string out, line;
  char buffer[256];
  while (std::fgets(buffer, sizeof(buffer), pipe)) out += buffer;
  const int status = pclose(pipe);
  std::ifstream err_in(errors);
  std::string last_error;
  while (std::getline(err_in, line)) last_error = line.empty() ? last_error : line;
  std::error_code ec;
  fs::remove(errors, ec);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    throw EnvironmentError("slurm: sbatch not found (is this a Slurm submit host?)");
  }
  std::istringstream lines(out);
  std::string id;
  while (std::getline(lines, line)) id = line.empty() ? id : line;
  id = id.substr(0, id.find(';'));
  if (status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    throw EnvironmentError("slurm: sbatch refused " + script.filename().string() + ": " +
                           (last_error.empty() ? out : last_error));
  }
  return id;
}

// the plug-ins this command loaded and the external laws' commands it allowed, allowed
// again for the tasks (the spec names them)
std::string AllowedArguments(const SweepSpec& spec) {
  std::string args;
  for (const nlohmann::json& p : LoadedPlugins()) args += " --plugin " + Quote(p["path"].get<std::string>());
  std::set<std::string> commands;
  for (const SweepEpisode& e : spec.episodes) {
    if (e.config.controller.params.contains("command")) commands.insert(e.config.controller.params["command"]);
  }
  for (const std::string& c : commands) args += " --command " + Quote(c);
  return args;
}

// a raised --max-episodes, passed on to the tasks and the summary job
std::string MaxEpisodesArgument(const SlurmOptions& o) {
  return o.max_episodes == kDefaultMaxEpisodes ? "" : " --max-episodes " + std::to_string(o.max_episodes);
}

// Writes the spec and both scripts under DIR, submits the array and then the summary job
// after it; a refusal takes back what this call wrote (and cancels an array whose summary
// job was refused). Returns the two job ids.
std::pair<std::string, std::string> SubmitJobs(const fs::path& dir, const SweepSpec& spec, const std::string& array,
                                               const std::string& summary) {
  const fs::path slurm = dir / "slurm";
  const bool created = !fs::exists(dir);
  const bool had_spec = fs::exists(dir / "spec.json");
  std::error_code ec;
  auto take_back = [&] {
    if (created) {
      fs::remove_all(dir, ec);
      return;
    }
    fs::remove(slurm / "array.sbatch", ec);
    fs::remove(slurm / "summary.sbatch", ec);
    if (!had_spec) fs::remove(dir / "spec.json", ec);
  };
  fs::create_directories(slurm / "logs", ec);
  if (ec) throw EnvironmentError("slurm: cannot create '" + (slurm / "logs").string() + "': " + ec.message());
  std::string array_job, summary_job;
  try {
    WriteFileAtomically((dir / "spec.json").string(), spec.source.dump(2) + "\n");
    WriteFileAtomically((slurm / "array.sbatch").string(), array);
    WriteFileAtomically((slurm / "summary.sbatch").string(), summary);
    array_job = Submit(slurm / "array.sbatch", "");
  } catch (...) {
    take_back();
    throw;
  }
  try {
    summary_job = Submit(slurm / "summary.sbatch", "--dependency=afterany:" + array_job + " ");
  } catch (const EnvironmentError& e) {
    // an array without its summary job is not what was asked for: cancel it
    const int cancelled = std::system(("scancel " + array_job + " >/dev/null 2>&1").c_str());
    take_back();
    throw EnvironmentError(std::string(e.what()) + (cancelled == 0 ? "; cancelled" : "; could not cancel") +
                           " job array " + array_job);
  }
  return {array_job, summary_job};
}

// The number of array tasks (shards): a rerun into DIR keeps what it was submitted with
// (DIR/slurm/tasks), and must be of the same spec; else --tasks, else min(episodes, 32).
int TaskCount(const SlurmOptions& o, const SweepSpec& spec, const fs::path& dir) {
  int tasks = o.tasks;
  if (fs::exists(dir / "spec.json")) {
    if (LoadSweepFolderSpec(dir.string()) != spec.source) {
      throw UsageError("slurm: '" + dir.string() + "' holds a sweep of another spec");
    }
    std::ifstream in(dir / "slurm" / "tasks");
    int before = 0;
    if (in >> before) {
      if (tasks && tasks != before) {
        throw UsageError("slurm: '" + dir.string() + "' was submitted as " + std::to_string(before) +
                         " tasks; rerun with --tasks " + std::to_string(before) + " or into a new folder");
      }
      tasks = before;
    }
  }
  if (!tasks) tasks = std::max<int>(1, std::min<int>(32, spec.episodes.size()));
  return std::min<int>(tasks, std::max<size_t>(1, spec.episodes.size()));
}

// the options that go into the scripts as words: each one a shell and sbatch take as one
void CheckOptions(const SlurmOptions& o) {
  if (o.out_dir.empty()) throw UsageError("slurm: --out is required");
  if (o.tasks < 0 || o.max_concurrent < 0) throw UsageError("slurm: --tasks and --max-concurrent must be >= 0");
  if (o.cpus_per_task < 1 || o.cpus_per_task > 256) throw UsageError("slurm: --cpus-per-task must be in 1..256");
  for (const std::string* field : {&o.partition, &o.time, &o.summary_time}) {
    if (field->find_first_of(" \n'\"\\$`") != std::string::npos) throw UsageError("slurm: '" + *field + "' is not one word");
  }
  for (const std::string& a : o.sbatch_args) {
    if (a.rfind("--", 0) != 0 || a.size() < 3 || a.find_first_of(" \n'\"\\$`") != std::string::npos) {
      throw UsageError("slurm: --sbatch-arg '" + a + "' is not one sbatch option word (like --account=A or --mem=4G)");
    }
  }
  for (const std::string& line : o.setup) {
    if (line.empty() || line.find_first_of("\n\r") != std::string::npos) {
      throw UsageError("slurm: --setup takes one shell line, not '" + line + "'");
    }
  }
}

}  // namespace

void RunSlurmCommand(const SlurmOptions& o) {
  CheckOptions(o);
  const SweepSpec spec = o.spec.empty()
                             ? ParseSweepSpec(nlohmann::json::parse(DefaultSweepSpec()), CodeVersion(), o.max_episodes)
                             : LoadSweepSpec(o.spec, CodeVersion(), o.max_episodes);
  const fs::path dir = fs::absolute(o.out_dir).lexically_normal();
  const fs::path slurm = dir / "slurm";
  const int tasks = TaskCount(o, spec, dir);
  // what is recorded, and by which build: the tasks would refuse another build's records
  const RecordedEpisodes recorded = ScanRecords(dir.string(), spec);
  if (!o.reuse_other_builds) RefuseOtherBuilds(recorded, dir.string(), "slurm");
  if (!recorded.foreign.empty()) {
    throw UsageError("slurm: '" + dir.string() + "' holds " + std::to_string(recorded.foreign.size()) +
                     " records of no episode of this spec (first: '" + recorded.foreign_example +
                     "'); sweep into another --out");
  }
  std::set<int> shards;
  int missing = 0;
  for (const SweepEpisode& e : spec.episodes) {
    if (recorded.ids.count(e.id)) continue;
    shards.insert(e.index % tasks);
    ++missing;
  }
  if (shards.empty() && !o.dry_run) {
    RebuildSummary(dir.string(), o.max_episodes);
    std::printf("slurm: every episode of '%s' has a record; nothing to submit (wrote %s)\n", dir.c_str(),
                (dir / "summary.json").c_str());
    return;
  }

  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  // a job name of the spec's name, in the characters sbatch and a shell take as one word
  std::string name = "servobench-" + (spec.name.empty() ? std::string("sweep") : spec.name);
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' ? c : '_';
  const std::string array = JobScript(
      name, (slurm / "logs" / "task-%a.job-%A.out").string(), o.time,
      "#SBATCH --array=" + Join(shards) + (o.max_concurrent ? "%" + std::to_string(o.max_concurrent) : "") + "\n" +
          "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n",
      "# task i of " + std::to_string(tasks) + ": the episodes whose index % " + std::to_string(tasks) +
          " == i, appended to records/shard-i-of-" + std::to_string(tasks) + ".jsonl\n" + "exec " + Quote(exe) +
          " sweep " + Quote((dir / "spec.json").string()) + " --out " + Quote(dir.string()) +
          " --shard \"${SLURM_ARRAY_TASK_ID}/" + std::to_string(tasks) + "\" --layout jsonl --no-summary" +
          (o.reuse_other_builds ? " --reuse-other-builds" : "") + MaxEpisodesArgument(o) + AllowedArguments(spec) +
          "\n",
      o);
  // the summary job reads records for a few seconds a thousand: not the tasks' time
  const std::string summary = JobScript(name + "-summary", (slurm / "logs" / "summary-%j.out").string(),
                                        o.summary_time, "",
                                        "exec " + Quote(exe) + " summary " + Quote(dir.string()) +
                                            MaxEpisodesArgument(o) + AllowedArguments(spec) + "\n",
                                        o);

  if (o.dry_run) {
    // what it prints is written, so that the commands it prints work as they stand
    std::error_code ec;
    fs::create_directories(slurm / "logs", ec);
    if (ec) throw EnvironmentError("slurm: cannot create '" + (slurm / "logs").string() + "': " + ec.message());
    WriteFileAtomically((dir / "spec.json").string(), spec.source.dump(2) + "\n");
    WriteFileAtomically((slurm / "array.sbatch").string(), array);
    WriteFileAtomically((slurm / "summary.sbatch").string(), summary);
    std::printf("# %s (%d episodes without a record, shards %s of %d)\n%s\n# %s\n%s\n"
                "# submit both (what slurm without --dry-run does):\n"
                "jid=$(sbatch --parsable %s) && sbatch --dependency=afterany:\"${jid%%%%;*}\" %s\n",
                (slurm / "array.sbatch").c_str(), missing, Join(shards).c_str(), tasks, array.c_str(),
                (slurm / "summary.sbatch").c_str(), summary.c_str(), Quote((slurm / "array.sbatch").string()).c_str(),
                Quote((slurm / "summary.sbatch").string()).c_str());
    return;
  }
  const auto [array_job, summary_job] = SubmitJobs(dir, spec, array, summary);
  WriteFileAtomically((slurm / "tasks").string(), std::to_string(tasks) + "\n");
  std::printf("slurm: submitted job array %s (shards %s of %d: %d episodes without a record) and summary job %s\n",
              array_job.c_str(), Join(shards).c_str(), tasks, missing, summary_job.c_str());
  std::printf("slurm: records in %s/records, logs in %s/logs; %s/summary.json once job %s has run\n", dir.c_str(),
              slurm.c_str(), dir.c_str(), summary_job.c_str());
}

}  // namespace servobench
