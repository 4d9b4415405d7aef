#pragma once
// The registry of scenes and of the stereo rigs each one carries, filled in scenes.cc.

#include <string>
#include <vector>

namespace servobench {

struct RigInfo {
  std::string name;           // "eye_in_hand" or "head"
  std::string left_camera;    // MJCF camera names
  std::string right_camera;
};

struct SceneInfo {
  std::string name;
  std::string model;          // MJCF path relative to the models folder
  std::string keyframe;       // the state to render and start from
  std::vector<RigInfo> rigs;
  std::string description;
};

/// Every registered scene, in a fixed order.
const std::vector<SceneInfo>& Scenes();
/// Throws UsageError listing the known scenes.
const SceneInfo& FindScene(const std::string& name);
/// Throws UsageError listing the scene's rigs.
const RigInfo& FindRig(const SceneInfo& scene, const std::string& rig);

/// The models folder: $SERVOBENCH_MODELS if set, else an installed executable's
/// PREFIX/share/servobench/models, else the source tree's models/.
std::string ModelsDir();
/// Absolute path of a scene's MJCF file.
std::string ModelPath(const SceneInfo& scene);

}  // namespace servobench
