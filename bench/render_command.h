#pragma once
// `servobench render`: one stereo pair of a scene's rig, written as PNGs plus a JSON file
// with both cameras' intrinsics and extrinsics (OpenCV frame).

#include <string>

#include <nlohmann/json.hpp>

namespace servobench {

class Renderer;
class World;
struct RigInfo;

struct RenderCommandOptions {
  std::string scene;
  std::string rig;
  int width = 320;
  int height = 240;
  bool depth = false;        // also write 16-bit depth PNGs in millimetres
  bool shadows = false;
  int multisamples = 0;
  std::string out_dir;
};

/// Renders and writes the pair; nothing is left in out_dir when it fails. Throws
/// UsageError or EnvironmentError with a one-line message.
void RunRenderCommand(const RenderCommandOptions& options);

/// Renders one rig's pair of the world in its current state and writes it to out_dir
/// (left.png, right.png, optional left_depth.png / right_depth.png, cameras.json), each
/// file through a temporary name and a rename, so a failure leaves no partial file.
void RenderRigTo(World& world, Renderer& renderer, const RigInfo& rig, bool depth,
                 const std::string& out_dir, nlohmann::json metadata);

}  // namespace servobench
