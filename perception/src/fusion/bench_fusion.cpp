#include "primscene/perception/fusion/bench_fusion.h"

#include <chrono>
#include <cmath>
#include <random>

#include "primscene/perception/fusion/fusion.h"

namespace primscene::perception {
namespace {

// A square patch of side 0.6 m centred at c with unit normal n, 8 x 8 points with 2 mm noise.
Primitive Patch(const Eigen::Vector3d& c, const Eigen::Vector3d& n, std::mt19937& rng, double stamp) {
  std::normal_distribution<double> noise(0.0, 0.002);
  const Eigen::Vector3d t = std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = n.cross(t).normalized(), v = n.cross(u);
  Primitive p;
  p.type = PrimitiveType::kPlane;
  p.coefficients.resize(4);
  p.coefficients << n, -n.dot(c);
  p.inliers_world.resize(3, 64);
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j)
      p.inliers_world.col(8 * i + j) =
          (c + (-0.3 + 0.6 * i / 7.0) * u + (-0.3 + 0.6 * j / 7.0) * v + noise(rng) * n).cast<float>();
  p.stamp_s = p.first_seen_s = p.last_seen_s = stamp;
  FinalizeGeometry(&p);
  return p;
}

Eigen::Vector3d RandomNormal(std::mt19937& rng) {
  const Eigen::Vector3d choices[5] = {{0, 0, 1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  return choices[std::uniform_int_distribution<int>(0, 4)(rng)];
}

}  // namespace

BenchFusionResult BenchFusionDetailed(int stored, int per_frame, int frames, unsigned seed) {
  BenchFusionResult out;
  std::mt19937 rng(seed);
  const double density = 0.5;  // patches per m^2
  const double side = std::sqrt(std::max(stored, 1) / density);
  std::uniform_real_distribution<double> xy(0.0, side), z(0.2, 2.0);
  FusionConfig cfg;
  PrimitiveMemory memory(cfg.grid_cell_m);
  for (int i = 0; i < stored; ++i) memory.Add(Patch({xy(rng), xy(rng), z(rng)}, RandomNormal(rng), rng, 0.0));

  CameraView view;
  view.intrinsics = Intrinsics::FromFovy(45.0 * M_PI / 180.0, 640, 480);
  view.near_m = 0.3;
  view.far_m = 4.0;
  double total_ms = 0;
  for (int f = 0; f < frames; ++f) {
    // Walk along x through the middle of the world, looking along +x, turning slowly.
    const double yaw = 0.3 * std::sin(0.2 * f);
    const Eigen::Vector3d fwd(std::cos(yaw), std::sin(yaw), 0.0);
    Eigen::Matrix3d R;
    R.col(2) = fwd;                                            // optical axis
    R.col(0) = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();  // image x: right
    R.col(1) = R.col(2).cross(R.col(0));                        // image y: down
    view.T_world_camera = Eigen::Isometry3d::Identity();
    view.T_world_camera.linear() = R;
    view.T_world_camera.translation() = Eigen::Vector3d(std::fmod(0.5 * side + 0.25 * f, side), 0.5 * side, 1.2);
    const Frustum frustum(view);
    const std::vector<int> seen = memory.InView(frustum, 0.0);
    std::vector<Primitive> news;
    std::uniform_real_distribution<double> depth(1.0, 3.5), lateral(-0.4, 0.4);
    for (int k = 0; k < per_frame; ++k) {
      if (k % 2 == 0 && !seen.empty()) {
        const Primitive& s = *memory.Find(seen[std::uniform_int_distribution<size_t>(0, seen.size() - 1)(rng)]);
        news.push_back(Patch(s.obb.centre + Eigen::Vector3d(lateral(rng), lateral(rng), 0) * 0.1, s.PlaneNormal(), rng, f));
      } else {
        const Eigen::Vector3d c = view.T_world_camera * Eigen::Vector3d(lateral(rng) * 2, lateral(rng), depth(rng));
        news.push_back(Patch(c, RandomNormal(rng), rng, f));
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    const FusionResult r = Fuse(&memory, news, view, cfg);
    const auto t1 = std::chrono::steady_clock::now();
    total_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    out.in_view += r.stats.in_view;
    out.added += r.stats.added;
    out.removed += r.stats.removed;
    out.modified += r.stats.modified;
  }
  const double nf = std::max(frames, 1);
  out.ms_per_frame = total_ms / nf;
  out.in_view /= nf;
  out.added /= nf;
  out.removed /= nf;
  out.modified /= nf;
  out.stored_after = static_cast<int>(memory.size());
  return out;
}

double BenchFusion(int stored, int per_frame, int frames) {
  return BenchFusionDetailed(stored, per_frame, frames).ms_per_frame;
}

}  // namespace primscene::perception
