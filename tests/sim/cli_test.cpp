// The primscene CLI end to end: bad input gives a clear message, exit code 2 and no output
// folder; the same config and seed give identical bytes; the TUM output reads back unchanged.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/io/tum_reader.h"
#include "primscene/perception/segment/registry.h"
#include "primscene/sim/ground_truth_cloud.h"
#include "primscene/sim/simulator.h"
#include "primscene/sim/tum_writer.h"
#include "sim_test_util.h"

#include <pcl/io/pcd_io.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace primscene::sim {
namespace {
namespace fs = std::filesystem;
using testing::ReadFile;
using testing::RunCli;

// A 3-view noisy render config of the test scene; `extra` is appended to the top level.
std::string Config(const std::string& extra = "", const std::string& scene_extra = "") {
  return "seed: 11\nscene:\n  model: " + std::string(PRIMSCENE_MODELS_DIR) + "/test_scene.xml\n" + scene_extra +
         "sensor:\n  noise:\n    enabled: true\n"
         "trajectory:\n  keyframes:\n    - {view: 0, neck: [0, 20, 0]}\n    - {view: 2, base: [0.2, 0.1, 10], neck: [5, 25, 0]}\n" +
         extra;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name()); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path WriteConfig(const std::string& text, const std::string& name = "c.yaml") {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  // Runs render and expects a setup failure naming `needle`, with no output left behind.
  void ExpectSetupError(const fs::path& config, const std::string& needle, const std::string& env = "",
                        const std::string& extra_args = "") {
    std::string out;
    const fs::path result = dir_ / "out";
    const int rc = RunCli("render " + config.string() + " --out " + result.string() + " " + extra_args, &out, env);
    EXPECT_EQ(rc, 2) << out;
    EXPECT_NE(out.find(needle), std::string::npos) << "message should name '" << needle << "':\n" << out;
    EXPECT_FALSE(fs::exists(result)) << "partial output left behind";
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }
  fs::path dir_;
};

TEST_F(Cli, MissingConfigFile) { ExpectSetupError(dir_ / "nope.yaml", "nope.yaml"); }

TEST_F(Cli, MalformedYaml) { ExpectSetupError(WriteConfig("scene: {model: [\n"), "c.yaml"); }

TEST_F(Cli, UnknownKeyNamesKeyAndFile) {
  const auto c = WriteConfig(Config("render:\n  rgbb: true\n"));
  ExpectSetupError(c, "render.rgbb");
  ExpectSetupError(c, "c.yaml");
}

// An experiment's config renders as it is: `render` and `bench render` allow the sections that
// `run` reads and they do not (the regression run's config, with its `experiment` section, was
// refused as "unknown key 'experiment'"), and keep them as given in the resolved config. A
// misspelt top-level section is still an unknown key.
TEST_F(Cli, RenderTakesAnExperimentsConfigAsItIs) {
  const auto c = WriteConfig(Config("experiment:\n  snapshot_views: [1]\nperception:\n  segmenter: segment.lccp\n"
                                    "fusion:\n  lambda_o: 0.6\n"));
  std::string out;
  ASSERT_EQ(RunCli("render " + c.string() + " --quiet --out " + (dir_ / "r").string(), &out), 0) << out;
  const std::string resolved = ReadFile(dir_ / "r" / "config.yaml");
  EXPECT_NE(resolved.find("snapshot_views: [1]"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("segmenter: segment.lccp"), std::string::npos) << resolved;
  EXPECT_EQ(RunCli("bench render --config " + c.string() + " --frames 1", &out), 0) << out;
  EXPECT_EQ(RunCli("render " + WriteConfig(Config("experimnt:\n  plots: false\n"), "typo.yaml").string() +
                       " --quiet --out " + (dir_ / "t").string(),
                   &out),
            2);
  EXPECT_NE(out.find("unknown key 'experimnt'"), std::string::npos) << out;
}

TEST_F(Cli, BadValues) {
  ExpectSetupError(WriteConfig(Config("", "  width_px: -5\n")), "scene.width_px");
  ExpectSetupError(WriteConfig(Config("", "  znear_m: abc\n")), "scene.znear_m");
  ExpectSetupError(WriteConfig(Config()), "sensor.noise.max_range_m", "", "--set sensor.noise.max_range_m=-1");
  ExpectSetupError(WriteConfig(Config()), "--set", "", "--set novalue");
}

TEST_F(Cli, MissingModelFile) {
  ExpectSetupError(WriteConfig("scene: {model: " + (dir_ / "gone.xml").string() + "}\ntrajectory: {keyframes: [{view: 0}]}\n"),
                   "gone.xml");
}

TEST_F(Cli, MalformedMjcf) {
  std::ofstream(dir_ / "bad.xml") << "<mujoco><worldbody><body name=\"x\"></worldbody></mujoco>";
  ExpectSetupError(WriteConfig("scene: {model: bad.xml}\ntrajectory: {keyframes: [{view: 0}]}\n"), "bad.xml");
}

TEST_F(Cli, UnknownCameraBodyAndJoint) {
  ExpectSetupError(WriteConfig(Config("", "  camera: eye\n")), "unknown camera 'eye'");
  ExpectSetupError(WriteConfig(Config("", "  robot_base_body: robbie\n")), "unknown body 'robbie'");
}

TEST_F(Cli, UnknownJointInTrajectory) {
  const std::string text = "scene: {model: " + std::string(PRIMSCENE_MODELS_DIR) +
                           "/test_scene.xml}\ntrajectory: {keyframes: [{view: 0, joints_deg: {knee: 10}}]}\n";
  ExpectSetupError(WriteConfig(text), "joint 'knee'");
}

TEST_F(Cli, NoEglIsOneClearError) {
  // glvnd finds no EGL vendor at all: what a machine without any EGL looks like.
  ExpectSetupError(WriteConfig(Config()), "no usable EGL display", "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json");
}

TEST_F(Cli, SameConfigSameBytesOtherSeedOtherNoise) {
  const auto c = WriteConfig(Config());
  std::string out;
  ASSERT_EQ(RunCli("render " + c.string() + " --quiet --out " + (dir_ / "a").string(), &out), 0) << out;
  ASSERT_EQ(RunCli("render " + c.string() + " --quiet --out " + (dir_ / "b").string(), &out), 0) << out;
  ASSERT_EQ(RunCli("render " + c.string() + " --quiet --set seed=12 --out " + (dir_ / "c").string(), &out), 0) << out;
  int files = 0, differ_other_seed = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_ / "a")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir_ / "a");
    const std::string bytes = ReadFile(e.path());
    ASSERT_FALSE(bytes.empty()) << rel;
    EXPECT_EQ(bytes, ReadFile(dir_ / "b" / rel)) << rel << " differs between two runs of one config";
    if (rel.parent_path() == "depth" && bytes != ReadFile(dir_ / "c" / rel)) ++differ_other_seed;
    ++files;
  }
  EXPECT_GT(files, 12);
  EXPECT_EQ(differ_other_seed, 3) << "another seed must give other noise";
  EXPECT_NE(out.find("coverage of the final ground-truth cloud"), std::string::npos) << out;
  // The resolved config is written next to the result, with defaults filled in.
  const YAML::Node resolved = YAML::LoadFile((dir_ / "c" / "config.yaml").string());
  EXPECT_EQ(resolved["seed"].as<int>(), 12);
  EXPECT_DOUBLE_EQ(resolved["sensor"]["noise"]["max_range_m"].as<double>(), 4.5);
}

TEST_F(Cli, TumLayoutIsWhatTumToolsRead) {
  const auto c = WriteConfig(Config());
  std::string out;
  ASSERT_EQ(RunCli("render " + c.string() + " --quiet --out " + (dir_ / "t").string(), &out), 0) << out;
  const fs::path t = dir_ / "t";
  for (const char* f : {"rgb.txt", "depth.txt", "labels.txt", "groundtruth.txt", "camera.yaml", "surfaces.json",
                        "gt_cloud.pcd", "config.yaml", "coverage.csv"})
    EXPECT_TRUE(fs::exists(t / f)) << f;
  // Index files: '#' comment lines, then "timestamp path" with the path present.
  for (const char* index : {"rgb.txt", "depth.txt", "labels.txt"}) {
    std::ifstream f(t / index);
    std::string line;
    int headers = 0, entries = 0;
    while (std::getline(f, line)) {
      if (line[0] == '#') {
        ++headers;
        continue;
      }
      std::istringstream ss(line);
      double stamp;
      std::string path;
      ASSERT_TRUE(ss >> stamp >> path) << line;
      EXPECT_TRUE(fs::exists(t / path)) << path;
      ++entries;
    }
    EXPECT_EQ(headers, 3) << index;
    EXPECT_EQ(entries, 3) << index;
  }
  std::ifstream gt(t / "groundtruth.txt");
  std::string line;
  int poses = 0;
  while (std::getline(gt, line)) {
    if (line[0] == '#') continue;
    std::istringstream ss(line);
    double v[8];
    for (double& x : v) ASSERT_TRUE(ss >> x) << line;
    EXPECT_NEAR(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7], 1, 1e-6);
    ++poses;
  }
  EXPECT_EQ(poses, 3);
  const cv::Mat depth = cv::imread((t / "depth" / "0.000000.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(depth.cols, 640);
}

// In process: the clouds rebuilt from the files equal the clouds of the frames that were written.
TEST(Export, RoundTripRebuildsTheSameCloud) {
  const fs::path dir = testing::TempDir("roundtrip");
  YAML::Node doc = YAML::Load(Config("export: {frame_pcds: true}\n"));
  ConfigReader reader(doc, "inline.yaml");
  SimConfig config;
  Read(reader, &config);
  reader.Finish();
  Simulator sim(config);
  std::vector<perception::LabelledCloud::Ptr> expected;
  std::vector<cv::Mat> depths;
  std::vector<Eigen::Isometry3d> poses;
  {
    TumWriter writer((dir / "seq").string(), true, false);
    GroundTruthCloud gt;
    SimFrame f;
    for (size_t i = 0; i < sim.num_views(); ++i) {
      sim.Render(i, &f);
      gt.Add(f.ideal.depth_m, f.ideal.labels, f.frame.K, f.T_world_camera_true);
      writer.Add(f);
      depths.push_back(f.frame.depth_m.clone());
      poses.push_back(f.frame.T_world_camera);
      // What the PNG holds: depth quantised to 1 / 5000 m.
      perception::RgbdFrame q = f.frame;
      q.depth_m = f.frame.depth_m.clone();
      for (int v = 0; v < q.depth_m.rows; ++v)
        for (int u = 0; u < q.depth_m.cols; ++u) {
          const uint16_t d = EncodeDepth(f.frame.depth_m.at<float>(v, u));
          q.depth_m.at<float>(v, u) = d == 0 ? NAN : d * static_cast<float>(1.0 / kTumDepthScale);
        }
      expected.push_back(perception::MakeOrganizedCloud(q, &f.labels));
    }
    writer.Commit(sim.scene(), gt, reader.Resolved());
  }
  const auto seq = perception::TumSequence::Open((dir / "seq").string());
  ASSERT_EQ(seq.size(), 3u);
  ASSERT_TRUE(seq.has_labels());
  EXPECT_NEAR(seq.intrinsics().fx_px, sim.scene().intrinsics().fx_px, 1e-6);
  for (size_t i = 0; i < seq.size(); ++i) {
    cv::Mat labels;
    const perception::RgbdFrame frame = seq.Load(i, &labels);
    EXPECT_LT((frame.T_world_camera.matrix() - poses[i].matrix()).cwiseAbs().maxCoeff(), 2e-6);
    frame.T_world_camera.matrix();
    perception::RgbdFrame same_pose = frame;
    same_pose.T_world_camera = poses[i];  // the text file rounds the pose to 1e-6
    const auto cloud = perception::MakeOrganizedCloud(same_pose, &labels);
    ASSERT_EQ(cloud->size(), expected[i]->size());
    size_t valid = 0, mismatched = 0;
    double max_dz = 0;
    for (size_t k = 0; k < cloud->size(); ++k) {
      const auto& a = cloud->points[k];
      const auto& b = expected[i]->points[k];
      const bool va = std::isfinite(a.z), vb = std::isfinite(b.z);
      if (va != vb || a.label != b.label || (va && (a.x != b.x || a.y != b.y || a.z != b.z))) {
        if (mismatched++ == 0)
          ADD_FAILURE() << "first mismatch at " << k << ": file (" << a.x << ", " << a.y << ", " << a.z << ", "
                        << a.label << ") vs written (" << b.x << ", " << b.y << ", " << b.z << ", " << b.label << ")";
      }
      if (va) {
        ++valid;
        const float z = depths[i].at<float>(k / 640, k % 640);
        max_dz = std::max(max_dz, static_cast<double>(std::abs(frame.depth_m.at<float>(k / 640, k % 640) - z)));
      }
    }
    EXPECT_EQ(mismatched, 0u) << "frame " << i;
    EXPECT_GT(valid, 100000u);
    EXPECT_LE(max_dz, 0.5 / kTumDepthScale + 1e-6) << "quantisation of the PNG is 0.2 mm";
    // The optional per-frame PCD holds the same points.
    pcl::PointCloud<pcl::PointXYZRGBL> pcd;
    ASSERT_EQ(pcl::io::loadPCDFile((dir / "seq" / "clouds" / (StampName(frame.stamp_s) + ".pcd")).string(), pcd), 0);
    ASSERT_EQ(pcd.size(), expected[i]->size());
    size_t pcd_mismatch = 0;
    for (size_t k = 0; k < pcd.size(); ++k) {
      const auto& a = pcd.points[k];
      const auto& b = expected[i]->points[k];
      if (std::isfinite(b.z) != std::isfinite(a.z) || (std::isfinite(b.z) && (a.x != b.x || a.label != b.label))) ++pcd_mismatch;
    }
    EXPECT_EQ(pcd_mismatch, 0u);
  }
  fs::remove_all(dir);
}

// The simulator's config from an inline document (every key checked).
SimConfig ReadSimConfig(const YAML::Node& doc) {
  ConfigReader reader(doc, "inline.yaml");
  SimConfig config;
  Read(reader, &config);
  reader.Finish();
  return config;
}

// The arm boxes perception gets stand where the reported pose puts the camera: the robot knows its
// arm relative to its head, and the cloud is placed by that pose too. Without pose noise they are
// the true boxes to the bit.
TEST(Export, ArmBoxesMoveWithTheReportedPose) {
  for (bool pose_noise : {false, true}) {
    YAML::Node doc = YAML::Load("seed: 3\nscene:\n  model: " + std::string(PRIMSCENE_MODELS_DIR) +
                                "/tabletop.xml\nsensor:\n  noise:\n    enabled: true\n    pose_noise_enabled: " +
                                (pose_noise ? "true" : "false") +
                                "\n    pose_sigma_translation_m: 0.05\n    pose_sigma_rotation_deg: 3\n"
                                "trajectory:\n  keyframes:\n    - {view: 0, neck: [-25, 40, 0]}\n"
                                "    - {view: 1, neck: [25, 40, 0]}\n");
    Simulator sim(ReadSimConfig(doc));
    SimFrame f;
    for (size_t i = 0; i < sim.num_views(); ++i) {
      sim.Render(i, &f);
      const auto boxes = f.ArmBoxes();
      ASSERT_EQ(boxes.size(), f.arm_boxes.size());
      ASSERT_GE(boxes.size(), 6u);
      const double drift = (f.frame.T_world_camera.translation() - f.T_world_camera_true.translation()).norm();
      if (pose_noise) {
        EXPECT_GT(drift, 1e-3) << "view " << i;
      }
      for (size_t k = 0; k < boxes.size(); ++k) {
        if (!pose_noise) {
          EXPECT_EQ(boxes[k].T_world_box.matrix(), f.arm_boxes[k].T_world_box.matrix());
          continue;
        }
        const Eigen::Isometry3d seen = f.frame.T_world_camera.inverse() * boxes[k].T_world_box;
        const Eigen::Isometry3d truth = f.T_world_camera_true.inverse() * f.arm_boxes[k].T_world_box;
        EXPECT_LT((seen.matrix() - truth.matrix()).cwiseAbs().maxCoeff(), 1e-12) << f.arm_boxes[k].name;
        EXPECT_GT((boxes[k].T_world_box.translation() - f.arm_boxes[k].T_world_box.translation()).norm(), 1e-3);
        EXPECT_EQ(boxes[k].half_extents_m, f.arm_boxes[k].half_extents_m);
      }
    }
  }
}

TEST(Export, NoiseOffGivesIdealDepthAndLabelsAgreeWithDepth) {
  for (bool noise : {false, true}) {
    YAML::Node doc = YAML::Load(Config());
    ApplyOverride(doc, std::string("sensor.noise.enabled=") + (noise ? "true" : "false"));
    Simulator sim(ReadSimConfig(doc));
    SimFrame f;
    sim.Render(0, &f);
    int disagree = 0, differ = 0;
    for (int v = 0; v < f.labels.rows; ++v)
      for (int u = 0; u < f.labels.cols; ++u) {
        const float z = f.frame.depth_m.at<float>(v, u), zi = f.ideal.depth_m.at<float>(v, u);
        if (std::isnan(z) != (f.labels.at<uint16_t>(v, u) == 0)) ++disagree;
        if (!(z == zi || (std::isnan(z) && std::isnan(zi)))) ++differ;
      }
    EXPECT_EQ(disagree, 0) << "depth and labels disagree, noise " << noise;
    if (noise) {
      EXPECT_GT(differ, 100000);
    } else {
      EXPECT_EQ(differ, 0);
    }
  }
}

}  // namespace
}  // namespace primscene::sim

namespace primscene::sim {
namespace {

// The perception commands on data the simulator recorded: `fuse` (no simulator in the loop),
// `extract` on a PCD file and on a TUM folder, and `run`'s config checks.
class PerceptionCli : public Cli {
 protected:
  // Renders the 3-view noisy test-scene sequence into dir_/seq.
  fs::path Record(bool frame_pcds = false) {
    std::string out;
    const auto c = WriteConfig(Config(frame_pcds ? "export: {frame_pcds: true}\n" : ""));
    EXPECT_EQ(RunCli("render " + c.string() + " --quiet --out " + (dir_ / "seq").string(), &out), 0) << out;
    return dir_ / "seq";
  }
  // `bench perception` on the noisy test scene with `args`; its output, and a failure when it does
  // not exit 0.
  std::string Bench(const std::string& args) {
    std::string out;
    const auto c = WriteConfig(Config());
    EXPECT_EQ(RunCli("bench perception --config " + c.string() + " " + args, &out), 0) << out;
    return out;
  }
  // `bench perception --details` of segment.organized on the first `frames` views of
  // kitchen58.yaml (and `extra` options): the lines that list one of `surfaces` (each as "TYPE NAME", e.g. "cylinder
  // pot/side") as unmatched, in view `view` only when it is >= 0. Fails the test when the bench
  // fails or judges nothing. An unmatched surface's line names it as "label N TYPE NAME (": other
  // lines may name it as a surface another primitive holds pixels of.
  std::vector<std::string> UnmatchedInKitchen(int frames, const std::vector<std::string>& surfaces, int view = -1,
                                              const std::string& extra = "") {
    std::string out;
    const std::string config = std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/kitchen58.yaml";
    EXPECT_EQ(RunCli("bench perception --config " + config + " --backend segment.organized --frames " +
                         std::to_string(frames) + " --details " + extra,
                     &out),
              0)
        << out;
    int judged = 0;
    std::vector<std::string> unmatched;
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("segment.organized ", 0) == 0 && judged == 0) {
        int matched = 0;
        const size_t open = line.find('(');
        if (open != std::string::npos) std::sscanf(line.c_str() + open, "(%d/%d)", &matched, &judged);
      }
      if (view >= 0 && line.find(" view " + std::to_string(view) + ": ") == std::string::npos) continue;
      for (const std::string& surface : surfaces)
        if (line.find(" " + surface + " (") != std::string::npos) unmatched.push_back(line);
    }
    EXPECT_GT(judged, 0) << out;
    return unmatched;
  }
};

TEST_F(PerceptionCli, FuseTurnsAWallSeenFromSeveralPosesIntoOnePlane) {
  const fs::path seq = Record();
  std::string out;
  ASSERT_EQ(RunCli("fuse " + seq.string() + " --out " + (dir_ / "fused").string(), &out), 0) << out;
  const auto j = nlohmann::json::parse(ReadFile(dir_ / "fused" / "primitives.json"));
  int walls = 0;
  for (const auto& p : j.at("primitives")) {
    if (p.at("type") != "plane") continue;
    const std::vector<double> c = p.at("coefficients");
    // The wall's front face: x = 3 (n.x + d = 0 with n = -x, d = 3, or the opposite signs).
    if (std::abs(std::abs(c[0]) - 1) < 0.01 && std::abs(std::abs(c[3]) - 3.0) < 0.03) ++walls;
  }
  EXPECT_EQ(walls, 1) << "the wall must be one fused plane, not one per view";
  for (const char* f : {"scene_graph.json", "scene_graph.dot", "primitives.glb", "counts.csv", "config.yaml"})
    EXPECT_TRUE(fs::exists(dir_ / "fused" / f)) << f;
  const auto graph = nlohmann::json::parse(ReadFile(dir_ / "fused" / "scene_graph.json"));
  EXPECT_FALSE(graph.at("root").is_null()) << "the floor is the root";
  std::ifstream counts(dir_ / "fused" / "counts.csv");
  int rows = -1;
  for (std::string line; std::getline(counts, line);) ++rows;
  EXPECT_EQ(rows, 3);
  // With the recording's ground-truth cloud the run is scored, and the summary says where the
  // OverlappingIndex is lost.
  ASSERT_EQ(RunCli("fuse " + seq.string() + " --out " + (dir_ / "scored").string() +
                       " --set ground_truth=" + (seq / "gt_cloud.pcd").string(),
                   &out),
            0)
      << out;
  double inlier = 0, overlap = 0, shortfall = -1;
  const size_t final_at = out.find("final: InlierIndex");
  ASSERT_NE(final_at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + final_at, "final: InlierIndex %lf, OverlappingIndex %lf", &inlier, &overlap), 2);
  EXPECT_GT(inlier, 0.5) << out;
  EXPECT_GT(overlap, 0.3) << out;
  const size_t shortfall_at = out.find("OverlappingIndex shortfall ");
  ASSERT_NE(shortfall_at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + shortfall_at, "OverlappingIndex shortfall %lf", &shortfall), 1);
  EXPECT_NEAR(shortfall, 1 - overlap, 0.0011) << out;
}

TEST_F(PerceptionCli, ExtractOnAPcdFileAndOnATumFolder) {
  const fs::path seq = Record(/*frame_pcds=*/true);
  std::string out;
  const fs::path pcd = seq / "clouds" / "0.000000.pcd";
  ASSERT_EQ(RunCli("extract " + pcd.string() + " --out " + (dir_ / "x1").string(), &out), 0) << out;
  auto j = nlohmann::json::parse(ReadFile(dir_ / "x1" / "primitives.json"));
  ASSERT_EQ(j.at("frames").size(), 1u);
  EXPECT_GT(j["frames"][0].at("primitives").size(), 3u) << out;
  EXPECT_TRUE(fs::exists(dir_ / "x1" / "segments.pcd"));
  // The opt-in world priors name what they changed in the frame's line: the floor and the box's
  // top are levelled, and with manhattan the wall takes the frame's dominant direction (its own;
  // the box, turned 30 degrees, keeps its sides). The statistical gate is off here (sigmas 0):
  // the wall and the floor hold 47k and 17k points, so their fits' tilts of 0.01-0.02 degrees lie
  // beyond 3 of their normals' standard deviations and the default gate keeps them as they are.
  ASSERT_EQ(RunCli("extract " + pcd.string() + " --set perception.fit.gravity_prior.enabled=true" +
                       " --set perception.fit.gravity_prior.sigmas=0" +
                       " --set perception.fit.gravity_prior.manhattan=true --out " + (dir_ / "x1g").string(),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find(" aligned with gravity ("), std::string::npos) << out;
  EXPECT_NE(out.find(" of them with the frame's walls)"), std::string::npos) << out;
  ASSERT_EQ(RunCli("extract " + seq.string() + " --out " + (dir_ / "x2").string(), &out), 0) << out;
  j = nlohmann::json::parse(ReadFile(dir_ / "x2" / "primitives.json"));
  EXPECT_EQ(j.at("frames").size(), 3u);
  EXPECT_NE(out.find("frame   2"), std::string::npos) << "one line per frame:\n" << out;
  // An experiment config (with the fusion and experiment sections `run` reads) is a render config
  // too; its other sections are still checked.
  const auto exp = WriteConfig(Config("fusion: {lambda_o: 0.7}\nexperiment: {plots: false}\n"), "exp.yaml");
  ASSERT_EQ(RunCli("extract " + exp.string() + " --out " + (dir_ / "x3").string(), &out), 0) << out;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir_ / "x3" / "primitives.json")).at("frames").size(), 3u);
  EXPECT_EQ(RunCli("extract " + exp.string() + " --set fusion.lambda_o=7 --out " + (dir_ / "x4").string(), &out), 2);
  EXPECT_NE(out.find("fusion.lambda_o"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "x4"));
  // Two depth frames whose stamps print alike (1.000000 and 1.0000004) wrote one segments file, the
  // second over the first: the second now takes its frame index as a suffix.
  std::ofstream(seq / "depth.txt", std::ios::app) << "1.0000004 depth/1.000000.png\n";
  ASSERT_EQ(RunCli("extract " + seq.string() + " --out " + (dir_ / "x5").string(), &out), 0) << out;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir_ / "x5" / "primitives.json")).at("frames").size(), 4u);
  EXPECT_TRUE(fs::exists(dir_ / "x5" / "segments" / "1.000000.pcd"));
  EXPECT_TRUE(fs::exists(dir_ / "x5" / "segments" / "1.000000_2.pcd"));
}

// Determinism across processes (heap layout and addresses differ between runs): every backend
// gives byte-identical primitives.json and segment clouds. PCL's supervoxel label values, for one,
// change from run to run; segment.lccp orders its segments by their first point.
TEST_F(PerceptionCli, EveryBackendGivesTheSameResultInTwoProcesses) {
  const fs::path seq = Record();
  for (const char* backend :
       {"segment.organized", "segment.lccp", "segment.region_growing", "segment.euclidean", "segment.supports"}) {
    std::string out;
    const fs::path a = dir_ / (std::string(backend) + "_a"), b = dir_ / (std::string(backend) + "_b");
    const std::string cmd = "extract " + seq.string() + " --set perception.segmenter=" + backend + " --out ";
    ASSERT_EQ(RunCli(cmd + a.string(), &out), 0) << out;
    ASSERT_EQ(RunCli(cmd + b.string(), &out), 0) << out;
    EXPECT_EQ(ReadFile(a / "primitives.json"), ReadFile(b / "primitives.json")) << backend;
    int clouds = 0;
    for (const auto& e : fs::directory_iterator(a / "segments")) {
      EXPECT_EQ(ReadFile(e.path()), ReadFile(b / "segments" / e.path().filename())) << backend << " " << e.path();
      ++clouds;
    }
    EXPECT_EQ(clouds, 3) << backend;
  }
  // Kitchen views 0-9 of kitchen58.yaml: from view 7 on the supervoxel labels changed between
  // runs (they depend on the heap the earlier frames left behind).
  const fs::path kitchen = WriteConfig("seed: 1\nscene:\n  model: " + std::string(PRIMSCENE_MODELS_DIR) +
                                           "/kitchen.xml\n  robot_base_body: armar_base\n  camera: head_rgbd\n"
                                           "sensor:\n  noise:\n    enabled: true\n"
                                           "trajectory:\n  keyframes:\n"
                                           "    - {view: 0, base: [1.7, 1.5, 180], neck: [-50, 35, 0]}\n"
                                           "    - {view: 6, base: [1.7, 1.5, 180], neck: [50, 35, 0]}\n"
                                           "    - {view: 7, base: [1.7, 1.5, 180], neck: [40, 5, 0]}\n"
                                           "    - {view: 9, base: [1.7, 1.5, 180], neck: [-40, 5, 0]}\n",
                                       "kitchen.yaml");
  std::string out;
  const std::string cmd = "extract " + kitchen.string() + " --set perception.segmenter=segment.lccp --out ";
  ASSERT_EQ(RunCli(cmd + (dir_ / "k_a").string(), &out), 0) << out;
  ASSERT_EQ(RunCli(cmd + (dir_ / "k_b").string(), &out), 0) << out;
  EXPECT_EQ(ReadFile(dir_ / "k_a" / "primitives.json"), ReadFile(dir_ / "k_b" / "primitives.json"));
  for (const auto& e : fs::directory_iterator(dir_ / "k_a" / "segments"))
    EXPECT_EQ(ReadFile(e.path()), ReadFile(dir_ / "k_b" / "segments" / e.path().filename())) << e.path();
}

// Every "(a/b)" pair on a line.
std::vector<std::pair<int, int>> Counts(const std::string& line) {
  std::vector<std::pair<int, int>> pairs;
  for (size_t at = line.find('('); at != std::string::npos; at = line.find('(', at + 1)) {
    int a = 0, b = 0;
    if (std::sscanf(line.c_str() + at, "(%d/%d)", &a, &b) == 2) pairs.emplace_back(a, b);
  }
  return pairs;
}

// bench perception --out: bench_perception.json holds the printed figures (per backend: matched /
// judged, the width bins, the unmatched reasons) and the seed, which the header names too, and
// config.yaml the resolved config with the --set values; a folder that cannot be made is a setup
// error before the bench runs.
TEST_F(PerceptionCli, BenchWritesItsFiguresAndTheResolvedConfig) {
  const fs::path out_dir = dir_ / "bench_out";
  const std::string out = Bench("--backend segment.organized --backend segment.euclidean --frames 2 "
                                "--set perception.fit.ransac.min_inliers=25 --set seed=4 --out " + out_dir.string());
  const auto j = nlohmann::json::parse(ReadFile(out_dir / "bench_perception.json"));
  EXPECT_EQ(j.at("frames"), 2);
  EXPECT_EQ(j.at("seed"), 4);
  EXPECT_NE(out.find("(noise on, seed 4)"), std::string::npos) << out;
  ASSERT_EQ(j.at("backends").size(), 2u);
  std::istringstream lines(out);
  int rows = 0;
  std::set<std::string> seen;  // each backend's first row is the main table's
  for (std::string line; std::getline(lines, line);) {
    for (const auto& b : j.at("backends")) {
      const std::string name = b.at("backend");
      if (line.rfind(name + " ", 0) != 0 || !seen.insert(name).second) continue;
      ++rows;
      const auto counts = Counts(line);
      ASSERT_EQ(counts.size(), 1u) << line;
      EXPECT_EQ(b.at("surfaces").at("matched"), counts[0].first) << name;
      EXPECT_EQ(b.at("surfaces").at("judged"), counts[0].second) << name;
      int judged = 0;
      for (const auto& bin : b.at("by_width")) judged += bin.at("of").get<int>();
      EXPECT_EQ(judged, counts[0].second) << name;
      const auto& u = b.at("unmatched");
      EXPECT_EQ(u.at("split").get<int>() + u.at("type").get<int>() + u.at("parameters").get<int>(),
                counts[0].second - counts[0].first) << name;
      EXPECT_GT(b.at("ms").at("total").get<double>(), 0) << name;
    }
  }
  EXPECT_EQ(rows, 2) << out;
  EXPECT_NE(ReadFile(out_dir / "config.yaml").find("min_inliers: 25"), std::string::npos);
  std::ofstream(dir_ / "a_file") << "not a folder\n";
  std::string failed;
  EXPECT_EQ(RunCli("bench perception --config " + WriteConfig(Config()).string() +
                       " --backend segment.organized --frames 1 --out " + (dir_ / "a_file" / "x").string(), &failed),
            2);
  EXPECT_NE(failed.find("--out"), std::string::npos) << failed;
  EXPECT_EQ(failed.find("done"), std::string::npos) << "the bench ran: " << failed;
}

TEST_F(PerceptionCli, BenchSplitsTheMatchedSurfacesByVisibleWidth) {
  // The width table partitions the judged surfaces: its cells add up to the main row's counts. So
  // do the judged planes of the noise's limit (the least-squares lines), and its "matched if every
  // other surface matched" is the judged count less the planes whose own plane is off; the last
  // row counts those the backend matched among them. The Cramér-Rao lines count the same planes,
  // their expected counts (rounded) within them, the bound's at least the estimate's. The
  // shift-aware fits (the scene's sensor shifts laterally) count the same planes too.
  const std::string out = Bench("--backend segment.organized --frames 2");
  std::vector<std::vector<std::pair<int, int>>> rows;
  std::vector<std::pair<int, int>> least_squares, trimmed, inverse_range, shift_majority, shift_noise_free, bound,
      estimate, round, reachable;
  std::string hypotheses;  // the fit's hypotheses' row (FitCounts), after its two header lines
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("fit hypotheses per frame", 0) == 0 && std::getline(lines, line) && std::getline(lines, line)) {
      hypotheses = line;
      continue;
    }
    if (line.rfind("segment.organized ", 0) == 0) rows.push_back(Counts(line));
    if (line.rfind("least squares ", 0) == 0) least_squares = Counts(line);
    if (line.rfind("trimmed least squares ", 0) == 0) trimmed = Counts(line);
    if (line.rfind("in inverse range ", 0) == 0) inverse_range = Counts(line);
    if (line.rfind("shift-aware (majority) ", 0) == 0) shift_majority = Counts(line);
    if (line.rfind("shift-aware (noise-free) ", 0) == 0) shift_noise_free = Counts(line);
    if (line.rfind("axial noise (bound) ", 0) == 0) bound = Counts(line);
    if (line.rfind("all the sensor's noise ", 0) == 0) estimate = Counts(line);
    if (line.rfind("judged cylinders and spheres ", 0) == 0 && std::getline(lines, line)) round = Counts(line);
    if (line.rfind("matched rate if every other surface matched ", 0) == 0) reachable = Counts(line);
  }
  ASSERT_EQ(rows.size(), 3u) << out;
  ASSERT_EQ(rows[0].size(), 1u) << out;
  ASSERT_EQ(rows[1].size(), 4u) << out;
  ASSERT_EQ(rows[2].size(), 1u) << out;
  const auto [matched_all, judged_all] = rows[0][0];
  int matched = 0, judged = 0;
  for (const auto& [m, n] : rows[1]) {
    EXPECT_LE(m, n);
    matched += m;
    judged += n;
  }
  EXPECT_GT(judged_all, 0) << out;
  EXPECT_EQ(matched, matched_all) << out;
  EXPECT_EQ(judged, judged_all) << out;
  for (const auto* line : {&least_squares, &trimmed, &inverse_range, &shift_majority, &shift_noise_free}) {
    ASSERT_EQ(line->size(), 4u + 2u) << out;  // four width cells, "all ok/planes", "(reachable/judged)"
    int ok = 0, planes = 0;
    for (int b = 0; b < 4; ++b) {
      EXPECT_LE((*line)[b].first, (*line)[b].second) << out;
      EXPECT_LE((*line)[b].second, rows[1][b].second) << "planes are among the judged surfaces\n" << out;
      EXPECT_EQ((*line)[b].second, least_squares[b].second) << "the same planes\n" << out;
      ok += (*line)[b].first;
      planes += (*line)[b].second;
    }
    EXPECT_EQ((*line)[4], std::make_pair(ok, planes)) << out;
    EXPECT_EQ((*line)[5], std::make_pair(judged_all - (planes - ok), judged_all)) << out;
  }
  EXPECT_GT(least_squares[4].second, 0) << "the test scene's judged surfaces include planes\n" << out;
  ASSERT_EQ(bound.size(), 4u + 2u) << out;
  ASSERT_EQ(estimate.size(), 4u + 2u) << out;
  for (const auto* line : {&bound, &estimate}) {
    int expected = 0;  // the cells' rounded counts; the "all" cell rounds their real sum
    for (int b = 0; b < 4; ++b) {
      EXPECT_EQ((*line)[b].second, least_squares[b].second) << out;
      EXPECT_LE((*line)[b].first, (*line)[b].second) << out;
      expected += (*line)[b].first;
    }
    EXPECT_EQ((*line)[4].second, least_squares[4].second) << out;
    EXPECT_LE(std::abs((*line)[4].first - expected), 2) << out;
    EXPECT_EQ((*line)[5].second, judged_all) << out;
    EXPECT_LE(std::abs((*line)[5].first - (judged_all - least_squares[4].second + (*line)[4].first)), 1) << out;
  }
  for (int b = 0; b < 4 + 2; ++b) EXPECT_GE(bound[b].first, estimate[b].first) << "more noise, lower odds\n" << out;
  ASSERT_EQ(round.size(), 4u + 1u) << out;
  int round_ok = 0, round_judged = 0;
  for (int b = 0; b < 4; ++b) {
    EXPECT_LE(round[b].first, round[b].second) << out;
    EXPECT_LE(round[b].second + least_squares[b].second, rows[1][b].second) << out;
    round_ok += round[b].first;
    round_judged += round[b].second;
  }
  EXPECT_EQ(round[4], std::make_pair(round_ok, round_judged)) << out;
  EXPECT_GT(round_judged, 0) << "the test scene's judged surfaces include round ones\n" << out;
  ASSERT_EQ(reachable.size(), 1u) << out;
  EXPECT_EQ(reachable[0], std::make_pair(least_squares[5].first - (round_judged - round_ok), judged_all)) << out;
  const auto [attainable_matched, attainable] = rows[2][0];
  EXPECT_EQ(attainable, reachable[0].first) << out;
  EXPECT_LE(attainable_matched, attainable) << out;
  EXPECT_LE(attainable_matched, matched_all) << out;
  EXPECT_GE(attainable_matched, matched_all - (judged_all - attainable)) << out;
  // Per type (plane, cylinder, sphere, cone): "finished (rejected for support / for shape) kept",
  // per frame; the rejected and the kept are among the finished, and planes are kept.
  ASSERT_EQ(hypotheses.rfind("segment.organized ", 0), 0u) << out;
  std::istringstream cells(hypotheses.substr(std::string("segment.organized").size()));
  for (int t = 0; t < 4; ++t) {
    double finished = -1, support = -1, shape = -1, kept = -1;
    char open = 0, slash = 0, close = 0;
    ASSERT_TRUE(cells >> finished >> open >> support >> slash >> shape >> close >> kept) << hypotheses;
    EXPECT_EQ(std::string() + open + slash + close, "(/)") << hypotheses;
    EXPECT_GE(support, 0) << hypotheses;
    EXPECT_GE(shape, 0) << hypotheses;
    EXPECT_GE(kept, 0) << hypotheses;
    EXPECT_LE(support + shape + kept, finished + 0.15) << hypotheses;  // three rounded to 0.1
    if (t == 0) {
      EXPECT_GT(kept, 0) << hypotheses;  // the planes
    }
  }
}

// Without sensor noise every judged plane's own points lie on its plane and every cylinder's and
// sphere's on its surface: the noise's limit admits them all (a wrong truth normal, a wrong
// eigenvector or a wrong radius fit would not).
TEST_F(PerceptionCli, BenchNoiseLimitAdmitsEverySurfaceOfANoiseFreeFrame) {
  const std::string out = Bench("--backend segment.organized --frames 2 --set sensor.noise.enabled=false");
  std::vector<std::pair<int, int>> least_squares, inverse_range, reachable;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("least squares ", 0) == 0) least_squares = Counts(line);
    if (line.rfind("in inverse range ", 0) == 0) inverse_range = Counts(line);
    if (line.rfind("matched rate if every other surface matched ", 0) == 0) reachable = Counts(line);
  }
  ASSERT_EQ(least_squares.size(), 6u) << out;
  EXPECT_GT(least_squares[4].second, 0) << out;
  EXPECT_EQ(least_squares[4].first, least_squares[4].second) << out;
  EXPECT_EQ(least_squares[5].first, least_squares[5].second) << out;
  ASSERT_EQ(inverse_range.size(), 6u) << out;
  EXPECT_EQ(inverse_range[4], least_squares[4]) << "a wrong ray or range would tilt it\n" << out;
  // Without noise there is no bound to give, and no shift to model.
  EXPECT_EQ(out.find("Cramer-Rao"), std::string::npos) << out;
  EXPECT_EQ(out.find("shift-aware"), std::string::npos) << out;
  ASSERT_EQ(reachable.size(), 1u) << out;
  EXPECT_EQ(reachable[0].first, reachable[0].second) << "the round surfaces' radii too\n" << out;
}

// On the kitchen's first two views, where judged planes include strips a few cm wide: the
// Cramér-Rao bound (axial noise) gives them better odds than the estimate with all the sensor's
// noise, neither is a certainty, and the raw pixels' least-squares planes fall well short of both
// (their bias, not the noise's spread). Without the lateral shifts (whose one-sided shifts at a
// surface's border flatten a strip) the fit in inverse range comes up to the estimate (73.7 ->
// 100 % of these 56-57 planes when written); with them, modelled, nearly so: the shift-aware fit
// with the noise-free labels as the surfaces' pixels 96.5 %, with the labels' majority 91.2 %, on
// 2026-12-24. The shifts taken for errors in variables (the labelled pixels' second moments less
// the shifts' variance) need no mask: 93.0 % on 2026-12-24 (the kitchen's 58 views: 95.6 %).
// Without the shifts there are no shift-aware or errors-in-variables rows.
TEST_F(PerceptionCli, BenchCramerRaoRowsOnTheKitchensStrips) {
  // The "all x%" share of the row starting with `name`, -1 if there is none.
  auto all_share = [](const std::string& out, const std::string& name) {
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      const size_t at = line.find("   all ");
      double share = -1;
      if (line.rfind(name + " ", 0) == 0 && at != std::string::npos && std::sscanf(line.c_str() + at, "   all %lf%%", &share) == 1)
        return share;
    }
    return -1.0;
  };
  const std::string config = std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/kitchen58.yaml";
  std::string out, without_shifts;
  ASSERT_EQ(RunCli("bench perception --config " + config + " --backend segment.labels --frames 2", &out), 0) << out;
  ASSERT_EQ(RunCli("bench perception --config " + config +
                       " --backend segment.labels --frames 2 --set sensor.noise.lateral_enabled=false",
                   &without_shifts),
            0)
      << without_shifts;
  const double bound = all_share(out, "axial noise (bound)"), estimate = all_share(out, "all the sensor's noise");
  const double least_squares = all_share(out, "least squares");
  ASSERT_GE(least_squares, 0) << out;
  EXPECT_GT(bound, estimate) << out;
  EXPECT_LT(bound, 100.0) << out;
  EXPECT_GT(estimate, least_squares + 10) << out;
  const double inverse_range = all_share(out, "in inverse range");
  EXPECT_LT(inverse_range, estimate - 10) << out;
  EXPECT_GE(all_share(without_shifts, "in inverse range"), all_share(without_shifts, "all the sensor's noise") - 3)
      << without_shifts;
  const double aware = all_share(out, "shift-aware (majority)"), aware_ideal = all_share(out, "shift-aware (noise-free)");
  EXPECT_GT(aware, inverse_range + 10) << out;
  EXPECT_GE(aware_ideal, aware) << out;
  EXPECT_GE(aware_ideal, estimate - 5) << out;
  EXPECT_EQ(without_shifts.find("shift-aware"), std::string::npos) << without_shifts;
  // The shifts as errors in variables, over the frame's labelled pixels: no mask, and at least as
  // near the estimate as the shift-aware fit that needs the labels' majority for one.
  const double corrected = all_share(out, "errors in variables");
  EXPECT_GT(corrected, inverse_range + 10) << out;
  EXPECT_GE(corrected, aware) << out;
  EXPECT_EQ(without_shifts.find("errors in variables"), std::string::npos) << without_shifts;
}

// --repeat runs each frame's extraction again (it would fail were the runs to differ) and keeps each
// frame's fastest stage times: the counts are those of a single run, and the header says so.
TEST_F(PerceptionCli, BenchRepeatGivesTheSameCountsAndSaysSo) {
  auto main_row = [](const std::string& out) {
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("segment.organized ", 0) == 0) return Counts(line);
    return std::vector<std::pair<int, int>>{};
  };
  const std::string once = Bench("--backend segment.organized --frames 2");
  const std::string twice = Bench("--backend segment.organized --frames 2 --repeat 2");
  ASSERT_EQ(main_row(once).size(), 1u) << once;
  EXPECT_GT(main_row(once)[0].second, 0) << once;
  EXPECT_EQ(main_row(once), main_row(twice)) << once << twice;
  EXPECT_EQ(once.find("minimum over"), std::string::npos) << once;
  EXPECT_NE(twice.find("mean of each frame's minimum over 2 runs"), std::string::npos) << twice;
  std::string out;
  EXPECT_NE(RunCli("bench perception --config " + WriteConfig(Config()).string() + " --repeat 0", &out), 0);
  EXPECT_NE(out.find("--repeat"), std::string::npos) << out;
}

// A backend's figures do not depend on the backends run before it (each has its own simulator, the
// frames' own shapes are taken once before any backend): the organized row and the noise-limit
// lines are the same alone and after the labels backend.
TEST_F(PerceptionCli, BenchGivesEachBackendTheSameFramesWhateverRunsFirst) {
  auto rows_of = [](const std::string& out) {
    std::vector<std::vector<std::pair<int, int>>> rows;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("segment.organized ", 0) == 0 || line.rfind("least squares ", 0) == 0 ||
          line.rfind("matched rate if every other surface matched ", 0) == 0)
        rows.push_back(Counts(line));
    return rows;
  };
  const std::string alone = Bench("--backend segment.organized --frames 2");
  const std::string second = Bench("--backend segment.labels --backend segment.organized --frames 2");
  const auto a = rows_of(alone), b = rows_of(second);
  ASSERT_GE(a.size(), 4u) << alone;  // main row, width row, noise-limit lines, the allowed row
  ASSERT_FALSE(a[0].empty()) << alone;
  EXPECT_GT(a[0][0].second, 0) << alone;
  EXPECT_EQ(a, b) << alone << second;
}

// --details lists each miss with what its best primitive holds: the pixel counts of its three most
// frequent surfaces, largest first.
TEST_F(PerceptionCli, BenchDetailsSayWhatTheBestPrimitiveHolds) {
  const std::string out = Bench("--backend segment.organized --frames 2 --details");
  int misses = 0, with_best = 0;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  segment.organized view ", 0) != 0) continue;
    ++misses;
    const size_t at = line.find("-> ");
    ASSERT_NE(at, std::string::npos) << line;
    if (line.compare(at, 7, "-> none") == 0) continue;
    ++with_best;
    const size_t holding = line.find(", holding ");
    ASSERT_NE(holding, std::string::npos) << line;
    std::vector<int> counts;
    for (size_t k = holding; (k = line.find(" px of ", k)) != std::string::npos; k += 7) {
      size_t start = line.rfind(' ', k - 1) + 1;
      counts.push_back(std::stoi(line.substr(start, k - start)));
    }
    ASSERT_GE(counts.size(), 1u) << line;
    ASSERT_LE(counts.size(), 3u) << line;
    EXPECT_TRUE(std::is_sorted(counts.rbegin(), counts.rend())) << line;
    EXPECT_GT(counts.front(), 0) << line;
  }
  // ... and where the surface's own pixels went: at most three primitives, largest first, and the
  // pixels no primitive holds; together no more than the surface's pixels.
  std::istringstream again(out);
  int spreads = 0;
  for (std::string line; std::getline(again, line);) {
    if (line.rfind("  segment.organized view ", 0) != 0) continue;
    const size_t its = line.find("; its pixels: ");
    if (line.find("-> none") != std::string::npos) continue;
    ASSERT_NE(its, std::string::npos) << line;
    ++spreads;
    int points = 0;
    ASSERT_EQ(std::sscanf(line.c_str() + line.find(" m) ") + 4, "%d pts", &points), 1) << line;
    std::vector<int> held;
    const size_t none = line.find(" in none", its);
    ASSERT_NE(none, std::string::npos) << line;
    for (size_t k = its + 13; (k = line.find(" in ", k)) != std::string::npos && k <= none; k += 4) {
      const size_t start = line.rfind(' ', k - 1) + 1;
      held.push_back(std::stoi(line.substr(start, k - start)));
    }
    ASSERT_GE(held.size(), 1u) << line;  // "N in none" at least
    // Of those in none, the ones a segment held (a fit left them out): no more than all of them.
    int segmented = -1;
    ASSERT_EQ(std::sscanf(line.c_str() + none, " in none (%d of them in a segment)", &segmented), 1) << line;
    EXPECT_GE(segmented, 0) << line;
    EXPECT_LE(segmented, held.back()) << line;
    ASSERT_LE(held.size(), 4u) << line;
    EXPECT_TRUE(std::is_sorted(held.rbegin() + 1, held.rend())) << line;  // the primitives, largest first
    int sum = 0;
    for (int h : held) sum += h;
    EXPECT_LE(sum, points) << line;
  }
  EXPECT_EQ(spreads, with_best) << out;
  EXPECT_GT(with_best, 0) << "the noisy test scene has misses with a best primitive\n" << out;
  EXPECT_GE(misses, with_best);
}

// The pot and the kettle on the kitchen's counter (cylinders, r = 0.1 and 0.08 m, each with a flat
// top) in the first 20 views of kitchen58.yaml: with fit.ransac.refit_first_with_normals (the
// default) a curved refit starts from the inliers with normals, so the points of a top's rim
// (border points, accepted on their distance alone) no longer hold it too thin. Without it, view
// 19's kettle is refitted to r = 0.074 m, and missed (before preprocess.subsample.block_mean and
// the narrower band, view 2's pot was, to r = 0.091 m).
TEST_F(PerceptionCli, BenchFitsThePotAndTheKettleDespiteTheirTopsRims) {
  for (const std::string& line : UnmatchedInKitchen(20, {"cylinder pot/side", "cylinder kettle/side"}))
    ADD_FAILURE() << line;
}

// The oil bottle (a cylinder, r = 0.03 m) in view 22 of kitchen58.yaml: the organized segmenter's
// part is its middle, 92 points with normals, beside 190 normal-less border points that hold its
// curvature. Scored on the middle, the plane led the cylinder from the normals (0.72 against 0.47)
// and the cylinder was not refitted; with fit.ransac.border_finish_ratio it is, over the border too,
// and wins. (Its refit also needed a cylinder whose first, PCL-style inliers are none to keep its
// axis point: it had become NaN.) With the ratio 0 the bottle is missed, as a plane.
TEST_F(PerceptionCli, BenchFitsTheOilBottleWhoseEdgesHoldItsCurvature) {
  for (const std::string& line : UnmatchedInKitchen(23, {"cylinder bottle_oil/side"}, 22)) ADD_FAILURE() << line;
}

// apple_3 (a sphere, r = 0.04 m) in view 2 of kitchen58.yaml is a residual part (fit.residual:
// planes only by default) whose normal-less edge band outnumbers its points; with
// fit.residual.curved_border_ratio such a part is fitted with curved models too, and the apple is
// matched. With the ratio 0 it is split among planes.
TEST_F(PerceptionCli, BenchFitsAnAppleLeftToTheResidualPass) {
  for (const std::string& line : UnmatchedInKitchen(3, {"sphere apple_3/sphere"}, 2)) ADD_FAILURE() << line;
}

// The bin (r = 0.16 m) in views 27 and 28 of kitchen58.yaml: segment.organized's refinement grows
// one plane region over its visible arc (by distance alone), and a hinted plane ended its segment.
// With fit.ransac.hinted_plane_max_normal_deg (14, the default) the region's spread normals send it
// to the general fit and the bin is matched as a cylinder; with 0 it is a plane in both views.
TEST_F(PerceptionCli, BenchFitsTheBinAsACylinderDespiteItsPlaneRegion) {
  auto in_views = [](const std::vector<std::string>& unmatched) {
    std::vector<std::string> found;
    for (const std::string& line : unmatched)
      if (line.find(" view 27: ") != std::string::npos || line.find(" view 28: ") != std::string::npos)
        found.push_back(line);
    return found;
  };
  for (const std::string& line : in_views(UnmatchedInKitchen(29, {"cylinder bin/side"}))) ADD_FAILURE() << line;
  const auto without =
      in_views(UnmatchedInKitchen(29, {"cylinder bin/side"}, -1, "--set perception.fit.ransac.hinted_plane_max_normal_deg=0"));
  ASSERT_EQ(without.size(), 2u) << "unmatched in both views without the rule";
  for (const std::string& line : without) EXPECT_NE(line.find(": type "), std::string::npos) << line;
}

// Near the sensor (tabletop_close.yaml: the table's objects at 0.6-0.9 m) the connected parts'
// depth-dependent threshold keeps its floor (segment.organized.cluster_min_distance_m and
// fit.residual.min_distance_m, 1 cm): with PCL's plain z^2 rule (2.5 mm at 0.5 m) the objects
// break into parts too small to fit. 2026-12-24, the first two views: 29 / 30 against 24 / 30.
TEST_F(PerceptionCli, BenchMatchesObjectsNearTheSensor) {
  auto matched = [&](const std::string& extra) {
    std::string out;
    const std::string config = std::string(PRIMSCENE_SOURCE_DIR) + "/experiments/configs/tabletop_close.yaml";
    EXPECT_EQ(RunCli("bench perception --config " + config + " --backend segment.organized --frames 2 " + extra, &out), 0)
        << out;
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("segment.organized ", 0) == 0) {
        const auto pairs = Counts(line);
        if (!pairs.empty()) return pairs.front();
      }
    ADD_FAILURE() << "no result row:\n" << out;
    return std::pair<int, int>{0, 0};
  };
  const auto with = matched("");
  const auto without =
      matched("--set perception.segment.organized.cluster_min_distance_m=0 --set perception.fit.residual.min_distance_m=0");
  ASSERT_GE(with.second, 20) << "judged surfaces";
  EXPECT_EQ(with.second, without.second);
  EXPECT_GE(with.first, 0.9 * with.second);
  EXPECT_GE(with.first, without.first + 3) << with.first << " against " << without.first;
}

// Narrow faces, a few pixels of the subsampled grid: the drawer_w3 handle's 2 cm front (view 1)
// and its 2.5 cm top (views 1 and 2), and the counter top's 4 cm front (view 0). Their 10 px normals
// lean across their creases; with the fine normals (preprocess.normals.fine_smoothing_size_px 3,
// the default) their planes take their points and they are matched, without them (0) they are not.
// (With PCL's edge rule, min_edge_distance_px 2, the cutting board's edge in view 0 and the
// handle's front in view 2 were the cases; the narrower normal-less band, 0.5, matches them either
// way, 2026-12-24.)
TEST_F(PerceptionCli, BenchFitsNarrowFacesWithFineNormals) {
  // The lines of `unmatched` that name one of the four (view, face) pairs.
  auto ours = [](const std::vector<std::string>& unmatched) {
    const std::vector<std::pair<int, std::string>> pairs = {{0, "plane counter_top/-y"},
                                                            {1, "plane drawer_w3_handle/+x"},
                                                            {1, "plane drawer_w3_handle/+z"},
                                                            {2, "plane drawer_w3_handle/+z"}};
    std::vector<std::string> found;
    for (const std::string& line : unmatched)
      for (const auto& [view, face] : pairs)
        if (line.find(" view " + std::to_string(view) + ": ") != std::string::npos && line.find(" " + face + " (") != std::string::npos)
          found.push_back(line);
    return found;
  };
  const std::vector<std::string> faces = {"plane drawer_w3_handle/+x", "plane drawer_w3_handle/+z",
                                          "plane counter_top/-y"};
  for (const std::string& line : ours(UnmatchedInKitchen(3, faces))) ADD_FAILURE() << line;
  const auto without = ours(UnmatchedInKitchen(3, faces, -1, "--set perception.preprocess.normals.fine_smoothing_size_px=0"));
  EXPECT_EQ(without.size(), 4u) << "each of the four unmatched without fine normals";
}

// segment.labels gets the frames' labels (only it): every frame is segmented, the same surfaces are
// judged as for a real backend, and the row is marked as a ceiling.
TEST_F(PerceptionCli, BenchRunsTheLabelsCeilingOnTheSameSurfaces) {
  const std::string out = Bench("--backend segment.organized --backend segment.labels --frames 2");
  std::map<std::string, std::pair<int, int>> judged_and_failed;  // backend -> (judged, frames not ok)
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    const size_t open = line.find('(');
    if (line.rfind("segment.", 0) != 0 || open == std::string::npos || line.find('%') > open) continue;
    int matched = 0, judged = 0;
    if (std::sscanf(line.c_str() + open, "(%d/%d)", &matched, &judged) != 2) continue;
    const std::string backend = line.substr(0, line.find(' '));
    if (judged_and_failed.count(backend)) continue;  // the first row per backend is the main one
    const int failed = std::stoi(line.substr(line.find_last_of(' ') + 1));
    judged_and_failed[backend] = {judged, failed};
  }
  ASSERT_EQ(judged_and_failed.size(), 2u) << out;
  EXPECT_GT(judged_and_failed["segment.labels"].first, 0) << out;
  EXPECT_EQ(judged_and_failed["segment.labels"].first, judged_and_failed["segment.organized"].first) << out;
  EXPECT_EQ(judged_and_failed["segment.labels"].second, 0) << "every frame segmented: the labels arrived\n" << out;
  EXPECT_NE(out.find("segment.labels: the simulator's surface labels as the segments"), std::string::npos) << out;
}

// `extract` on a render config gives segment.labels the rendered labels, as `run` and the bench do:
// every frame is segmented and has primitives.
TEST_F(PerceptionCli, ExtractOnARenderConfigGivesTheLabelsCeilingItsLabels) {
  std::string out;
  const auto c = WriteConfig(Config());
  ASSERT_EQ(RunCli("extract " + c.string() + " --set perception.segmenter=segment.labels --out " + (dir_ / "xl").string(),
                   &out),
            0)
      << out;
  EXPECT_EQ(out.find("segmentation_failed"), std::string::npos) << out;
  const auto j = nlohmann::json::parse(ReadFile(dir_ / "xl" / "primitives.json"));
  ASSERT_EQ(j.at("frames").size(), 3u);
  for (const auto& f : j["frames"]) EXPECT_GT(f.at("primitives").size(), 0u) << out;
}

// The same for a recorded sequence: `extract` and `fuse` give segment.labels the folder's label
// images (they were not loaded, and every frame failed with "no valid point has a label"); a folder
// without labels.txt, or a cloud without a label field, is a setup error.
TEST_F(PerceptionCli, RecordedLabelsReachTheLabelsCeiling) {
  const fs::path seq = Record(/*frame_pcds=*/true);
  std::string out;
  const std::string labels = " --set perception.segmenter=segment.labels --out ";
  ASSERT_EQ(RunCli("extract " + seq.string() + labels + (dir_ / "xl").string(), &out), 0) << out;
  EXPECT_EQ(out.find("segmentation_failed"), std::string::npos) << out;
  const auto j = nlohmann::json::parse(ReadFile(dir_ / "xl" / "primitives.json"));
  ASSERT_EQ(j.at("frames").size(), 3u);
  for (const auto& f : j["frames"]) EXPECT_GT(f.at("primitives").size(), 0u) << out;
  ASSERT_EQ(RunCli("fuse " + seq.string() + labels + (dir_ / "fl").string(), &out), 0) << out;
  EXPECT_NE(out.find("fused 3 frames into "), std::string::npos) << out;
  EXPECT_EQ(out.find(" into 0 primitives"), std::string::npos) << out;
  EXPECT_EQ(out.find(" 0 extracted"), std::string::npos) << out;
  // The frame PCDs carry the labels too.
  ASSERT_EQ(RunCli("extract " + (seq / "clouds" / "0.000000.pcd").string() + labels + (dir_ / "pl").string(), &out), 0)
      << out;
  EXPECT_EQ(out.find("segmentation_failed"), std::string::npos) << out;

  fs::remove(seq / "labels.txt");
  for (const std::string command : {"extract", "fuse"}) {
    EXPECT_EQ(RunCli(command + " " + seq.string() + labels + (dir_ / "none").string(), &out), 2) << out;
    EXPECT_NE(out.find("segment.labels reads the points' labels, and " + seq.string() + " has no labels.txt"),
              std::string::npos)
        << out;
  }
  pcl::PointCloud<pcl::PointXYZ> bare;
  for (int i = 0; i < 10; ++i) bare.push_back(pcl::PointXYZ(0.1f * i, 0, 1));
  const fs::path unlabelled = dir_ / "unlabelled.pcd";
  ASSERT_EQ(pcl::io::savePCDFileBinary(unlabelled.string(), bare), 0);
  EXPECT_EQ(RunCli("extract " + unlabelled.string() + labels + (dir_ / "none").string(), &out), 2) << out;
  EXPECT_NE(out.find(unlabelled.string() + " has no label field"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "none"));
}

// `stages` prints every registered stage with its parameters, then the other sections as their
// defaults resolve, the inputs' sections of extract and fuse (tum, cloud) among them.
TEST_F(PerceptionCli, StagesListsEveryStageAndTheInputSections) {
  std::string out;
  ASSERT_EQ(RunCli("stages", &out), 0) << out;
  for (const auto& stage : perception::AllStages()) EXPECT_NE(out.find(stage.key + " — "), std::string::npos) << stage.key;
  for (const char* line : {"tum:\n", "  depth_scale: 5000\n", "  pose_file: groundtruth.txt\n",
                           "  max_time_difference_s: 0.02\n", "cloud:\n  arm_boxes_file: \"\"\n", "fusion:\n"})
    EXPECT_NE(out.find(line), std::string::npos) << line << "\n" << out;
}

TEST_F(PerceptionCli, BadInputsAreSetupErrorsWithNoOutput) {
  std::string out;
  EXPECT_EQ(RunCli("extract " + (dir_ / "none.pcd").string() + " --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("none.pcd"), std::string::npos) << out;
  std::ofstream(dir_ / "bad.pcd") << "VERSION 0.7\nFIELDS x y\nSIZE 4\nDATA ascii\n1 2\n";
  EXPECT_EQ(RunCli("extract " + (dir_ / "bad.pcd").string() + " --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("bad.pcd"), std::string::npos) << out;
  EXPECT_EQ(RunCli("fuse " + (dir_ / "nofolder").string() + " --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("nofolder"), std::string::npos) << out;
  const auto c = WriteConfig(Config());
  EXPECT_EQ(RunCli("run " + c.string() + " --set fusion.lambda_oo=1 --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("fusion.lambda_oo"), std::string::npos) << out;
  EXPECT_EQ(RunCli("run " + c.string() + " --set fusion.lambda_o=1.5 --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("fusion.lambda_o"), std::string::npos) << out;
  EXPECT_EQ(RunCli("run " + c.string() + " --set perception.segmenter=segment.magic --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("segment.magic"), std::string::npos) << out;
  EXPECT_EQ(RunCli("run " + c.string() + " --set experiment.pipeline=abc --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("experiment.pipeline"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
  EXPECT_EQ(RunCli("bench perception --config " + c.string() + " --backend segment.magic --frames 1", &out), 2);
  EXPECT_NE(out.find("segment.magic"), std::string::npos) << out;
  EXPECT_EQ(RunCli("bench supervoxels --config " + c.string() + " --set perception.segment.lccp.voxel_size=1", &out), 2);
  EXPECT_NE(out.find("perception.segment.lccp.voxel_size"), std::string::npos) << out;
  EXPECT_EQ(RunCli("bench supervoxels --config " + (dir_ / "nope.yaml").string(), &out), 2);
  EXPECT_NE(out.find("nope.yaml"), std::string::npos) << out;
}

// perception.preprocess.normals.method file: extract uses a PCD's own normals. On a floor patch
// with a cylinder standing on it, both with exact normals, the plane keeps every floor point (the
// estimated normals lose its border) and the cylinder its radius. A cloud without normal fields,
// a TUM folder and `run` (depth frames) are setup errors naming what is missing, with no output.
TEST_F(PerceptionCli, ExtractUsesAPcdsOwnNormals) {
  pcl::PointCloud<pcl::PointNormal> cloud;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) {
      pcl::PointNormal p;
      p.x = -0.5f + i / 60.f;
      p.y = -0.5f + j / 60.f;
      p.z = 0;
      p.normal_x = p.normal_y = 0;
      p.normal_z = 1;
      cloud.push_back(p);
    }
  for (int k = 0; k < 40; ++k)
    for (int a = 0; a < 72; ++a) {
      const float t = static_cast<float>(2 * M_PI * a / 72);
      pcl::PointNormal p;
      p.x = 0.2f + 0.05f * std::cos(t);
      p.y = 0.1f + 0.05f * std::sin(t);
      p.z = 0.02f + 0.28f * k / 40.f;
      p.normal_x = std::cos(t);
      p.normal_y = std::sin(t);
      p.normal_z = 0;
      cloud.push_back(p);
    }
  cloud.sensor_origin_ = Eigen::Vector4f(0, -1.5f, 1.2f, 0);
  const fs::path pcd = dir_ / "with_normals.pcd";
  ASSERT_EQ(pcl::io::savePCDFileBinary(pcd.string(), cloud), 0);
  const std::string euclidean = " --set perception.segmenter=segment.euclidean";
  std::string out;
  auto primitives = [&](const std::string& method, const char* name) {
    EXPECT_EQ(RunCli("extract " + pcd.string() + euclidean + " --set perception.preprocess.normals.method=" + method +
                         " --out " + (dir_ / name).string(), &out), 0) << out;
    return nlohmann::json::parse(ReadFile(dir_ / name / "primitives.json")).at("frames").at(0).at("primitives");
  };
  const auto file = primitives("file", "file"), computed = primitives("auto", "auto");
  ASSERT_EQ(file.size(), 2u) << out;
  ASSERT_EQ(computed.size(), 2u);
  EXPECT_EQ(file[0].at("type"), "plane");
  EXPECT_EQ(file[0].at("inlier_count"), 3600);
  EXPECT_LT(computed[0].at("inlier_count").get<int>(), 3600);
  EXPECT_EQ(file[1].at("type"), "cylinder");
  EXPECT_NEAR(file[1].at("coefficients").at(6).get<double>(), 0.05, 1e-3);

  pcl::PointCloud<pcl::PointXYZ> bare;
  for (const auto& p : cloud) bare.push_back(pcl::PointXYZ(p.x, p.y, p.z));
  const fs::path no_normals = dir_ / "bare.pcd";
  ASSERT_EQ(pcl::io::savePCDFileBinary(no_normals.string(), bare), 0);
  const std::string file_normals = " --set perception.preprocess.normals.method=file --out " + (dir_ / "o").string();
  EXPECT_EQ(RunCli("extract " + no_normals.string() + file_normals, &out), 2);
  EXPECT_NE(out.find("bare.pcd: perception.preprocess.normals.method is file but the file has no normal_x"),
            std::string::npos) << out;
  const fs::path seq = Record();
  EXPECT_EQ(RunCli("extract " + seq.string() + file_normals, &out), 2);
  EXPECT_NE(out.find("perception.preprocess.normals.method: file needs a PCD/PLY input with normals"), std::string::npos)
      << out;
  EXPECT_EQ(RunCli("run " + WriteConfig(Config()).string() + file_normals, &out), 2);
  EXPECT_NE(out.find("perception.preprocess.normals.method: file reads a PCD/PLY input's own normals"), std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

// experiment.snapshot_views: a view the config names must be on the trajectory and an integer >= 0
// (a setup error naming the entry; they were skipped without a word); the defaults (the 58-view
// kitchen's 9, 29, 57) that a 3-view trajectory lacks are dropped, and the resolved config lists
// the views drawn, so that `run DIR/config.yaml` runs again.
TEST_F(PerceptionCli, SnapshotViewsMustBeOnTheTrajectory) {
  const auto c = WriteConfig(Config("experiment: {plots: false}\n"));
  std::string out;
  for (const auto& [views, message] : std::vector<std::pair<std::string, std::string>>{
           {"[1,3]", "experiment.snapshot_views[1]: view 3 is beyond the trajectory's 3 views"},
           {"[-1]", "experiment.snapshot_views[0]: -1 is not a view index"},
           {"[0.5]", "experiment.snapshot_views[0]: 0.5 is not a view index"}}) {
    EXPECT_EQ(RunCli("run " + c.string() + " --set experiment.snapshot_views=" + views + " --out " + (dir_ / "o").string(), &out), 2);
    EXPECT_NE(out.find(message), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir_ / "o"));
  }
  ASSERT_EQ(RunCli("run " + c.string() + " --set experiment.snapshot_views=[2] --out " + (dir_ / "given").string(), &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir_ / "given" / "snapshots" / "view_002.png"));
  ASSERT_EQ(RunCli("run " + c.string() + " --out " + (dir_ / "defaults").string(), &out), 0) << out;
  EXPECT_NE(ReadFile(dir_ / "defaults" / "config.yaml").find("snapshot_views: []"), std::string::npos);
  ASSERT_EQ(RunCli("run " + (dir_ / "defaults" / "config.yaml").string() + " --out " + (dir_ / "again").string(), &out), 0)
      << out;
}

// --out naming an existing file (not a folder) is a setup error for every command that writes a
// result, and the file is left as it was: it used to be replaced by the result folder. A command
// line CLI11 cannot parse exits 2 as well, not with CLI11's own codes (105, 106).
TEST_F(PerceptionCli, OutputNamingAFileAndBadCommandLinesAreSetupErrors) {
  const fs::path seq = Record(/*frame_pcds=*/true);
  const fs::path file = dir_ / "a_file";
  std::ofstream(file) << "keep\n";
  const std::string render = WriteConfig(Config(), "render.yaml").string();
  const std::string run = WriteConfig(Config("experiment: {plots: false}\n"), "run.yaml").string();
  const std::string pcd = (seq / "clouds" / "0.000000.pcd").string();
  std::string out;
  for (const std::string& command : {"render " + render, "run " + run, "extract " + pcd, "fuse " + seq.string(),
                                     "bench perception --config " + render + " --frames 1 --backend segment.organized"}) {
    EXPECT_EQ(RunCli(command + " --out " + file.string(), &out), 2) << command << "\n" << out;
    EXPECT_NE(out.find("--out " + file.string() + " exists and is not a folder"), std::string::npos) << out;
    EXPECT_EQ(ReadFile(file), "keep\n") << command;
    // A folder under that file cannot be made: a setup error too, before any work (it exited 1
    // after the setup, when the staging folder was made).
    const std::string under = (file / "result").string();
    EXPECT_EQ(RunCli(command + " --out " + under, &out), 2) << command << "\n" << out;
    EXPECT_NE(out.find("--out " + under + ": cannot make the folder " + file.string()), std::string::npos) << out;
    EXPECT_EQ(ReadFile(file), "keep\n") << command;
  }
  // A result replaces its folder whole: so only an older result or an empty folder. `--out .`
  // removed every file of the working folder; a folder of other files is refused as well, and
  // both keep their files. An older result (its .primscene marker) is replaced.
  const fs::path work = dir_ / "work", other = dir_ / "other";
  fs::create_directories(work);
  fs::create_directories(other);
  std::ofstream(work / "keep.txt") << "keep\n";
  std::ofstream(other / "keep.txt") << "keep\n";
  EXPECT_EQ(RunCli("extract " + pcd + " --out .", &out, "cd " + work.string() + " &&"), 2) << out;
  EXPECT_NE(out.find("--out . is the working folder or holds it"), std::string::npos) << out;
  EXPECT_EQ(RunCli("extract " + pcd + " --out " + other.string(), &out), 2) << out;
  EXPECT_NE(out.find("--out " + other.string() + " is a folder that holds no primscene result"), std::string::npos)
      << out;
  EXPECT_EQ(ReadFile(work / "keep.txt"), "keep\n");
  EXPECT_EQ(ReadFile(other / "keep.txt"), "keep\n");
  const fs::path result = dir_ / "result";
  for (int run = 0; run < 2; ++run) EXPECT_EQ(RunCli("extract " + pcd + " --out " + result.string(), &out), 0) << out;
  EXPECT_TRUE(fs::exists(result / ".primscene"));
  // A result folder that is or holds the input: the recording (itself a result) would have been
  // replaced by what was extracted from it.
  for (const std::string command : {"extract", "fuse"})
    for (const fs::path& target : {seq, dir_}) {
      EXPECT_EQ(RunCli(command + " " + seq.string() + " --out " + target.string(), &out), 2) << out;
      EXPECT_NE(out.find("--out " + target.string() + " holds the input " + seq.string()), std::string::npos) << out;
    }
  EXPECT_TRUE(fs::exists(seq / "depth.txt"));
  for (const char* command : {"bench fusion --frames 0", "run --bogus", "", "bench perception --frames abc"}) {
    EXPECT_EQ(RunCli(command, &out), 2) << command << "\n" << out;
    EXPECT_NE(out.find("Run with --help"), std::string::npos) << out;
  }
  EXPECT_EQ(RunCli("--help", &out), 0);
}

// fuse's ground_truth must carry the points' segments in a label field: without it every point was
// segment 0 and the indices were computed on that without a word.
// A depth-only recording (no rgb.txt, or an empty one) runs without colour edges: `extract` and
// `fuse` say so, unless the colour edges are off; they ran without a word.
TEST_F(PerceptionCli, DepthOnlyRecordingsAreNoted) {
  const fs::path seq = Record();
  std::string out;
  const std::string note = "note: " + seq.string() + " has no colour images";
  ASSERT_EQ(RunCli("extract " + seq.string() + " --out " + (dir_ / "a").string(), &out), 0) << out;
  EXPECT_EQ(out.find(note), std::string::npos) << out;
  fs::remove(seq / "rgb.txt");
  ASSERT_EQ(RunCli("extract " + seq.string() + " --out " + (dir_ / "a").string(), &out), 0) << out;
  EXPECT_NE(out.find(note), std::string::npos) << out;
  std::ofstream(seq / "rgb.txt") << "# colour images: none\n";
  ASSERT_EQ(RunCli("fuse " + seq.string() + " --out " + (dir_ / "f").string(), &out), 0) << out;
  EXPECT_NE(out.find(note), std::string::npos) << out;
  ASSERT_EQ(RunCli("extract " + seq.string() + " --set perception.preprocess.colour_edges.enabled=false --out " +
                       (dir_ / "a").string(),
                   &out),
            0)
      << out;
  EXPECT_EQ(out.find(note), std::string::npos) << out;
}

TEST_F(PerceptionCli, FuseGroundTruthNeedsItsLabels) {
  const fs::path seq = Record();
  pcl::PointCloud<pcl::PointXYZ> bare;
  for (int i = 0; i < 10; ++i) bare.push_back(pcl::PointXYZ(0.1f * i, 0, 1));
  const fs::path unlabelled = dir_ / "unlabelled.pcd";
  ASSERT_EQ(pcl::io::savePCDFileBinary(unlabelled.string(), bare), 0);
  std::string out;
  EXPECT_EQ(RunCli("fuse " + seq.string() + " --set ground_truth=" + unlabelled.string() + " --out " + (dir_ / "o").string(), &out), 2);
  EXPECT_NE(out.find("ground_truth: " + unlabelled.string() + " has no label field"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
  // A label field with no segment in it (every label 0 = none, or no points at all: that file was
  // said to have no label field) scored "0.000 over 0 ground-truth segments" as if it were a score.
  pcl::PointCloud<pcl::PointXYZL> none, empty;
  for (int i = 0; i < 10; ++i) none.push_back(pcl::PointXYZL(0.1f * i, 0, 1, 0));
  const fs::path zero_labels = dir_ / "zero_labels.pcd", no_points = dir_ / "no_points.pcd";
  ASSERT_EQ(pcl::io::savePCDFileASCII(zero_labels.string(), none), 0);
  { std::ofstream(no_points) << "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                                 "WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n"; }
  for (const fs::path& gt : {zero_labels, no_points}) {
    EXPECT_EQ(RunCli("fuse " + seq.string() + " --set ground_truth=" + gt.string() + " --out " + (dir_ / "o").string(), &out), 2);
    EXPECT_NE(out.find("ground_truth: " + gt.string() + " has no finite point with a label > 0"), std::string::npos)
        << out;
    EXPECT_FALSE(fs::exists(dir_ / "o"));
  }
  EXPECT_EQ(RunCli("fuse " + seq.string() + " --set ground_truth=" + (seq / "gt_cloud.pcd").string() + " --out " +
                       (dir_ / "ok").string(), &out), 0) << out;
  EXPECT_NE(out.find("final: InlierIndex"), std::string::npos) << out;
  EXPECT_EQ(out.find("are not finite"), std::string::npos) << out;
  // Points without finite coordinates are left out of the scores, and that is said.
  pcl::PointCloud<pcl::PointXYZL> gt;
  ASSERT_EQ(pcl::io::loadPCDFile((seq / "gt_cloud.pcd").string(), gt), 0);
  for (size_t i = 0; i < gt.size(); i += 4) gt[i].x = std::numeric_limits<float>::quiet_NaN();
  const fs::path part_nan = dir_ / "part_nan.pcd";
  ASSERT_EQ(pcl::io::savePCDFileBinary(part_nan.string(), gt), 0);
  EXPECT_EQ(RunCli("fuse " + seq.string() + " --set ground_truth=" + part_nan.string() + " --out " + (dir_ / "ok").string(),
                   &out), 0) << out;
  EXPECT_NE(out.find("note: ground_truth: " + std::to_string((gt.size() + 3) / 4) + " of " + std::to_string(gt.size()) +
                     " points of " + part_nan.string() + " are not finite"),
            std::string::npos)
      << out;
}

// A recorded sequence with a malformed pose file: `extract` and `fuse` name the file, its line and
// the field, exit 2 and write nothing (a number that is not one aborted both, a NaN went through).
TEST_F(PerceptionCli, MalformedPosesAreSetupErrorsWithNoOutput) {
  const fs::path seq = Record();
  const fs::path gt = seq / "groundtruth.txt";
  const std::string text = ReadFile(gt);
  for (const auto& [bad, needle] : std::vector<std::pair<std::string, std::string>>{
           {"0.000000 abc", "groundtruth.txt:4: tx 'abc' is not a number"},
           {"0.000000 nan", "groundtruth.txt:4: tx 'nan' is not finite"}}) {
    // Line 4 (after three comment lines) is frame 0's pose: its tx replaced.
    const size_t at = text.find("\n0.000000 ") + 1;
    ASSERT_NE(at, 0u);
    std::string edited = text;
    edited.replace(at, text.find(' ', text.find(' ', at) + 1) - at, bad);
    std::ofstream(gt) << edited;
    for (const char* command : {"extract", "fuse"}) {
      std::string out;
      EXPECT_EQ(RunCli(std::string(command) + " " + seq.string() + " --out " + (dir_ / "o").string(), &out), 2) << out;
      EXPECT_NE(out.find(needle), std::string::npos) << command << ":\n" << out;
      EXPECT_FALSE(fs::exists(dir_ / "o")) << command;
    }
  }
}

// primscene's segments PCD (binary: x y z float, segment primitive int32): per point, whether a
// segment or a primitive holds it.
std::vector<bool> HeldPoints(const fs::path& path) {
  const std::string bytes = ReadFile(path);
  const std::string marker = "DATA binary\n";
  const size_t body = bytes.find(marker);
  EXPECT_NE(body, std::string::npos) << path;
  std::vector<bool> held;
  if (body == std::string::npos) return held;
  for (size_t at = body + marker.size(); at + 20 <= bytes.size(); at += 20) {
    int32_t segment = 0, primitive = 0;
    std::memcpy(&segment, bytes.data() + at + 12, 4);
    std::memcpy(&primitive, bytes.data() + at + 16, 4);
    held.push_back(segment >= 0 || primitive >= 0);
  }
  return held;
}

// The robot's arm-link boxes travel with a recorded sequence (arm_boxes.txt, in the camera frame):
// `extract` on the folder removes the arms as it does on the simulator's frames, and without the
// filter the arms' pixels go into segments and primitives.
TEST_F(PerceptionCli, ArmBoxesTravelWithARecordedSequence) {
  // tabletop.yaml's arms and first two views.
  const auto c = WriteConfig("seed: 1\nscene:\n  model: " + std::string(PRIMSCENE_MODELS_DIR) +
                                 "/tabletop.xml\nsensor:\n  noise:\n    enabled: true\n"
                                 "trajectory:\n  fixed_joints_deg: {arm_l_shoulder_pitch: -75, arm_l_shoulder_roll: -15, "
                                 "arm_l_elbow: 30, arm_l_wrist: 15, arm_r_shoulder_pitch: -75, arm_r_shoulder_roll: 15, "
                                 "arm_r_elbow: 30, arm_r_wrist: 15}\n"
                                 "  keyframes:\n    - {view: 0, neck: [-25, 40, 0]}\n    - {view: 1, neck: [25, 40, 0]}\n"
                                 "export: {frame_pcds: true}\n",
                             "arms.yaml");
  std::string out;
  ASSERT_EQ(RunCli("render " + c.string() + " --quiet --out " + (dir_ / "seq").string(), &out), 0) << out;
  const std::string boxes = ReadFile(dir_ / "seq" / "arm_boxes.txt");
  EXPECT_EQ(std::count(boxes.begin(), boxes.end(), '\n'), 3 + 2 * 6) << boxes;  // 6 links a view
  // Points removed per frame, from the summary lines ("N points in arm boxes").
  auto removed = [&](const std::string& text) {
    std::vector<int> n;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      const size_t at = line.find(" points in arm boxes");
      if (at == std::string::npos) continue;
      const size_t start = line.rfind(' ', at - 1) + 1;
      n.push_back(std::stoi(line.substr(start, at - start)));
    }
    return n;
  };
  ASSERT_EQ(RunCli("extract " + c.string() + " --out " + (dir_ / "sim").string(), &out), 0) << out;
  const std::vector<int> in_sim = removed(out);
  ASSERT_EQ(RunCli("extract " + (dir_ / "seq").string() + " --out " + (dir_ / "rec").string(), &out), 0) << out;
  const std::vector<int> in_recording = removed(out);
  ASSERT_EQ(in_sim.size(), 2u) << out;
  ASSERT_EQ(in_recording.size(), 2u) << out;
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_GT(in_sim[i], 500) << "view " << i;
    // The recording's depth is rounded to 0.2 mm and its box poses to 1 um.
    EXPECT_NEAR(in_recording[i], in_sim[i], 0.01 * in_sim[i]) << "view " << i;
  }
  ASSERT_EQ(RunCli("extract " + (dir_ / "seq").string() + " --set perception.preprocess.arm_boxes.enabled=false --out " +
                       (dir_ / "off").string(),
                   &out),
            0)
      << out;
  EXPECT_TRUE(removed(out).empty()) << out;
  // One recorded cloud (view 0's PCD, its VIEWPOINT the camera) with view 0's boxes
  // (cloud.arm_boxes_file): the same points removed as from the folder's frame 0.
  std::string view0;
  {
    std::istringstream in(boxes);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("0.000000 ", 0) == 0) view0 += line + "\n";
  }
  std::ofstream(dir_ / "view0_boxes.txt") << view0;
  const std::string pcd = (dir_ / "seq" / "clouds" / "0.000000.pcd").string();
  ASSERT_EQ(RunCli("extract " + pcd + " --set cloud.arm_boxes_file=" + (dir_ / "view0_boxes.txt").string() + " --out " +
                       (dir_ / "pcd").string(),
                   &out),
            0)
      << out;
  ASSERT_EQ(removed(out).size(), 1u) << out;
  EXPECT_EQ(removed(out)[0], in_recording[0]) << out;
  // The whole file holds two timestamps: a single cloud takes one; a missing file is named.
  EXPECT_EQ(RunCli("extract " + pcd + " --set cloud.arm_boxes_file=" + (dir_ / "seq" / "arm_boxes.txt").string() +
                       " --out " + (dir_ / "bad").string(),
                   &out),
            2);
  EXPECT_NE(out.find("2 timestamps"), std::string::npos) << out;
  EXPECT_EQ(RunCli("extract " + pcd + " --set cloud.arm_boxes_file=" + (dir_ / "none.txt").string() + " --out " +
                       (dir_ / "bad").string(),
                   &out),
            2);
  EXPECT_NE(out.find((dir_ / "none.txt").string()), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
  // The robot's pixels (label 1) that a segment or a primitive holds, with the boxes and without.
  for (const char* stamp : {"0.000000", "1.000000"}) {
    const cv::Mat labels = cv::imread((dir_ / "seq" / "labels" / (std::string(stamp) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(labels.type(), CV_16UC1);
    const auto with = HeldPoints(dir_ / "rec" / "segments" / (std::string(stamp) + ".pcd"));
    const auto without = HeldPoints(dir_ / "off" / "segments" / (std::string(stamp) + ".pcd"));
    ASSERT_EQ(with.size(), labels.total());
    ASSERT_EQ(without.size(), labels.total());
    int robot = 0, held_with = 0, held_without = 0;
    for (size_t k = 0; k < labels.total(); ++k) {
      if (labels.at<uint16_t>(static_cast<int>(k)) != 1) continue;
      ++robot;
      held_with += with[k];
      held_without += without[k];
    }
    std::printf("[ view %s ] robot pixels %d, in segments or primitives with the arm boxes %d, without %d\n", stamp, robot, held_with,
                held_without);
    EXPECT_GT(robot, 2000) << stamp;
    EXPECT_LT(held_with, 0.01 * robot) << stamp;
    // Without the filter 5811 / 5988 and 5872 / 6052 (2026-12-24); 629 and 690 with PCL's plain
    // z^2 cluster threshold (cluster_min_distance_m 0), under which the arms, at about 0.5 m, broke
    // into parts smaller than min_cluster_points.
    EXPECT_GT(held_without, 0.8 * robot) << stamp;
  }
}

// `bench supervoxels` times both supervoxel implementations on the same frames and checks that
// their results are the same to the bit on every one.
TEST_F(PerceptionCli, BenchSupervoxelsFindsBothImplementationsIdentical) {
  std::string out;
  const auto c = WriteConfig(Config());
  ASSERT_EQ(RunCli("bench supervoxels --config " + c.string() + " --frames 2", &out), 0) << out;
  EXPECT_NE(out.find("identical results: 2 / 2 frames"), std::string::npos) << out;
  EXPECT_NE(out.find("own (flat arrays)"), std::string::npos) << out;
  EXPECT_NE(out.find("pcl (SupervoxelClustering)"), std::string::npos) << out;
}

}  // namespace
}  // namespace primscene::sim
