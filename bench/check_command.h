#pragma once
// `servobench check --controller X [--scenario S] [--ideal]`: a twist law's set-up checks
// before a suite run, each pass or fail, on a scenario whose start is a pose of the target
// in E (free_camera by default; poster for the image-based laws):
// - zero twist at the goal: started at the goal, its first twist is 0 (|v|, |ω| < 1e-6);
// - holds at the goal: started there, after 60 cycles the tool is within 0.5 mm and 0.05°;
// - restoring direction, per axis: started 10 mm off along x, y or z of E, or turned 3°
//   about one of them, after 5 cycles the pose error along it is smaller than at the start.
// Exit 0 when every check passes, 1 when one fails (2: bad input).

#include <string>

namespace servobench {

struct CheckOptions {
  std::string controller;             // a law's name or a spec's controller entry (JSON)
  std::string scenario = "free_camera";
  bool ideal = false;                 // ideal perception (the law alone); default rendered
};

int RunCheckCommand(const CheckOptions& options);

}  // namespace servobench
