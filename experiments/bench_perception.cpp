// primscene bench perception: every segmentation backend on the kitchen frames (noise on), side by
// side: ms per frame for preprocess, segment, fit and total, the matched-surface rate against the
// simulator's labels, and each backend's speed relative to segment.lccp.
// primscene bench fusion: Algorithm 1's cost per frame with 10^3, 10^4 and 10^5 stored primitives.
#include <cstdio>
#include <map>

#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/eval/surface_match.h"
#include "primscene/perception/fusion/bench_fusion.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {

int RunBenchPerception(const BenchPerceptionOptions& options) {
  sim::SimConfig sim_config;
  PerceptionSettings base;
  try {
    ConfigReader reader = OpenConfig(options.config, options.overrides);
    Read(reader, &sim_config);
    Read(reader, sim_config.seed, &base);
    reader.Raw("experiment");  // the experiment runner's own section is not used here
    reader.Finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene bench perception: %s\n", e.what());
    return kExitSetup;
  }
  const char* backends[] = {"segment.organized", "segment.lccp", "segment.region_growing", "segment.euclidean",
                            "segment.supports"};
  struct Row {
    double pre = 0, seg = 0, fit = 0;
    int judged = 0, matched = 0, frames = 0;
  };
  std::map<std::string, Row> rows;
  try {
    for (const char* backend : backends) {
      sim::Simulator sim(sim_config);  // same seed: the same noisy frames for every backend
      perception::ExtractionConfig cfg = base.extraction;
      cfg.segmenter = backend;
      std::map<uint32_t, perception::SurfaceTruth> truth;
      for (const auto& s : sim.scene().surfaces())
        truth[s.label] = {s.type, s.normal, s.radius_m, s.half_angle_rad};
      Row& row = rows[backend];
      sim::SimFrame f;
      const size_t n = std::min<size_t>(options.frames, sim.num_views());
      for (size_t i = 0; i < n; ++i) {
        sim.Render(i, &f);
        const auto cloud = perception::MakeOrganizedCloud(f.frame);
        const auto r = perception::Extract(*cloud, f.frame.T_world_camera, f.ArmBoxes(), cfg, f.frame.stamp_s);
        std::vector<uint32_t> labels(f.labels.total());
        for (int v = 0; v < f.labels.rows; ++v)
          for (int u = 0; u < f.labels.cols; ++u) labels[static_cast<size_t>(v) * f.labels.cols + u] = f.labels.at<uint16_t>(v, u);
        const auto m = perception::MatchSurfaces(labels, r.point_primitive, r.primitives, truth);
        row.pre += r.preprocess_ms;
        row.seg += r.segment_ms;
        row.fit += r.fit_ms;
        row.judged += m.judged;
        row.matched += m.matched;
        ++row.frames;
      }
      std::fprintf(stderr, "  %s done\n", backend);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene bench perception: %s\n", e.what());
    return kExitFailure;
  }
  const Row& lccp = rows["segment.lccp"];
  const double lccp_total = (lccp.pre + lccp.seg + lccp.fit) / std::max(1, lccp.frames);
  std::printf("primscene bench perception: %d frames of %s (noise on), ms per frame (mean)\n", rows.begin()->second.frames,
              options.config.c_str());
  std::printf("%-24s %11s %9s %8s %9s %15s %14s\n", "backend", "preprocess", "segment", "fit", "total",
              "matched/judged", "speed vs lccp");
  for (const char* backend : backends) {
    const Row& r = rows[backend];
    const double k = 1.0 / std::max(1, r.frames);
    const double total = (r.pre + r.seg + r.fit) * k;
    char rate[48];
    std::snprintf(rate, sizeof rate, "%.1f%% (%d/%d)", r.judged ? 100.0 * r.matched / r.judged : 0.0, r.matched, r.judged);
    std::printf("%-24s %11.1f %9.1f %8.1f %9.1f %15s %13.2fx\n", backend, r.pre * k, r.seg * k, r.fit * k, total, rate,
                total > 0 ? lccp_total / total : 0.0);
  }
  std::printf("targets: segment.organized <= 15 ms total, segment.lccp <= 200 ms, fast path's matched rate within 5 "
              "points of lccp's\n");
  return kExitOk;
}

int RunBenchFusion(int frames) {
  std::printf("primscene bench fusion: Fuse() per frame, 20 new primitives per frame, %d frames\n", frames);
  std::printf("%10s %12s %14s %10s\n", "stored", "ms/frame", "in view/frame", "vs 10^3");
  double base = 0;
  for (int stored : {1000, 10000, 100000}) {
    const auto r = perception::BenchFusionDetailed(stored, 20, frames);
    if (stored == 1000) base = r.ms_per_frame;
    std::printf("%10d %12.3f %14.1f %9.2fx\n", stored, r.ms_per_frame, r.in_view, base > 0 ? r.ms_per_frame / base : 0);
  }
  std::printf("aim: at most 2x growth from 10^3 to 10^5 stored primitives\n");
  return kExitOk;
}

}  // namespace primscene::cli
