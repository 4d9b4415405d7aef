#pragma once
// `servobench run`: one episode, its record written as JSON (and optionally a video).

#include <string>
#include <vector>

#include "harness/episode.h"

namespace servobench {

struct RunCommandOptions {
  std::string scenario = "pliers";
  std::string controller;
  double gain = 0;              // > 0: every diagonal entry of Λ
  std::string gains;            // "g1,...,g6"
  std::string calibration = "coarse";
  uint64_t seed = 1;
  std::string interaction = "current";
  std::string angle_unit = "deg";
  bool sampled_start = false;
  double start_rotation_deg = 45;
  std::vector<double> start_axis;    // rotation axis in the target frame (default 0 0 1)
  std::vector<double> start_offset;  // end-effector offset after the rotation (m, in E)
  double timeout_s = 0;          // 0: the scenario's default (pliers 180 s, head 600 s)
  double rate_hz = 30;
  int width = 0, height = 0;     // 0: the scenario's default (pliers 320x240, head 1280x960)
  int multisamples = -1;         // < 0: the scenario's default (pliers 0, head 4)
  // the head scenarios (optical_axis, inspection, peg_in_hole)
  double servo_factor = 0;       // 0: the law's default
  double eta_px = -1;            // < 0: the law's default
  std::string peg = "cylinder";
  std::string hole;              // empty: inspection chooses (peg_in_hole)
  std::vector<double> head;      // pan tilt verge zoom (rad, rad, rad, 1)
  std::string perception = "rendered";
  std::string video;
  std::string out;
};

/// Turns the command line into an episode configuration; throws UsageError.
EpisodeConfig EpisodeConfigFromOptions(const RunCommandOptions& options);

/// Runs and writes the record; prints a one-line summary on stdout.
void RunRunCommand(const RunCommandOptions& options);

}  // namespace servobench
