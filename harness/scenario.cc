// The scenario registry. Each scenario registers itself from its own file (scenario.h).

#include "harness/scenario.h"

namespace servobench {

ScenarioRegistry& Scenarios() {
  static ScenarioRegistry registry("scenario");
  return registry;
}

FlagAlias VectorFlag(std::string name, std::string path, int count, std::string help) {
  FlagAlias f{name, std::move(help), count, nullptr};
  f.apply = [name, path = std::move(path)](const std::vector<std::string>& v, Json* config) {
    Json numbers = Json::array();
    for (const std::string& x : v) numbers.push_back(FlagNumber(name, x));
    SetJsonPath(config, path, numbers.dump());
  };
  return f;
}

std::vector<FlagAlias> SampledStartFlags() {
  FlagAlias sampled{"--sampled-start", "draw the start from --start-seed (default: --seed)", 0, nullptr};
  sampled.apply = [](const std::vector<std::string>&, Json* config) {
    Json& start = (*config)["scenario_params"]["start"];
    start["sampled"] = true;
    start["seed"] = config->contains("seed") ? (*config)["seed"] : Json(1);   // --start-seed, later, wins
  };
  FlagAlias seed{"--start-seed", "seed of a sampled start (implies --sampled-start)", 1, nullptr};
  seed.apply = [](const std::vector<std::string>& v, Json* config) {
    Json& start = (*config)["scenario_params"]["start"];
    start["sampled"] = true;
    SetJsonPath(&start, "seed", v[0]);
  };
  return {sampled, seed};
}

}  // namespace servobench
