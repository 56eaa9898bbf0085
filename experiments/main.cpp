// primscene: simulation-driven testbed for primitive-based semantic scene perception.
#include <CLI/CLI.hpp>

#include "commands.h"

#ifndef PRIMSCENE_DEFAULT_CONFIG
#define PRIMSCENE_DEFAULT_CONFIG "experiments/configs/kitchen58.yaml"
#endif

int main(int argc, char** argv) {
  using namespace primscene::cli;
  CLI::App app{"primscene: MuJoCo RGB-D simulation and primitive-based scene perception"};
  app.require_subcommand(1);

  RenderOptions render;
  auto* render_cmd = app.add_subcommand("render", "Render a trajectory to a TUM RGB-D folder with ground truth");
  render_cmd->add_option("config", render.config, "YAML config (scene, sensor, trajectory)")->required();
  render_cmd->add_option("--out", render.out_dir, "output folder (default results/<config name>)");
  render_cmd->add_option("--set", render.overrides, "override a config value: KEY=VALUE with a dotted KEY");
  render_cmd->add_flag("--quiet", render.quiet, "no per-view progress");

  auto* bench_cmd = app.add_subcommand("bench", "Benchmarks that print figures");
  bench_cmd->require_subcommand(1);
  BenchRenderOptions bench_render;
  bench_render.config = PRIMSCENE_DEFAULT_CONFIG;
  auto* bench_render_cmd = bench_cmd->add_subcommand("render", "ms per 640x480 labelled depth frame, with and without RGB");
  bench_render_cmd->add_option("--config", bench_render.config, "scene config")->capture_default_str();
  bench_render_cmd->add_option("--set", bench_render.overrides, "override a config value");
  bench_render_cmd->add_option("--frames", bench_render.frames, "timed frames per mode")->capture_default_str()->check(CLI::PositiveNumber);

  CLI11_PARSE(app, argc, argv);
  if (render_cmd->parsed()) return RunRender(render);
  if (bench_render_cmd->parsed()) return RunBenchRender(bench_render);
  return kExitSetup;
}
