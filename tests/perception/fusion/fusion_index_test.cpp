// Spatial index (AabbGrid, PrimitiveMemory::InView) against linear scans; Primitive JSON.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "fusion_test_util.h"
#include "primscene/perception/fusion/aabb_grid.h"
#include "primscene/perception/fusion/bench_fusion.h"
#include "primscene/perception/fusion/primitive_json.h"
#include "primscene/perception/fusion/primitive_memory.h"

namespace primscene::perception {
namespace {

TEST(AabbGrid, QueryMatchesLinearScan) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-20, 20), ext(0.0, 1.5);
  for (double cell : {0.25, 1.0, 4.0}) {
    AabbGrid grid(cell);
    std::vector<Eigen::AlignedBox3d> boxes;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d c(pos(rng), pos(rng), pos(rng)), h(ext(rng), ext(rng), ext(rng));
      boxes.emplace_back(c - h, c + h);
      if (i % 500 == 0) boxes.back() = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-30), Eigen::Vector3d::Constant(30));
      grid.Insert(i, boxes.back());
    }
    for (int i = 0; i < 2000; i += 7) grid.Erase(i);
    for (int q = 0; q < 200; ++q) {
      const Eigen::Vector3d c(pos(rng), pos(rng), pos(rng)), h = Eigen::Vector3d::Constant(q % 10 == 0 ? 40.0 : 2.0);
      const Eigen::AlignedBox3d qb(c - h, c + h);
      std::vector<int> expect;
      for (int i = 0; i < 2000; ++i)
        if (i % 7 != 0 && boxes[i].intersects(qb)) expect.push_back(i);
      ASSERT_EQ(grid.Query(qb), expect) << "cell " << cell << " query " << q;
    }
  }
}

TEST(PrimitiveMemory, InViewMatchesCullingAllAndIdsAreStable) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(-10, 10);
  PrimitiveMemory mem(1.0);
  std::vector<Primitive> all;
  for (int i = 0; i < 500; ++i) {
    const Primitive p = testing::PlanePatch({pos(rng), pos(rng), pos(rng)}, Eigen::Vector3d::UnitX(),
                                            Eigen::Vector3d::UnitY(), 0.3, 0.2, 0.1, 0, i);
    EXPECT_EQ(mem.Add(p), i);
    all.push_back(mem.primitives().at(i));
  }
  CameraView v;
  v.intrinsics = Intrinsics::FromFovy(1.0, 640, 480);
  v.far_m = 8;
  for (int k = 0; k < 20; ++k) {
    v.T_world_camera = Eigen::Isometry3d(Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d(0.2, 1, 0.1).normalized()));
    EXPECT_EQ(mem.InView(Frustum(v), 0.05), CullToFrustum(all, v, 0.05));
  }
  EXPECT_TRUE(mem.Remove(3));
  EXPECT_FALSE(mem.Remove(3));
  EXPECT_EQ(mem.Add(all[3]), 500);  // ids are never reused
}

TEST(PrimitiveJson, RoundTripIsExact) {
  Primitive p = testing::PlanePatch({1, 2, 3}, Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 0.6, 0.8), 0.31, 0.17, 0.03, 0.003, 9, 1.25);
  p.id = 42;
  p.inlier_ratio = 0.8125;
  p.segment_id = 3;
  p.observation_count = 7;
  const std::string path = (std::filesystem::temp_directory_path() / "primscene_prims.json").string();
  std::string err;
  ASSERT_TRUE(SavePrimitives(path, {p}, true, &err)) << err;
  std::vector<Primitive> back;
  ASSERT_TRUE(LoadPrimitives(path, &back, &err)) << err;
  ASSERT_EQ(back.size(), 1u);
  const Primitive& q = back[0];
  EXPECT_EQ(q.id, 42);
  EXPECT_EQ(q.type, PrimitiveType::kPlane);
  EXPECT_TRUE((q.coefficients.array() == p.coefficients.array()).all());
  EXPECT_TRUE((q.obb.rotation.array() == p.obb.rotation.array()).all());
  EXPECT_TRUE((q.obb.centre.array() == p.obb.centre.array()).all());
  EXPECT_TRUE((q.obb.half_extents_m.array() == p.obb.half_extents_m.array()).all());
  EXPECT_TRUE((q.inliers_world.array() == p.inliers_world.array()).all());
  EXPECT_EQ(q.geometric_centroid, p.geometric_centroid);
  EXPECT_EQ(q.rms_error_m, p.rms_error_m);
  EXPECT_EQ(q.observation_count, 7);
  EXPECT_EQ(q.first_seen_s, 1.25);
  // Without inliers: the count survives, the points do not.
  Primitive r;
  int count = -1;
  ASSERT_TRUE(PrimitiveFromJson(PrimitiveToJson(p, false), &r, &err, &count)) << err;
  EXPECT_EQ(count, p.inliers_world.cols());
  EXPECT_EQ(r.inliers_world.cols(), 0);
  // Malformed input names the field.
  nlohmann::json j = PrimitiveToJson(p, false);
  j["coefficients"] = {1, 2};
  EXPECT_FALSE(PrimitiveFromJson(j, &r, &err));
  EXPECT_NE(err.find("coefficients"), std::string::npos) << err;
  j = PrimitiveToJson(p, false);
  j["type"] = "torus";
  EXPECT_FALSE(PrimitiveFromJson(j, &r, &err));
  EXPECT_FALSE(LoadPrimitives("/nonexistent/p.json", &back, &err));
  std::filesystem::remove(path);
}

TEST(BenchFusion, SmallRunPrintsFigures) {
  const BenchFusionResult r = BenchFusionDetailed(1000, 10, 5);
  std::printf("bench 1e3 x 5 frames: %.3f ms/frame, in view %.1f, added %.1f, modified %.1f\n", r.ms_per_frame, r.in_view,
              r.added, r.modified);
  EXPECT_GT(r.in_view, 0);
  EXPECT_GE(r.stored_after, 1000);
}

}  // namespace
}  // namespace primscene::perception
