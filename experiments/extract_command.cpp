// primscene extract INPUT: the perception front end on one input, frame by frame. INPUT is a
// PCD/PLY file (its arm boxes from cloud.arm_boxes_file), a TUM RGB-D folder (from its
// arm_boxes.txt), or a render config (the frames are simulated). Writes
// primitives.json (per frame: status and primitives) and segments.pcd / segments/<stamp>.pcd
// (every input point with its segment and primitive id), and prints one line per frame.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "commands.h"
#include "perception_loop.h"
#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/core/staging_dir.h"
#include "primscene/perception/fusion/primitive_json.h"
#include "primscene/perception/io/cloud_io.h"
#include "primscene/perception/io/tum_reader.h"
#include "primscene/sim/sim_error.h"
#include "primscene/sim/simulator.h"

namespace primscene::cli {
namespace fs = std::filesystem;
namespace {

// Binary PCD with x y z (float) and segment primitive (int32), one row per input point (NaN
// points keep their place, so an organized input stays organized).
void WriteSegmentsPcd(const std::string& path, const perception::LabelledCloud& cloud,
                      const perception::ExtractionResult& r) {
  const std::string tmp = path + ".tmp";
  std::ofstream f(tmp, std::ios::binary);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << "# .PCD v0.7 - primscene segments\nVERSION 0.7\nFIELDS x y z segment primitive\nSIZE 4 4 4 4 4\n"
    << "TYPE F F F I I\nCOUNT 1 1 1 1 1\nWIDTH " << cloud.width << "\nHEIGHT " << cloud.height
    << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << cloud.size() << "\nDATA binary\n";
  // The rows go out in one write: one stream call per field took longer than the extraction.
  constexpr size_t kRow = 5 * 4;
  std::vector<char> rows(cloud.size() * kRow);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    const int32_t seg = i < r.point_segment.size() ? r.point_segment[i] : -1;
    const int32_t prim = i < r.point_primitive.size() ? r.point_primitive[i] : -1;
    char* row = rows.data() + i * kRow;
    std::memcpy(row, &p.x, 4);
    std::memcpy(row + 4, &p.y, 4);
    std::memcpy(row + 8, &p.z, 4);
    std::memcpy(row + 12, &seg, 4);
    std::memcpy(row + 16, &prim, 4);
  }
  f.write(rows.data(), static_cast<std::streamsize>(rows.size()));
  f.close();
  if (!f) throw std::runtime_error("cannot write " + path + " (write failed)");
  fs::rename(tmp, path);
}

// The sensor pose of a PCD's VIEWPOINT (identity for PLY files and clouds without one).
Eigen::Isometry3d CloudPose(const perception::LabelledCloud& cloud) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = cloud.sensor_orientation_.normalized().toRotationMatrix().cast<double>();
  T.translation() = cloud.sensor_origin_.head<3>().cast<double>();
  return T;
}

std::string Summary(const perception::ExtractionResult& r) {
  int counts[5] = {0, 0, 0, 0, 0};
  for (const auto& p : r.primitives) counts[static_cast<int>(p.type)]++;
  char buf[448];
  // fit.shift_refit's and fit.gravity_prior's planes, each only when it changed some (both are off
  // by default).
  std::string aligned;
  if (r.shift_refitted > 0) aligned += ", " + std::to_string(r.shift_refitted) + " refitted for shifts";
  if (r.gravity_aligned > 0) aligned += ", " + std::to_string(r.gravity_aligned) + " aligned with gravity";
  if (r.manhattan_aligned > 0) aligned += " (" + std::to_string(r.manhattan_aligned) + " of them with the frame's walls)";
  // The points preprocess.arm_boxes and crop_sphere removed, each only when it removed some.
  std::string removed;
  if (r.removed_by_arm > 0) removed += std::to_string(r.removed_by_arm) + " points in arm boxes, ";
  if (r.removed_by_crop > 0) removed += std::to_string(r.removed_by_crop) + " points cropped, ";
  std::snprintf(buf, sizeof buf,
                "%3d segments (%d residual), %3zu primitives (%d planes%s, %d cylinders, %d spheres, %d cones), %s"
                "%6.1f ms [preprocess %.1f, segment %.1f, fit %.1f] %s%s%s",
                r.segment_count, r.residual_segments, r.primitives.size(), counts[1], aligned.c_str(), counts[2], counts[3],
                counts[4], removed.c_str(), r.preprocess_ms + r.segment_ms + r.fit_ms, r.preprocess_ms, r.segment_ms,
                r.fit_ms, perception::ToString(r.status), r.reason.empty() ? "" : ": ", r.reason.c_str());
  return buf;
}

}  // namespace

int RunExtract(const ExtractOptions& options) {
  const fs::path input(options.input);
  const bool is_config = input.extension() == ".yaml" || input.extension() == ".yml";
  const bool is_tum = fs::is_directory(input);
  const bool is_cloud = perception::IsCloudFileName(options.input);  // .pcd / .ply in any case
  perception::ExtractionConfig config;
  perception::TumReaderConfig tum_config;
  std::unique_ptr<sim::Simulator> simulator;
  std::unique_ptr<perception::TumSequence> tum;
  std::vector<perception::ArmBox> single_arms;
  perception::LabelledCloud::Ptr single;
  pcl::PointCloud<pcl::Normal> single_normals;  // a PCD/PLY input's own normals (normals.method file)
  std::string cloud_arm_boxes;  // cloud.arm_boxes_file: the arm boxes of a PCD/PLY input
  YAML::Node resolved;
  try {
    if (!fs::exists(input)) throw ConfigError("input not found: " + options.input);
    if (!is_config && !is_tum && !is_cloud)
      throw ConfigError(options.input + ": expected a .pcd/.ply file, a TUM RGB-D folder or a .yaml render config");
    if (is_config && !options.config.empty())
      throw ConfigError("--config: the render config " + options.input + " is the config; put perception settings there");
    const std::string config_file = is_config ? options.input : options.config;
    ConfigReader reader = OpenConfig(config_file, options.overrides);
    sim::SimConfig sim_config;
    if (is_config) Read(reader, &sim_config);
    // The whole perception side is read (and checked), so an experiment or fuse config works as is;
    // extract uses only its front end.
    PerceptionSettings settings;
    Read(reader, sim_config.seed, &settings);
    config = settings.extraction;
    if (is_config) reader.Raw("experiment");
    if (is_tum) {
      ConfigReader t = reader.Child("tum");
      Read(t, &tum_config);
    }
    if (is_cloud) {
      ConfigReader c = reader.Child("cloud");
      c.ReadPath("arm_boxes_file", &cloud_arm_boxes, "");  // relative to the working directory
    }
    reader.Finish();
    resolved = reader.Resolved();
    for (const auto& p : perception::Validate(config)) throw ConfigError(p + " (" + reader.Origin() + ")");
    const bool file_normals = config.preprocess.normals.enabled && config.preprocess.normals.method == "file";
    if (file_normals && !is_cloud)
      throw ConfigError("perception.preprocess.normals.method: file needs a PCD/PLY input with normals, not " +
                        options.input + " (" + reader.Source("perception.preprocess.normals.method") + ")");
    if (is_config) simulator = std::make_unique<sim::Simulator>(sim_config);
    // Open the input before anything is written, so a bad file leaves no output.
    // segment.labels needs the input's labels (a render config always has them).
    if (is_tum) {
      tum = std::make_unique<perception::TumSequence>(perception::TumSequence::Open(options.input, tum_config));
      resolved["tum"]["depth_scale"] = tum->depth_scale();  // the one used: camera.yaml's when it gives one
      RequireLabelsForCeiling(config.segmenter, options.input, tum->has_labels(), LabelsMissing(*tum));
      NoteFramesWithoutColour("primscene extract", *tum, tum_config, config.preprocess.colour_edges.enabled);
    }
    if (is_cloud) {
      perception::CloudFileInfo info;
      single = perception::ReadCloud(options.input, &single_normals, &info);
      if (file_normals && !info.has_normals)
        throw ConfigError(options.input + ": perception.preprocess.normals.method is file but the file has no "
                          "normal_x normal_y normal_z fields");
      RequireLabelsForCeiling(config.segmenter, options.input, info.has_label, "label field");
      if (!cloud_arm_boxes.empty()) single_arms = perception::ReadCloudArmBoxes(cloud_arm_boxes, CloudPose(*single));
    }
  } catch (const std::runtime_error& e) {  // ConfigError, sim::SimError, an unreadable input: a setup error
    std::fprintf(stderr, "primscene extract: %s\n", e.what());
    return kExitSetup;
  }
  const std::string out_dir = options.out_dir.empty() ? "results/extract_" + input.stem().string() : options.out_dir;
  if (!OutputFolderUsable("primscene extract", out_dir, {options.input, cloud_arm_boxes})) return kExitSetup;
  try {
    StagingDir dir(out_dir);
    nlohmann::json frames = nlohmann::json::array();
    const size_t n = is_cloud ? 1 : is_tum ? tum->size() : simulator->num_views();
    if (n > 1) fs::create_directories(dir.File("segments"));
    sim::SimFrame sim_frame;
    std::set<std::string> segment_files;
    // The label images only for segment.labels (the ceiling); every other segmenter gets a cloud
    // without them.
    const bool ceiling = perception::ReadsPointLabels(config.segmenter);
    for (size_t i = 0; i < n; ++i) {
      perception::LabelledCloud::Ptr cloud;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      std::vector<perception::ArmBox> arms;
      double stamp = 0;
      if (is_cloud) {
        // The sensor pose comes from the PCD VIEWPOINT (identity for PLY files and clouds without one).
        cloud = single;
        T = CloudPose(*single);
        arms = single_arms;
      } else if (is_tum) {
        cv::Mat labels;
        const auto frame = tum->Load(i, ceiling ? &labels : nullptr);
        cloud = perception::MakeOrganizedCloud(frame, ceiling ? &labels : nullptr);
        T = frame.T_world_camera;
        stamp = frame.stamp_s;
        arms = tum->ArmBoxes(i);
      } else {
        simulator->Render(i, &sim_frame);
        // The rendered labels only for segment.labels (the ceiling), as in `run` and the bench.
        cloud = perception::MakeOrganizedCloud(
            sim_frame.frame, ceiling ? &sim_frame.labels : nullptr);
        T = sim_frame.frame.T_world_camera;
        stamp = sim_frame.frame.stamp_s;
        arms = sim_frame.ArmBoxes();
      }
      const auto result = perception::Extract(*cloud, T, arms, config, stamp, is_cloud ? &single_normals : nullptr);
      nlohmann::json f;
      f["index"] = i;
      f["stamp_s"] = stamp;
      f["status"] = perception::ToString(result.status);
      f["reason"] = result.reason;
      f["segments"] = result.segment_count;
      f["primitives"] = perception::PrimitivesToJson(result.primitives, /*with_inliers=*/false).at("primitives");
      frames.push_back(f);
      char stamp_name[64];
      std::snprintf(stamp_name, sizeof stamp_name, "%.6f", stamp);
      // Two frames whose stamps print alike (equal to 6 decimals) would write one file: the later
      // takes its frame index as a suffix.
      std::string file_name = stamp_name;
      if (!segment_files.insert(file_name).second) {
        file_name += "_" + std::to_string(i);
        segment_files.insert(file_name);
      }
      WriteSegmentsPcd(n > 1 ? dir.File("segments/" + file_name + ".pcd") : dir.File("segments.pcd"),
                       *cloud, result);
      std::printf("frame %3zu (%s s): %s\n", i, stamp_name, Summary(result).c_str());
    }
    nlohmann::json out;
    out["input"] = options.input;
    out["segmenter"] = config.segmenter;
    out["frames"] = frames;
    WriteTextFile(dir.File("primitives.json"), out.dump(1) + "\n");
    WriteYamlFile(resolved, dir.File("config.yaml"));
    dir.Commit();
    std::printf("wrote %s\n", out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "primscene extract: %s\n", e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace primscene::cli
