#pragma once
// Expects a configuration to be refused with a ConfigError whose message holds expected
// (its JSON path and what is wrong).

#include <string>

#include <gtest/gtest.h>

#include "harness/episode.h"

namespace servobench::testing {

inline void ExpectRefused(const Json& config, const std::string& expected) {
  try {
    EpisodeConfigFromJson(config);
    ADD_FAILURE() << "accepted " << config.dump();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

}  // namespace servobench::testing
