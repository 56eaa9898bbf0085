// primscene: simulation-driven testbed for primitive-based semantic scene perception.
#include <malloc.h>

#include <limits>

#include <CLI/CLI.hpp>
#include <pcl/console/print.h>

#include "commands.h"

#ifndef PRIMSCENE_DEFAULT_CONFIG
#define PRIMSCENE_DEFAULT_CONFIG "experiments/configs/kitchen58.yaml"
#endif

int main(int argc, char** argv) {
  using namespace primscene::cli;
  // Counts of frames: CLI::PositiveNumber's message gave its range as 0 to 1.8e308.
  const CLI::Range kPositive(1, std::numeric_limits<int>::max());
  // Keep freed memory in the heap for the next frame instead of glibc's default: buffers above a
  // (dynamically raised) threshold come from fresh mmap pages, and first-touch page faults are
  // very expensive on virtual machines (the same frame's normals took 34 ms instead of 5.5 ms
  // until the threshold adapted, about 25 frames in). Memory is then reused, not given back, so
  // the peak RSS the run reports is unchanged.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"primscene: MuJoCo RGB-D simulation and primitive-based scene perception"};
  app.require_subcommand(1);

  RenderOptions render;
  auto* render_cmd = app.add_subcommand("render", "Render a trajectory to a TUM RGB-D folder with ground truth");
  render_cmd->add_option("config", render.config, "YAML config (scene, sensor, trajectory)")->required();
  render_cmd->add_option("--out", render.out_dir, "output folder (default results/<config name>)");
  render_cmd->add_option("--set", render.overrides, "override a config value: KEY=VALUE with a dotted KEY");
  render_cmd->add_flag("--quiet", render.quiet, "no per-view progress");

  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "Run an experiment: render -> perceive -> fuse -> score, with figures");
  run_cmd->add_option("config", run.config, "experiment YAML (e.g. experiments/configs/kitchen58.yaml)")->required();
  run_cmd->add_option("--out", run.out_dir, "output folder (default results/<config name>)");
  run_cmd->add_option("--set", run.overrides, "override a config value: KEY=VALUE with a dotted KEY");

  auto* bench_cmd = app.add_subcommand("bench", "Benchmarks that print figures");
  bench_cmd->require_subcommand(1);
  BenchRenderOptions bench_render;
  bench_render.config = PRIMSCENE_DEFAULT_CONFIG;
  auto* bench_render_cmd = bench_cmd->add_subcommand("render", "ms per 640x480 labelled depth frame, with and without RGB");
  bench_render_cmd->add_option("--config", bench_render.config, "scene config")->capture_default_str();
  bench_render_cmd->add_option("--set", bench_render.overrides, "override a config value");
  bench_render_cmd->add_option("--frames", bench_render.frames, "timed frames per mode")->capture_default_str()->check(kPositive);

  ExtractOptions extract;
  auto* extract_cmd = app.add_subcommand("extract", "Primitive extraction on a PCD/PLY file, a TUM folder or a render config");
  extract_cmd->add_option("input", extract.input, "input")->required();
  extract_cmd->add_option("--config", extract.config, "perception settings (YAML) for file and TUM inputs");
  extract_cmd->add_option("--out", extract.out_dir, "output folder (default results/extract_<input name>)");
  extract_cmd->add_option("--set", extract.overrides, "override a config value: KEY=VALUE");

  FuseOptions fuse;
  auto* fuse_cmd = app.add_subcommand("fuse", "Perceive and fuse a recorded TUM RGB-D sequence (no simulator)");
  fuse_cmd->add_option("input", fuse.input, "TUM RGB-D folder")->required();
  fuse_cmd->add_option("--config", fuse.config, "settings (YAML): perception, fusion, graph, eval, frustum, tum");
  fuse_cmd->add_option("--out", fuse.out_dir, "output folder (default results/fuse_<folder name>)");
  fuse_cmd->add_option("--set", fuse.overrides, "override a config value: KEY=VALUE");

  auto* stages_cmd = app.add_subcommand("stages", "List every stage with its parameters, units and defaults");

  BenchPerceptionOptions bench_perception;
  bench_perception.config = PRIMSCENE_DEFAULT_CONFIG;
  auto* bench_perception_cmd = bench_cmd->add_subcommand("perception", "Every segmentation backend on the kitchen frames");
  bench_perception_cmd->add_option("--config", bench_perception.config, "experiment config")->capture_default_str();
  bench_perception_cmd->add_option("--set", bench_perception.overrides, "override a config value");
  bench_perception_cmd->add_option("--frames", bench_perception.frames, "views used")->capture_default_str()->check(kPositive);
  bench_perception_cmd->add_option("--backend", bench_perception.backends, "only these segmentation stages (repeatable)");
  bench_perception_cmd->add_flag("--details", bench_perception.details, "list every unmatched surface");
  bench_perception_cmd
      ->add_option("--repeat", bench_perception.repeat,
                   "runs per frame; stage times are each frame's minimum over them (steadier on a noisy machine)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  bench_perception_cmd->add_option("--out", bench_perception.out_dir,
                                   "also write bench_perception.json (the figures) and config.yaml (resolved) here");
  BenchSupervoxelsOptions bench_supervoxels;
  bench_supervoxels.config = PRIMSCENE_DEFAULT_CONFIG;
  auto* bench_supervoxels_cmd =
      bench_cmd->add_subcommand("supervoxels", "segment.lccp's supervoxels: own and PCL's, ms per frame, identical?");
  bench_supervoxels_cmd->add_option("--config", bench_supervoxels.config, "experiment config")->capture_default_str();
  bench_supervoxels_cmd->add_option("--set", bench_supervoxels.overrides, "override a config value");
  bench_supervoxels_cmd->add_option("--frames", bench_supervoxels.frames, "views used")->capture_default_str()->check(kPositive);
  int fusion_frames = 60;
  auto* bench_fusion_cmd = bench_cmd->add_subcommand("fusion", "Fusion time per frame with 10^3, 10^4, 10^5 stored primitives");
  bench_fusion_cmd->add_option("--frames", fusion_frames, "timed frames")->capture_default_str()->check(kPositive);

  // A command line that cannot be parsed is a setup error like any other (exit 2), not CLI11's own
  // codes (105, 106, ...); --help still exits 0.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitSetup;
  }
  // PCL reports degenerate RANSAC samples ("collinear") as errors; they are normal outcomes here and
  // would flood the log, and every real failure reaches us as a status or an exception.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  if (extract_cmd->parsed()) return RunExtract(extract);
  if (fuse_cmd->parsed()) return RunFuse(fuse);
  if (stages_cmd->parsed()) return RunStages();
  if (bench_perception_cmd->parsed()) return RunBenchPerception(bench_perception);
  if (bench_fusion_cmd->parsed()) return RunBenchFusion(fusion_frames);
  if (bench_supervoxels_cmd->parsed()) return RunBenchSupervoxels(bench_supervoxels);
  if (render_cmd->parsed()) return RunRender(render);
  if (run_cmd->parsed()) return RunExperiment(run);
  if (bench_render_cmd->parsed()) return RunBenchRender(bench_render);
  return kExitSetup;
}
