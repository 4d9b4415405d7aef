// The arrows point down: each folder includes only the folders below it, and inside
// harness/ the types an episode is configured and recorded with (episode_config.h,
// episode_record.h, termination.h, metrics.h) include nothing that runs one. Read from
// the sources themselves, so a new include that points up fails here by name.

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

// every project include ("folder/file.h") of every source file under folder/
std::map<std::string, std::set<std::string>> IncludesUnder(const std::string& folder) {
  std::map<std::string, std::set<std::string>> out;
  const std::regex include(R"(^#include "([a-z_]+/[a-z_0-9/]+\.h)\")");
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(SERVOBENCH_SOURCE_DIR) / folder)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".h" && ext != ".cc") continue;
    std::ifstream in(entry.path());
    std::string line;
    std::smatch m;
    const std::string name = fs::relative(entry.path(), SERVOBENCH_SOURCE_DIR).string();
    while (std::getline(in, line)) {
      if (std::regex_search(line, m, include)) out[name].insert(m[1].str());
    }
  }
  return out;
}

std::string FolderOf(const std::string& include) { return include.substr(0, include.find('/')); }

TEST(LayeringTest, EachFolderIncludesOnlyTheFoldersBelowIt) {
  // what each library may include besides itself (docs/architecture.md's table)
  const std::map<std::string, std::set<std::string>> below = {
      {"geometry", {}},
      {"config", {}},
      {"perception", {"geometry", "config"}},
      {"controllers", {"geometry", "config", "perception"}},
      {"harness", {"geometry", "config", "perception", "controllers"}},
      {"bench", {"geometry", "config", "perception", "controllers", "harness"}},
      {"benchmarks", {"geometry", "config", "perception", "controllers", "harness", "bench"}},
      {"python", {"geometry", "config", "perception", "controllers", "harness", "bench"}},
  };
  int files = 0;
  for (const auto& [folder, allowed] : below) {
    for (const auto& [file, includes] : IncludesUnder(folder)) {
      ++files;
      for (const std::string& inc : includes) {
        const std::string to = FolderOf(inc);
        // the executable's bench subcommand sits above every library: it runs the benchmarks
        if (file == "bench/commands/bench.cc" && to == "benchmarks") continue;
        EXPECT_TRUE(to == folder || allowed.count(to)) << file << " includes " << inc << ", above " << folder;
      }
    }
  }
  EXPECT_GT(files, 50);   // the scan saw the sources
}

TEST(LayeringTest, AnEpisodesTypesIncludeNothingThatRunsOne) {
  const std::set<std::string> low = {"harness/episode_config.h", "harness/episode_config.cc",
                                     "harness/episode_record.h", "harness/episode_record.cc",
                                     "harness/termination.h", "harness/metrics.h"};
  const std::set<std::string> running = {"harness/episode.h", "harness/scenario.h", "harness/servo_loop.h",
                                         "harness/world.h", "harness/renderer.h"};
  const auto includes = IncludesUnder("harness");
  for (const std::string& file : low) {
    ASSERT_TRUE(includes.count(file) || fs::exists(fs::path(SERVOBENCH_SOURCE_DIR) / file)) << file;
    if (!includes.count(file)) continue;
    for (const std::string& inc : includes.at(file)) {
      EXPECT_FALSE(running.count(inc)) << file << " includes " << inc << ", which runs an episode";
    }
  }
  // running an episode is the top of harness/: nothing else in it includes episode.h
  for (const auto& [file, incs] : includes) {
    if (file != "harness/episode.cc") {
      EXPECT_FALSE(incs.count("harness/episode.h")) << file << " includes episode.h";
    }
  }
}

}  // namespace
