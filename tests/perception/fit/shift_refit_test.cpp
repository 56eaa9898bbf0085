#include "primscene/perception/fit/shift_refit.h"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace primscene::perception {
namespace {

// A drawer's top seen from the front, as a structured-light sensor sees it: a strip S, 8 px tall,
// whose depth rises from 2 m at its crease with the front T below it (fronto-parallel at 2 m) to
// about 2.05 m at its far edge (turned about 46 deg from facing the camera), in front of a wall B
// at 3 m. Every pixel p shows the depth of its source p + delta (delta = round(N(0, 0.9)) px in u
// and in v), with 6 mm axial noise (the sensor's at 2 m). The planes a segmenter would hand over:
// each region's pixels cut where the true outlines are (so the strip's pixels near the crease
// include some whose source is on the front, and lack some whose source is on it), without the
// pixels whose depth is far off their region's plane, each plane fitted by least squares in
// inverse depth over its pixels: the strip's slope comes out flattened.
struct Crease {
  Intrinsics K;
  static constexpr int kTop = 44, kCrease = 52;  // B above kTop, S in [kTop, kCrease), T below
  Eigen::Vector3d m_b, m_s, m_t;                 // 1 / z = m . (x, y, 1) on each plane
  ShiftRefitInput in;

  Crease() {
    K.fx_px = K.fy_px = 300;
    K.cx_px = 99.5;
    K.cy_px = 59.5;
    K.width_px = 200;
    K.height_px = 120;
    const double w_t = 0.5, slope = 0.0017;  // 1 / z: the front's, and the strip's fall per row upwards
    m_t = {0, 0, w_t};
    m_s = {0, -slope * K.fy_px, w_t + slope * (kCrease - K.cy_px)};
    m_b = {0, 0, 1.0 / 3};
    auto truth = [&](int u, int v) {
      const Eigen::Vector3d ray((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1);
      return v < kTop ? m_b.dot(ray) : v < kCrease ? m_s.dot(ray) : m_t.dot(ray);
    };
    std::mt19937_64 rng(5);
    std::normal_distribution<double> shift(0, 0.9), axial(0, 0.006);
    const int W = K.width_px, H = K.height_px;
    in.K = K;
    in.inverse_depth.resize(static_cast<size_t>(W) * H);
    in.owner.assign(in.inverse_depth.size(), -1);
    in.planes = {m_b, m_s, m_t};
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const int su = std::clamp(u + static_cast<int>(std::lround(shift(rng))), 0, W - 1);
        const int sv = std::clamp(v + static_cast<int>(std::lround(shift(rng))), 0, H - 1);
        const double w_true = truth(su, sv);
        const double z = 1 / w_true + axial(rng);
        const size_t i = static_cast<size_t>(v) * W + u;
        in.inverse_depth[i] = static_cast<float>(1 / z);
        const int region = v < kTop ? 0 : v < kCrease ? 1 : 2;
        const Eigen::Vector3d ray((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1);
        if (std::abs(in.planes[static_cast<size_t>(region)].dot(ray) - 1 / z) < 0.02) in.owner[i] = region;
      }
    // Least squares in inverse depth over each region's pixels.
    for (int k = 0; k < 3; ++k) {
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
          const size_t i = static_cast<size_t>(v) * W + u;
          if (in.owner[i] != k) continue;
          const Eigen::Vector3d ray((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1);
          A += ray * ray.transpose();
          b += ray * in.inverse_depth[i];
        }
      in.planes[static_cast<size_t>(k)] = A.ldlt().solve(b);
    }
  }
};

double OffDeg(const Eigen::Vector3d& m, const Eigen::Vector3d& truth) {
  return std::acos(std::min(1.0, std::abs(m.normalized().dot(truth.normalized())))) * 180 / M_PI;
}

ShiftRefitConfig Config() {
  ShiftRefitConfig c;
  c.enabled = true;
  c.lateral_sigma_px = 0.9;
  c.axial_a_m = 0.006;  // the scene's 6 mm, at every depth
  c.axial_b = 0;
  c.disparity_step_px = 0;  // no quantisation
  return c;
}

TEST(ShiftRefit, TakesTheFlatteningOutOfAStripBesideACrease) {
  const Crease scene;
  int refitted = 0;
  const std::vector<Eigen::Vector3d> planes = RefitPlanesForShifts(scene.in, Config(), &refitted);
  ASSERT_EQ(planes.size(), 3u);
  const double before = OffDeg(scene.in.planes[1], scene.m_s), after = OffDeg(planes[1], scene.m_s);
  std::printf("strip beside a crease, 8 px at 2.0-2.1 m: least squares %.2f deg off, refitted %.2f deg; wall %.3f -> "
              "%.3f deg; %d planes refitted\n",
              before, after, OffDeg(scene.in.planes[0], scene.m_b), OffDeg(planes[0], scene.m_b), refitted);
  EXPECT_GT(before, 0.8);
  EXPECT_LT(after, before / 3);
  EXPECT_LT(OffDeg(planes[0], scene.m_b), 0.3);  // the wall (44 px tall: narrow enough) refitted, still right
  EXPECT_EQ(planes[2], scene.in.planes[2]);       // the front (68 px tall) is wider than max_width_px 60
  EXPECT_EQ(refitted, 2);
  // Told of no shifts (sigma_L 0.05 px: every source the pixel itself), the same round stays flat:
  // the shifts' model, not the smoothed outline or the weighting by depth, takes the bias out.
  ShiftRefitConfig blind = Config();
  blind.lateral_sigma_px = 0.05;
  const double blind_deg = OffDeg(RefitPlanesForShifts(scene.in, blind)[1], scene.m_s);
  std::printf("... told of no shifts: %.2f deg\n", blind_deg);
  EXPECT_GT(blind_deg, 0.7);
}

TEST(ShiftRefit, LeavesThePlanesWhenOffWideOrTurnedTooFar) {
  const Crease scene;
  ShiftRefitConfig off = Config();
  off.enabled = false;
  int refitted = -1;
  EXPECT_EQ(RefitPlanesForShifts(scene.in, off, &refitted), scene.in.planes);
  EXPECT_EQ(refitted, 0);
  ShiftRefitConfig wide = Config();
  wide.max_width_px = 5;  // every plane is wider
  EXPECT_EQ(RefitPlanesForShifts(scene.in, wide, &refitted), scene.in.planes);
  EXPECT_EQ(refitted, 0);
  // The strip's refit turns it by about a degree, the wall's by far less: at 0.5 deg the first is
  // dropped, the second kept.
  ShiftRefitConfig still = Config();
  still.max_change_deg = 0.5;
  const std::vector<Eigen::Vector3d> kept = RefitPlanesForShifts(scene.in, still, &refitted);
  EXPECT_EQ(kept[1], scene.in.planes[1]);
  EXPECT_NE(kept[0], scene.in.planes[0]);
  EXPECT_EQ(refitted, 1);
  // Images of the wrong size, no planes: the input's planes.
  ShiftRefitInput bad = scene.in;
  bad.owner.pop_back();
  EXPECT_EQ(RefitPlanesForShifts(bad, Config(), &refitted), scene.in.planes);
  ShiftRefitInput none = scene.in;
  none.planes.clear();
  EXPECT_TRUE(RefitPlanesForShifts(none, Config(), &refitted).empty());
  // A config outside the registry's ranges, given directly: the input's planes, nothing read
  // beyond the window's tables.
  for (int reach : {0, 6, 9}) {
    ShiftRefitConfig far = Config();
    far.reach_px = reach;
    EXPECT_EQ(RefitPlanesForShifts(scene.in, far, &refitted), scene.in.planes) << "reach_px " << reach;
    EXPECT_EQ(refitted, 0);
  }
  ShiftRefitConfig no_shift = Config();
  no_shift.lateral_sigma_px = 0;
  EXPECT_EQ(RefitPlanesForShifts(scene.in, no_shift, &refitted), scene.in.planes);
  no_shift.lateral_sigma_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(RefitPlanesForShifts(scene.in, no_shift, &refitted), scene.in.planes);
}

}  // namespace
}  // namespace primscene::perception
