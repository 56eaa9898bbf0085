// primscene bench supervoxels: segment.lccp's supervoxels on the kitchen frames, both
// implementations side by side (the own flat-array one and PCL's SupervoxelClustering), on the
// same preprocessed clouds with the config's segment.lccp values: ms per frame of each, their
// ratio, supervoxels per frame, and on how many frames the two results are the same to the bit.
// A frame where they differ is a failure (exit code 1), named with its first difference.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include <opencv2/core/utility.hpp>

#include "bench_config.h"
#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/segment/supervoxels.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {

int RunBenchSupervoxels(const BenchSupervoxelsOptions& options) {
  cv::setNumThreads(1);  // one core, as for bench perception
  sim::SimConfig sim_config;
  PerceptionSettings base;
  if (!ReadBenchConfig("primscene bench supervoxels", options.config, options.overrides, &sim_config, &base)) return kExitSetup;
  const perception::LccpConfig& lccp = base.extraction.lccp;
  const perception::SupervoxelParams params = perception::SupervoxelParamsOf(lccp);
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  double own_ms = 0, pcl_ms = 0;
  size_t supervoxels = 0, points = 0;
  int frames = 0, identical = 0;
  try {
    sim::Simulator sim(sim_config);
    sim::SimFrame f;
    const size_t n = std::min<size_t>(options.frames, sim.num_views());
    for (size_t i = 0; i < n; ++i) {
      sim.Render(i, &f);
      const auto cloud = perception::MakeOrganizedCloud(f.frame, nullptr);
      const perception::PreprocessedCloud pre =
          perception::Preprocess(*cloud, f.frame.T_world_camera, f.ArmBoxes(), base.extraction.preprocess);
      const perception::SupervoxelInput in = perception::SupervoxelInputOf(pre, lccp.use_input_normals);
      // Alternating which runs first, so that neither always finds the caches warm.
      perception::Supervoxels own, pcl;
      auto run_own = [&] {
        const auto t0 = Clock::now();
        own = perception::ExtractSupervoxels(*in.cloud, in.normals.get(), params);
        own_ms += ms_since(t0);
      };
      auto run_pcl = [&] {
        const auto t0 = Clock::now();
        pcl = perception::ExtractSupervoxelsPcl(in.cloud, in.normals, params);
        pcl_ms += ms_since(t0);
      };
      if (i % 2 == 0) {
        run_own();
        run_pcl();
      } else {
        run_pcl();
        run_own();
      }
      ++frames;
      supervoxels += pcl.clusters.size();
      points += in.cloud->size();
      const std::string difference = perception::SupervoxelDifference(own, pcl);
      if (difference.empty()) ++identical;
      else std::fprintf(stderr, "  view %zu: own and PCL's supervoxels differ: %s\n", i, difference.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene bench supervoxels: %s\n", e.what());
    return kExitFailure;
  }
  if (frames == 0) return kExitFailure;
  std::printf("primscene bench supervoxels: %d frames of %s, voxel %.4g m, seed %.4g m, %s normals%s, %.0f points "
              "and %.0f supervoxels per frame\n",
              frames, options.config.c_str(), lccp.voxel_resolution_m, lccp.seed_resolution_m,
              lccp.use_input_normals ? "input" : "PCL's voxel", params.refine ? ", refined" : "",
              static_cast<double>(points) / frames,
              static_cast<double>(supervoxels) / frames);
  std::printf("%-28s %12s %14s\n", "implementation", "ms per frame", "speed vs pcl");
  std::printf("%-28s %12.1f %13.2fx\n", "own (flat arrays)", own_ms / frames, pcl_ms / own_ms);
  std::printf("%-28s %12.1f %13.2fx\n", "pcl (SupervoxelClustering)", pcl_ms / frames, 1.0);
  std::printf("identical results: %d / %d frames\n", identical, frames);
  return identical == frames ? kExitOk : kExitFailure;
}

}  // namespace primscene::cli
