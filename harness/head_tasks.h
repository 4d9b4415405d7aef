#pragma once
// The scenarios of Pauli, Schmidt and Sommer: the arm with the parallel-jaw gripper and
// the external stereo head, with the head calibrated against the arm by projection
// matrices (head_calibration.h) and the hand moved by TCP increments (tcp_servo.h).
//   optical_axis: servo the hand tip to the image centre in two planes X = X1, X2; the
//                 two end points estimate the camera's optical axis (§4)
//   inspection:   carry the grasped peg onto that axis, approach and turn it by servoing
//                 finger width and tilt, segment its face and pick the hole whose shape
//                 descriptor is nearest (§5)
//   peg_in_hole:  align the peg's bottom face with the hole rim in both images and insert
//                 it in the contact simulation (§6, §7); inspection chooses the hole unless
//                 one is given
// RunEpisode (episode.h) dispatches here; the record is the same kind as the pliers'.
// The scenarios live in head_task_*.cc around the shared head_task.h.

#include "harness/episode.h"

namespace servobench {

bool IsHeadScenario(const std::string& scenario);

EpisodeRecord RunHeadTaskEpisode(const EpisodeConfig& config, Renderer& renderer,
                                 const FrameSink& sink);

}  // namespace servobench
