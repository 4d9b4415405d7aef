// servobench render: a scene's stereo pair as PNG, and both cameras' parameters.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/render_command.h"
#include "harness/scenes.h"

namespace servobench {
namespace {

std::string SceneNames() {
  std::string s;
  for (const auto& scene : Scenes()) s += (s.empty() ? "" : "|") + scene.name;
  return s;
}

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"render", "Render a scene's stereo pair (PNG) and write both cameras' parameters (JSON)",
     [](CLI::App* command, SharedOptions&) -> SubcommandRun {
       auto render = std::make_shared<RenderCommandOptions>();
       command->add_option("--scene", render->scene, SceneNames())->required();
       command->add_option("--rig", render->rig, "eye_in_hand|head")->required();
       command->add_option("--width", render->width, "image width in pixels (default 320)");
       command->add_option("--height", render->height, "image height in pixels (default 240)");
       command->add_flag("--depth", render->depth, "also write depth as 16-bit PNG in mm");
       command->add_flag("--shadows", render->shadows, "render shadows (slow on llvmpipe)");
       command->add_option("--multisamples", render->multisamples, "MSAA samples (default 0)");
       command->add_option("--out", render->out_dir, "output folder")->required();
       return [render] {
         RunRenderCommand(*render);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
