// servobench: the command line. Exceptions become one line on stderr and an exit code:
// 2 for usage errors (bad spec, unknown name, out-of-range value), 3 for environment
// errors (missing model, no EGL, unwritable output), 4 for anything else (a bug).

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "bench/check_command.h"
#include "bench/compare.h"
#include "bench/describe_command.h"
#include "bench/figures_command.h"
#include "bench/merge.h"
#include "bench/plugins.h"
#include "bench/python_script.h"
#include "benchmarks/microbenchmarks.h"
#include "bench/render_command.h"
#include "bench/run_command.h"
#include "bench/slurm.h"
#include "bench/suite.h"
#include "bench/summary.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "controllers/external.h"
#include "harness/errors.h"
#include "harness/scenario.h"
#include "harness/scenes.h"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitEnvironment = 3;
constexpr int kExitInternal = 4;

std::string SceneNames() {
  std::string s;
  for (const auto& scene : servobench::Scenes()) s += (s.empty() ? "" : "|") + scene.name;
  return s;
}

}  // namespace

// One flat list of every subcommand and its options, then one dispatch: longer than a
// function should be, kept whole so that the whole command line reads in one place.
int main(int argc, char** argv) {
  // one episode at a time per process, one process per core: OpenCV's own worker threads
  // (TBB) only contend with the other workers for the cores (measured: 6% of a rendered
  // episode of the default scenario in TBB and sched_yield). An explicit OPENCV_FOR_THREADS_NUM wins.
  if (!std::getenv("OPENCV_FOR_THREADS_NUM")) cv::setNumThreads(0);
  CLI::App app{"servobench: a benchmark harness for stereo visual servoing on MuJoCo"};
  app.require_subcommand(1);
  // plug-ins, for every command that may meet a law from one
  std::vector<std::string> plugins;
  bool allow_plugins = false;
  auto plugin_options = [&](CLI::App* command) {
    command->add_option("--plugin", plugins, "load a plug-in (a shared library, harness/plugin.h) first (repeatable)");
    command->add_flag("--allow-plugins", allow_plugins, "load the plug-ins a spec or sweep folder names");
  };
  // external laws' commands, for every command that may start one
  std::vector<std::string> commands;
  bool allow_commands = false;
  auto command_options = [&](CLI::App* command) {
    command->add_option("--command", commands,
                        "the external law's command (run: sets it; sweep, slurm: allows the spec's)");
    command->add_flag("--allow-commands", allow_commands, "run the external laws' commands a spec or record names");
  };

  servobench::RenderCommandOptions render;
  CLI::App* render_cmd = app.add_subcommand(
      "render", "Render a scene's stereo pair (PNG) and write both cameras' parameters (JSON)");
  render_cmd->add_option("--scene", render.scene, SceneNames())->required();
  render_cmd->add_option("--rig", render.rig, "eye_in_hand|head")->required();
  render_cmd->add_option("--width", render.width, "image width in pixels (default 320)");
  render_cmd->add_option("--height", render.height, "image height in pixels (default 240)");
  render_cmd->add_flag("--depth", render.depth, "also write depth as 16-bit PNG in mm");
  render_cmd->add_flag("--shadows", render.shadows, "render shadows (slow on llvmpipe)");
  render_cmd->add_option("--multisamples", render.multisamples, "MSAA samples (default 0)");
  render_cmd->add_option("--out", render.out_dir, "output folder")->required();

  servobench::RunCommandOptions run;
  CLI::App* run_cmd = app.add_subcommand("run", "Run one servoing episode and write its record (JSON)");
  run_cmd->add_option("--from", run.from,
                      "replay the configuration of a run or sweep-episode record (flags below override it)");
  run_cmd->add_option("--scenario", run.scenario, "a scenario (listed below; default: the record's, else " + std::string(servobench::kDefaultScenario) + ")");
  run_cmd->add_option("--controller", run.controller,
                      "a law of the kind the scenario takes (listed below; default: the scenario's)");
  run_cmd->footer([] { return servobench::RegistryOverview(); });
  run_cmd->add_option("--param", run.params,
                      "PATH=VALUE: set any field of the configuration, e.g. controller.angle_unit=rad, "
                      "scenario_params.start.rotation_deg=30, episode.timeout_s=20 (repeatable)");
  // the flag aliases the episode, the laws and the scenarios define (config/flag_alias.h)
  for (const servobench::FlagAlias& flag : servobench::RunFlags()) {
    std::vector<std::string>& values = run.flags[flag.name];
    if (flag.arity == 0) {
      run_cmd->add_flag_callback(flag.name, [&values] { values = {"true"}; }, flag.help);
    } else {
      run_cmd->add_option(flag.name, values, flag.help)->expected(flag.arity);
    }
  }
  run_cmd->add_option("--video", run.video, "record both views with features drawn (.avi)");
  run_cmd->add_option("--out", run.out, "the run record (JSON)")->required();

  std::vector<std::string> figure_runs;
  std::string figures_out;
  CLI::App* figures_cmd = app.add_subcommand(
      "figures", "Draw run records (Cervera et al.'s Fig. 6/7, the head scenarios' phases) or a sweep's "
                 "success and convergence against gain (PNG)");
  figures_cmd->add_option("runs", figure_runs, "run records (JSON), or one sweep folder or summary.json")->required();
  figures_cmd->add_option("--out", figures_out, "output folder")->required();

  servobench::SweepOptions sweep;
  std::string shard;
  CLI::App* sweep_cmd = app.add_subcommand(
      "sweep", "Run every episode of a sweep spec (default: the embedded Cervera 2D vs 3D spec)");
  sweep_cmd->add_option("spec", sweep.spec, "sweep spec (JSON, format 1)");
  sweep_cmd->add_option("--out", sweep.out_dir, "output folder")->required();
  sweep_cmd->add_option("-j,--jobs", sweep.jobs,
                        "worker processes (default: the CPUs this process may use: SLURM_CPUS_PER_TASK, "
                        "else its CPU affinity)");
  sweep_cmd->add_option("--shard", shard, "i/N: run the episodes whose index % N == i");
  sweep_cmd->add_flag("--force", sweep.force, "recompute episodes that already have a record");
  sweep_cmd->add_flag("--reuse-other-builds", sweep.reuse_other_builds,
                      "resume onto records that another build (commit or uncommitted change) wrote");
  sweep_cmd->add_flag("--quiet", sweep.quiet, "no progress lines");
  std::string sweep_layout = "files";
  sweep_cmd->add_option("--layout", sweep_layout,
                        "records as files (default: episodes/<id>.json) | jsonl (records/<shard>.jsonl, "
                        "one line per episode: for clusters)");
  bool no_summary = false;
  sweep_cmd->add_flag("--no-summary", no_summary, "write the records only (a cluster task; summary DIR later)");
  sweep_cmd->add_flag("--retry-crashed", sweep.retry_crashed,
                      "run crashed episodes again (those a SIGKILL ended, the OOM killer's, run again anyway, once)");
  int64_t max_episodes = servobench::kDefaultMaxEpisodes;
  const std::string max_episodes_help = "refuse a spec that expands to more episodes than this (default " +
                                        std::to_string(servobench::kDefaultMaxEpisodes) + ")";

  servobench::SlurmOptions slurm;
  CLI::App* slurm_cmd = app.add_subcommand(
      "slurm", "Run a sweep on a Slurm cluster: a job array of shards and a summary job after it (sbatch)");
  slurm_cmd->add_option("spec", slurm.spec, "sweep spec (JSON, format 1; default: the embedded spec)");
  slurm_cmd->add_option("--out", slurm.out_dir, "output folder on a file system every node sees")->required();
  slurm_cmd->add_option("--tasks", slurm.tasks, "array tasks, one shard each (default: min(episodes, 32))");
  slurm_cmd->add_option("--max-concurrent", slurm.max_concurrent, "tasks running at once (%M; default: no limit)");
  slurm_cmd->add_option("--cpus-per-task", slurm.cpus_per_task, "CPUs (workers) per task (default 1)");
  slurm_cmd->add_option("--partition", slurm.partition, "sbatch --partition");
  slurm_cmd->add_option("--time", slurm.time, "sbatch --time, per task");
  slurm_cmd->add_option("--summary-time", slurm.summary_time, "sbatch --time of the summary job (default: none given)");
  slurm_cmd->add_option("--sbatch-arg", slurm.sbatch_args,
                        "one more sbatch option for both jobs, e.g. --sbatch-arg=--account=A --sbatch-arg=--mem=4G; "
                        "repeat it");
  slurm_cmd->add_option("--setup", slurm.setup,
                        "a shell line both jobs run before servobench, e.g. --setup 'module load mujoco'; repeat it");
  slurm_cmd->add_flag("--dry-run", slurm.dry_run,
                      "write the spec and scripts into DIR and print them with the commands that submit them; "
                      "submit nothing");
  slurm_cmd->add_flag("--reuse-other-builds", slurm.reuse_other_builds,
                      "rerun onto records that another build wrote (passed on to the tasks)");

  std::vector<std::string> merge_dirs;
  std::string merge_out, merge_layout = "files";
  CLI::App* merge_cmd = app.add_subcommand(
      "merge", "Merge sweep folders of one spec into a new folder (refuses records of one episode that differ)");
  merge_cmd->add_option("dirs", merge_dirs, "sweep output folders")->required();
  merge_cmd->add_option("--out", merge_out, "the new folder")->required();
  merge_cmd->add_option("--layout", merge_layout, "files (default) | jsonl");

  std::string summary_dir;
  CLI::App* summary_cmd = app.add_subcommand("summary", "Rebuild DIR/summary.json from its records");
  summary_cmd->add_option("dir", summary_dir, "sweep output folder")->required();
  std::string summary_pool;
  summary_cmd->add_option("--pool", summary_pool,
                          "print rows pooled over this field of the groups (e.g. calibration, task, perturbation)");

  std::string compare_base, compare_new, compare_tolerances;
  CLI::App* compare_cmd = app.add_subcommand(
      "compare", "Compare two sweep summaries episode by episode (or as populations); exit 1 on a regression");
  compare_cmd->add_option("base", compare_base, "baseline summary.json")->required();
  compare_cmd->add_option("new", compare_new, "new summary.json")->required();
  compare_cmd->add_option("--tolerances", compare_tolerances, "JSON: {metric: {abs, rel}}");
  servobench::CompareOptions compare;
  compare_cmd->add_flag("--allow-spec-change", compare.allow_spec_change, "compare summaries of different specs");
  compare_cmd->add_flag("--population", compare.population,
                        "test the groups as populations (Fisher, Mann-Whitney) even where episodes pair up");
  compare_cmd->add_option("--alpha", compare.alpha, "significance level of the population test (default 0.05)");
  compare_cmd->add_option("--pair", compare.pair,
                          "what a change did instead of a gate: FIELD=A:FIELD=B (e.g. gains=0.1:gains=0.2) or a "
                          "FIELD alone; each paired difference with its interval and p-value");

  std::vector<std::string> report_folders;
  std::string report_out;
  int report_courses = 300;
  CLI::App* report_cmd = app.add_subcommand(
      "report", "One self-contained HTML page of sweep folders: scorecard, success against condition, "
                "performance profiles, retreat/excursion/straightness, comparison, a drill-down to each episode");
  report_cmd->add_option("folders", report_folders, "sweep folders (their summary.json, scorecard.json)")->required();
  report_cmd->add_option("--out", report_out, "the page (HTML)")->required();
  report_cmd->add_option("--max-courses", report_courses, "episodes per folder whose course is inlined (default 300)");
  int report_inline = 5000;
  report_cmd->add_option("--max-inline", report_inline,
                         "episodes per folder whose metrics the drill-down inlines; the others link their record "
                         "(default 5000)");

  servobench::CheckOptions check;
  CLI::App* check_cmd = app.add_subcommand(
      "check", "A twist law's set-up checks before a suite run: zero twist and holding at the goal, the restoring "
               "direction along and about each axis; exit 1 when one fails");
  check_cmd->add_option("--controller", check.controller, "the law: its name or a spec's controller entry (JSON)")
      ->required();
  check_cmd->add_option("--scenario", check.scenario, "free_camera (default), dots, poster or clutter");
  check_cmd->add_flag("--ideal", check.ideal, "ideal perception (the law alone) instead of rendered images");

  servobench::SuiteCommandOptions suite;
  std::string suite_target;
  CLI::App* suite_cmd = app.add_subcommand(
      "suite", "A standard suite (tasks x conditions x pinned starts): list | describe [NAME] | "
               "run [NAME] --controller X --out DIR [--quick] | spec [NAME] --controller X [--quick] | score DIR");
  suite_cmd->add_option("action", suite.action, "list, describe, spec (print the sweep spec it runs as), run or score")
      ->required();
  suite_cmd->add_option("target", suite_target, "the suite (name or file; default servobench-v1), or score's folder");
  suite_cmd->add_option("--controller", suite.controllers,
                        "a law to run: its name or a spec's controller entry as JSON; give it again for more laws");
  suite_cmd->add_flag("--quick", suite.quick, "the quick form: the first start of each rotation third");
  suite_cmd->add_option("--out", suite.sweep.out_dir, "run: the sweep folder");
  suite_cmd->add_option("-j,--jobs", suite.sweep.jobs, "run: worker processes (default: the CPUs this process may use)");
  suite_cmd->add_flag("--quiet", suite.sweep.quiet, "run: no progress lines");
  suite_cmd->add_flag("--reuse-other-builds", suite.sweep.reuse_other_builds,
                      "run: resume onto records that another build wrote");

  CLI::App* bench_cmd = app.add_subcommand(
      "bench", "Time the stages of a control cycle (Google Benchmark; its flags follow)");
  bench_cmd->allow_extras();
  bool bench_python = false;
  bench_cmd->add_flag("--python", bench_python,
                      "time the Python module instead: env.step against the loop's cycle, in-process laws against "
                      "the subprocess protocol, vector(2) (/usr/bin/python3 -m servobench bench; its flags follow: "
                      "--cycles N, --rounds N, --out FILE)");

  CLI::App* print_spec_cmd =
      app.add_subcommand("default-spec", "Print the embedded default sweep spec");

  std::string describe_name;
  CLI::App* describe_cmd = app.add_subcommand(
      "describe", "List the scenarios, laws and metrics, or one's parameters (path, type, default, doc)");
  describe_cmd->add_option("name", describe_name, "a scenario, a law, 'episode' or 'metrics'");

  CLI::App* scenes_cmd =
      app.add_subcommand("scenes", "List every scene and its stereo rigs, one 'scene rig' a line");

  for (CLI::App* command : {run_cmd, sweep_cmd, summary_cmd, merge_cmd, slurm_cmd, describe_cmd, suite_cmd, check_cmd}) {
    plugin_options(command);
  }
  for (CLI::App* command : {sweep_cmd, summary_cmd, merge_cmd, slurm_cmd}) {
    command->add_option("--max-episodes", max_episodes, max_episodes_help);
  }
  for (CLI::App* command : {run_cmd, sweep_cmd, slurm_cmd, suite_cmd, check_cmd}) command_options(command);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "servobench: %s (see --help)\n", servobench::PrintableText(e.what()).c_str());
    return kExitUsage;
  }

  try {
    servobench::SetPluginPolicy(plugins, allow_plugins);
    servobench::SetCommandPolicy(commands, allow_commands);
    if (run_cmd->parsed()) {
      if (commands.size() > 1) throw servobench::UsageError("run: give --command once");
      if (!commands.empty()) run.command = commands.front();
      for (auto it = run.flags.begin(); it != run.flags.end();) it = it->second.empty() ? run.flags.erase(it) : ++it;
    }
    for (const std::string& p : plugins) servobench::LoadPlugin(p);
    if (render_cmd->parsed()) servobench::RunRenderCommand(render);
    if (run_cmd->parsed()) servobench::RunRunCommand(run);
    if (figures_cmd->parsed()) return servobench::RunFiguresCommand(figure_runs, figures_out);
    if (sweep_cmd->parsed()) {
      if (!shard.empty()) servobench::ParseShard(shard, &sweep.shard_index, &sweep.shard_count);
      sweep.layout = servobench::ParseRecordLayout(sweep_layout);
      sweep.write_summary = !no_summary;
      sweep.max_episodes = max_episodes;
      servobench::RunSweep(sweep);
    }
    if (slurm_cmd->parsed()) {
      slurm.max_episodes = max_episodes;
      servobench::RunSlurmCommand(slurm);
    }
    if (merge_cmd->parsed()) {
      const int n =
          servobench::RunMergeCommand(merge_dirs, merge_out, servobench::ParseRecordLayout(merge_layout), max_episodes);
      std::printf("merged %d records into %s\n", n, merge_out.c_str());
    }
    if (summary_cmd->parsed()) {
      const nlohmann::json head = servobench::RebuildSummary(summary_dir, max_episodes);
      // pooled rows take their medians from the episodes, which only the file holds whole
      std::printf("%s", servobench::SummaryTable(summary_pool.empty() ? head : servobench::ReadSummaryFile(summary_dir),
                                                 summary_pool).c_str());
      std::printf("wrote %s/summary.json\n", summary_dir.c_str());
    }
    if (compare_cmd->parsed()) {
      compare.tolerances_path = compare_tolerances;
      if (!compare.pair.empty()) return servobench::RunPairedAnalysis(compare_base, compare_new, compare);
      return servobench::RunCompareCommand(compare_base, compare_new, compare);
    }
    if (check_cmd->parsed()) return servobench::RunCheckCommand(check);
    if (report_cmd->parsed()) {
      if (report_courses < 0 || report_inline < 0) {
        throw servobench::UsageError("report: --max-courses and --max-inline must be at least 0");
      }
      std::vector<std::string> args = report_folders;
      args.insert(args.end(), {"--out", report_out, "--max-courses", std::to_string(report_courses), "--max-inline",
                               std::to_string(report_inline)});
      return servobench::RunProjectScript("report.py", args);
    }
    if (suite_cmd->parsed()) {
      if (suite.action == "score") {
        suite.sweep.out_dir = suite_target;
      } else if (!suite_target.empty()) {
        suite.suite = suite_target;
      }
      servobench::RunSuiteCommand(suite);
    }
    if (bench_cmd->parsed()) {
      std::vector<std::string> extras = bench_cmd->remaining();
      if (bench_python) return servobench::RunPythonBenchmark(extras);
      std::vector<char*> args = {argv[0]};
      for (std::string& e : extras) args.push_back(e.data());
      int n = static_cast<int>(args.size());
      return servobench::RunMicrobenchmarks(n, args.data());
    }
    if (describe_cmd->parsed()) servobench::RunDescribeCommand(describe_name);
    if (print_spec_cmd->parsed()) std::printf("%s\n", servobench::DefaultSweepSpec());
    if (scenes_cmd->parsed()) {
      for (const auto& scene : servobench::Scenes()) {
        for (const auto& rig : scene.rigs) std::printf("%s %s\n", scene.name.c_str(), rig.name.c_str());
      }
    }
    return 0;
  } catch (const servobench::UsageError& e) {   // and ConfigError: the user's input
    std::fprintf(stderr, "servobench: %s\n", e.what());
    return kExitUsage;
  } catch (const servobench::EnvironmentError& e) {
    std::fprintf(stderr, "servobench: %s\n", e.what());
    return kExitEnvironment;
  } catch (const std::exception& e) {
    // a bug, still one line and an exit code rather than an abort
    std::fprintf(stderr, "servobench: internal error: %s\n", servobench::PrintableText(e.what()).c_str());
    return kExitInternal;
  }
}
