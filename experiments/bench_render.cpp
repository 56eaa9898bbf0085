// primscene bench render: ms per labelled depth frame (one pass: depth + surface labels), with
// normals (what the sensor model needs), and with the RGB pass added, on the configured scene.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <vector>

#include "commands.h"
#include "primscene/sim/sim_error.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {

int RunBenchRender(const BenchRenderOptions& options) {
  std::unique_ptr<sim::Simulator> simulator;
  try {
    ConfigReader reader = OpenConfig(options.config, options.overrides);
    sim::SimConfig config;
    Read(reader, &config);
    AllowPerceptionSections(reader);
    reader.Finish();
    simulator = std::make_unique<sim::Simulator>(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene bench render: %s\n", e.what());
    return kExitSetup;
  }
  auto& sim = *simulator;
  const auto K = sim.scene().intrinsics();
  const size_t n_views = sim.num_views();
  using Clock = std::chrono::steady_clock;
  struct Mode {
    const char* name;
    bool normals, rgb;
  };
  const Mode modes[] = {{"depth + labels (one pass)", false, false},
                        {"depth + labels + normals", true, false},
                        {"depth + labels + normals + RGB", true, true}};
  std::printf("primscene bench render: %s, %dx%d, %d frames per mode (+%d warm-up), views cycled over %zu\n",
              sim.config().scene.model_file.c_str(), K.width_px, K.height_px, options.frames, options.warmup, n_views);
  std::printf("GL vendor:   %s\nGL renderer: %s\nEGL platform: %s\n", sim.renderer().gl().vendor().c_str(),
              sim.renderer().gl().renderer().c_str(), sim.renderer().gl().platform().c_str());
  std::printf("%-34s %10s %10s %10s %12s\n", "mode", "mean ms", "median ms", "min ms", "frames/s");
  sim::LabelledDepth ld;
  cv::Mat bgr;
  double label_pass_median = 0;
  sim::RenderTimings split;  // summed over the label-pass mode
  for (const Mode& mode : modes) {
    std::vector<double> ms;
    for (int i = 0; i < options.warmup + options.frames; ++i) {
      Apply(sim.views()[i % n_views], &sim.scene());
      const auto t0 = Clock::now();
      sim.renderer().RenderLabelledDepth(&ld, mode.normals);
      if (mode.rgb) sim.renderer().RenderRgb(&bgr);
      const auto t1 = Clock::now();
      if (i >= options.warmup) {
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        if (&mode == &modes[0]) {
          split.render_ms += sim.renderer().last_timings().render_ms / options.frames;
          split.readback_ms += sim.renderer().last_timings().readback_ms / options.frames;
          split.decode_ms += sim.renderer().last_timings().decode_ms / options.frames;
        }
      }
    }
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
    const double median = sorted[sorted.size() / 2];
    if (&mode == &modes[0]) label_pass_median = median;
    std::printf("%-34s %10.2f %10.2f %10.2f %12.1f\n", mode.name, mean, median, sorted.front(), 1000.0 / mean);
  }
  std::printf("label pass split (mean ms): GL draw %.2f, readback %.2f, decode ids->surfaces %.2f\n",
              split.render_ms, split.readback_ms, split.decode_ms);
  std::printf("target: <= 15 ms per labelled depth frame on the 2-core CPU (llvmpipe): median %.2f ms = %.2fx the target\n",
              label_pass_median, label_pass_median / 15.0);
  return kExitOk;
}

}  // namespace primscene::cli
