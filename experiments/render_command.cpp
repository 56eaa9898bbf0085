// primscene render CONFIG [--out DIR]: renders a trajectory into a TUM RGB-D folder with labels,
// the surface table and the ground-truth scene cloud; prints per-view coverage of that cloud.
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <filesystem>

#include "commands.h"
#include "primscene/sim/ground_truth_cloud.h"
#include "primscene/sim/sim_error.h"
#include "primscene/sim/simulator.h"
#include "primscene/sim/tum_writer.h"

namespace primscene::cli {

int RunRender(const RenderOptions& options) {
  std::unique_ptr<sim::Simulator> simulator;
  YAML::Node resolved;
  try {
    ConfigReader reader = OpenConfig(options.config, options.overrides);
    sim::SimConfig config;
    Read(reader, &config);
    AllowPerceptionSections(reader);
    reader.Finish();
    resolved = reader.Resolved();
    simulator = std::make_unique<sim::Simulator>(config);
  } catch (const std::runtime_error& e) {  // ConfigError, sim::SimError, an unreadable input: a setup error
    std::fprintf(stderr, "primscene render: %s\n", e.what());
    return kExitSetup;
  }
  const std::string out_dir = options.out_dir.empty()
                                  ? "results/" + std::filesystem::path(options.config).stem().string()
                                  : options.out_dir;
  if (!OutputFolderUsable("primscene render", out_dir)) return kExitSetup;
  try {
    const auto& cfg = simulator->config();
    sim::TumWriter writer(out_dir, cfg.export_config.frame_pcds, cfg.noise.enabled && cfg.noise.pose_noise_enabled);
    sim::GroundTruthCloud gt = sim::MakeGroundTruthCloud(cfg);
    sim::SimFrame frame;
    const size_t n = simulator->num_views();
    const bool tty = isatty(fileno(stdout));
    std::printf("primscene render: %zu views of %s (GL: %s / %s) -> %s\n", n, cfg.scene.model_file.c_str(),
                simulator->renderer().gl().vendor().c_str(), simulator->renderer().gl().renderer().c_str(),
                out_dir.c_str());
    for (size_t i = 0; i < n; ++i) {
      simulator->Render(i, &frame);
      gt.Add(frame.ideal.depth_m, frame.ideal.labels, frame.frame.K, frame.T_world_camera_true);
      writer.Add(frame);
      // Progress: one updating line on a terminal, a line every 10 views in a log.
      if (!options.quiet && (tty || (i + 1) % 10 == 0 || i + 1 == n)) {
        std::printf("%s  view %3zu/%zu  valid depth %5.1f%%  gt voxels %zu%s", tty ? "\r" : "", i + 1, n,
                    100.0 * frame.frame.ValidDepthCount() / (frame.frame.depth_m.total()), gt.size(), tty ? "" : "\n");
        std::fflush(stdout);
      }
    }
    if (!options.quiet && tty) std::printf("\n");
    writer.Commit(simulator->scene(), gt, resolved);
    // Coverage of the final ground-truth cloud, per view.
    const auto& h = gt.history();
    std::printf("coverage of the final ground-truth cloud (%zu voxels of %.0f mm, %zu surfaces in the scene):\n",
                gt.size(), 1000 * gt.voxel_m(), simulator->scene().surfaces().size());
    int first90 = -1;
    for (size_t i = 0; i < h.size(); ++i) {
      const double f = h.back() ? double(h[i]) / h.back() : 0.0;
      if (first90 < 0 && f >= 0.9) first90 = static_cast<int>(i) + 1;
      std::printf("  view %3zu  %6.1f%%%s", i + 1, 100 * f, (i % 4 == 3 || i + 1 == h.size()) ? "\n" : "");
    }
    std::printf("summary: %zu views, 90%% coverage reached at view %d, output %s\n", h.size(), first90,
                out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene render: %s\n", e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace primscene::cli
