// servobench: the command line. Exceptions become one line on stderr and an exit code:
// 2 for usage errors, 3 for environment errors (missing model, no EGL, unwritable output).

#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "bench/render_command.h"
#include "harness/errors.h"
#include "harness/scenes.h"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitEnvironment = 3;

std::string SceneNames() {
  std::string s;
  for (const auto& scene : servobench::Scenes()) s += (s.empty() ? "" : "|") + scene.name;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"servobench: a benchmark harness for stereo visual servoing on MuJoCo"};
  app.require_subcommand(1);

  servobench::RenderCommandOptions render;
  CLI::App* render_cmd = app.add_subcommand(
      "render", "Render a scene's stereo pair (PNG) and write both cameras' parameters (JSON)");
  render_cmd->add_option("--scene", render.scene, SceneNames())->required();
  render_cmd->add_option("--rig", render.rig, "eye_in_hand|head")->required();
  render_cmd->add_option("--width", render.width, "image width in pixels (default 320)");
  render_cmd->add_option("--height", render.height, "image height in pixels (default 240)");
  render_cmd->add_flag("--depth", render.depth, "also write depth as 16-bit PNG in mm");
  render_cmd->add_flag("--shadows", render.shadows, "render shadows (slow on llvmpipe)");
  render_cmd->add_option("--multisamples", render.multisamples, "MSAA samples (default 0)");
  render_cmd->add_option("--out", render.out_dir, "output folder")->required();

  CLI::App* scenes_cmd =
      app.add_subcommand("scenes", "List every scene and its stereo rigs, one 'scene rig' a line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "servobench: %s (see --help)\n", e.what());
    return kExitUsage;
  }

  try {
    if (render_cmd->parsed()) servobench::RunRenderCommand(render);
    if (scenes_cmd->parsed()) {
      for (const auto& scene : servobench::Scenes()) {
        for (const auto& rig : scene.rigs) std::printf("%s %s\n", scene.name.c_str(), rig.name.c_str());
      }
    }
    return 0;
  } catch (const servobench::UsageError& e) {
    std::fprintf(stderr, "servobench: %s\n", e.what());
    return kExitUsage;
  } catch (const servobench::EnvironmentError& e) {
    std::fprintf(stderr, "servobench: %s\n", e.what());
    return kExitEnvironment;
  }
}
