#include <gtest/gtest.h>

#include <set>

#include "primscene/perception/fit/extraction.h"
#include "primscene/perception/segment/registry.h"

namespace primscene::perception {
namespace {

TEST(Registry, ListsEveryStageWithDocumentedParams) {
  std::set<std::string> keys;
  for (const auto& s : AllStages()) {
    keys.insert(s.key);
    EXPECT_FALSE(s.doc.empty()) << s.key;
    for (const auto& p : s.params) {
      EXPECT_FALSE(p.doc.empty()) << s.key << "." << p.name;
      EXPECT_FALSE(p.default_value.empty()) << s.key << "." << p.name;
    }
  }
  for (const char* k : {"perception", "preprocess.subsample", "preprocess.crop_sphere", "preprocess.arm_boxes",
                        "preprocess.voxel_grid", "preprocess.normals", "segment.organized", "segment.lccp",
                        "segment.region_growing", "segment.euclidean", "segment.supports", "segment.labels",
                        "fit.ransac"})
    EXPECT_TRUE(keys.count(k)) << k;
  const std::string table = FormatStages();
  EXPECT_NE(table.find("seed_resolution_m (double, m) = 0.05"), std::string::npos) << table;
  std::printf("%s", table.c_str());
}

TEST(Registry, ReadsValuesAndFillsDefaults) {
  YAML::Node root = YAML::Load(
      "perception: {seed: 7, segmenter: segment.lccp, segment: {lccp: {seed_resolution_m: 0.04}},"
      " preprocess: {crop_sphere: {enabled: true}}}");
  ConfigReader reader(root, "test.yaml");
  ExtractionConfig c;
  Read(reader, &c);
  reader.Finish();
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.segmenter, "segment.lccp");
  EXPECT_DOUBLE_EQ(c.lccp.seed_resolution_m, 0.04);
  EXPECT_DOUBLE_EQ(c.lccp.voxel_resolution_m, LccpConfig{}.voxel_resolution_m);
  EXPECT_TRUE(c.preprocess.crop_sphere.enabled);
  EXPECT_DOUBLE_EQ(reader.Resolved()["perception"]["fit"]["ransac"]["distance_threshold_m"].as<double>(),
                   FitConfig{}.distance_threshold_m);
}

TEST(Registry, UnknownKeyAndOutOfRangeAreErrors) {
  {
    ConfigReader reader(YAML::Load("perception: {segment: {lccp: {seed_resolutoin: 0.04}}}"), "k.yaml");
    ExtractionConfig c;
    Read(reader, &c);
    try {
      reader.Finish();
      FAIL() << "no error";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("perception.segment.lccp.seed_resolutoin"), std::string::npos) << e.what();
    }
  }
  {
    ConfigReader reader(YAML::Load("perception: {fit: {ransac: {min_inliers: 1}}}"), "r.yaml");
    ExtractionConfig c;
    EXPECT_THROW(Read(reader, &c), ConfigError);
  }
  {
    ConfigReader reader(YAML::Load("perception: {segment: {lccp: {seed_resolution_m: 0.005}}}"), "x.yaml");
    ExtractionConfig c;
    EXPECT_THROW(Read(reader, &c), ConfigError);  // seed below voxel resolution
  }
  {
    ConfigReader reader(YAML::Load("perception: {segmenter: segment.nope}"), "s.yaml");
    ExtractionConfig c;
    EXPECT_THROW(Read(reader, &c), ConfigError);
  }
  // Each bad value's message names the file and the key.
  const std::pair<const char*, const char*> bad_values[] = {
      {"perception: {fit: {ransac: {scoring: ransac}}}", "perception.fit.ransac.scoring"},
      {"perception: {fit: {ransac: {finish_share: 1.5}}}", "perception.fit.ransac.finish_share"},
      {"perception: {fit: {ransac: {complexity_margin: -0.1}}}", "perception.fit.ransac.complexity_margin"},
      {"perception: {fit: {ransac: {finish_complexity_margin: -0.1}}}", "perception.fit.ransac.finish_complexity_margin"},
      {"perception: {fit: {gravity_prior: {up: z}}}", "perception.fit.gravity_prior.up"},
      {"perception: {fit: {gravity_prior: {max_angle_deg: 0}}}", "perception.fit.gravity_prior.max_angle_deg"},
      {"perception: {fit: {gravity_prior: {max_angle_deg: 50}}}", "perception.fit.gravity_prior.max_angle_deg"},
      {"perception: {fit: {gravity_prior: {sigmas: -1}}}", "perception.fit.gravity_prior.sigmas"},
      {"perception: {fit: {gravity_prior: {manhattan: sometimes}}}", "perception.fit.gravity_prior.manhattan"},
      {"perception: {fit: {gravity_prior: {manhattan_anchor_sigma_deg: 0}}}",
       "perception.fit.gravity_prior.manhattan_anchor_sigma_deg"},
      {"perception: {fit: {gravity_prior: {manhattan_anchor_sigma_deg: 11}}}",
       "perception.fit.gravity_prior.manhattan_anchor_sigma_deg"},
      {"perception: {segment: {lccp: {clustering_normals: coarse}}}", "perception.segment.lccp.clustering_normals"},
      {"perception: {fit: {residual: {rounds: 0}}}", "perception.fit.residual.rounds"},
      {"perception: {fit: {residual: {curved_from_curved_segments: sometimes}}}",
       "perception.fit.residual.curved_from_curved_segments"},
      // cross-field checks: Canny's lower threshold above its upper one; the fine clustering
      // normals with PCL's SupervoxelClustering, which takes one set of normals
      {"perception: {preprocess: {colour_edges: {low_threshold: 60, high_threshold: 40}}}", "preprocess.colour_edges"},
      {"perception: {segment: {lccp: {supervoxels: pcl}}}", "clustering_normals"}};
  for (const auto& [bad, key] : bad_values) {
    ConfigReader reader(YAML::Load(bad), "f.yaml");
    ExtractionConfig c;
    try {
      Read(reader, &c);
      FAIL() << "no error for " << bad;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("f.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(key), std::string::npos) << what;
    }
  }
  // The rounds set in code, not read: Validate names the key.
  {
    ExtractionConfig c;
    c.residual.rounds = 0;
    const auto problems = Validate(c);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("fit.residual.rounds"), std::string::npos) << problems[0];
  }
  // PCL's class with one set of normals is no error.
  {
    ExtractionConfig pc;
    ConfigReader ok_reader(YAML::Load("perception: {segment: {lccp: {supervoxels: pcl, clustering_normals: smoothed}}}"),
                           "p.yaml");
    EXPECT_NO_THROW(Read(ok_reader, &pc));
    EXPECT_EQ(pc.lccp.clustering_normals, "smoothed");
  }
}

}  // namespace
}  // namespace primscene::perception
