#include "harness/scenes.h"

#include <filesystem>

#include <cstdlib>

#include "harness/errors.h"

namespace servobench {

const std::vector<SceneInfo>& Scenes() {
  static const RigInfo kEyeInHand{"eye_in_hand", "eye_in_hand_left", "eye_in_hand_right"};
  static const RigInfo kHead{"head", "head_left", "head_right"};
  static const std::vector<SceneInfo> kScenes = {
      {"pliers", "scenes/pliers/scene.xml", "home", {kEyeInHand},
       "orange pliers on a black floor below the eye-in-hand stereo rig (Cervera et al.)"},
      {"peg_in_hole", "scenes/peg_in_hole/scene.xml", "home", {kHead},
       "peg board, pegs, arm with gripper and the external stereo head (Pauli et al.)"},
      {"dots", "scenes/dots/scene.xml", "home", {kEyeInHand},
       "four coloured dots on a black floor below the eye-in-hand stereo rig (the classic laws)"},
      {"free_camera", "scenes/free_camera/scene.xml", "home", {kEyeInHand},
       "the dots below a free-flying camera: the eye-in-hand rig and a mono camera on a mocap body"},
      {"poster_free_camera", "scenes/poster/free_camera.xml", "home", {kEyeInHand},
       "the free camera over a textured poster with the dots on it (image-based laws)"},
      {"poster_arm", "scenes/poster/arm.xml", "home", {kEyeInHand},
       "the eye-in-hand arm over a textured poster with the dots on it (image-based laws)"},
      {"clutter_free_camera", "scenes/clutter/free_camera.xml", "home", {kEyeInHand},
       "the free camera over the dots' poster among textured objects on a textured floor"},
      {"clutter_arm", "scenes/clutter/arm.xml", "home", {kEyeInHand},
       "the eye-in-hand arm over the dots' poster among textured objects on a textured floor"},
  };
  return kScenes;
}

const SceneInfo& FindScene(const std::string& name) {
  std::string known;
  for (const SceneInfo& s : Scenes()) {
    if (s.name == name) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw UsageError("unknown scene '" + name + "' (known: " + known + ")");
}

const RigInfo& FindRig(const SceneInfo& scene, const std::string& rig) {
  std::string known;
  for (const RigInfo& r : scene.rigs) {
    if (r.name == rig) return r;
    known += (known.empty() ? "" : ", ") + r.name;
  }
  throw UsageError("scene '" + scene.name + "' has no rig '" + rig + "' (it has: " + known + ")");
}

std::string ModelsDir() {
  const char* env = std::getenv("SERVOBENCH_MODELS");
  if (env && *env) return env;
  // an installed executable: PREFIX/bin/servobench with PREFIX/share/servobench/models
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "servobench" / "models";
    if (std::filesystem::is_directory(installed, ec)) return installed.string();
  }
  return SERVOBENCH_MODELS_DIR;
}

std::string ModelPath(const SceneInfo& scene) { return ModelsDir() + "/" + scene.model; }

}  // namespace servobench
