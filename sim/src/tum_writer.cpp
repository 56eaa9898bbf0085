#include "primscene/sim/tum_writer.h"

#include <pcl/io/pcd_io.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/sim/sim_error.h"

namespace fs = std::filesystem;

namespace primscene::sim {

uint16_t EncodeDepth(float z_m, double depth_scale) {
  if (!std::isfinite(z_m) || z_m <= 0) return 0;
  const double v = std::round(z_m * depth_scale);
  return v >= 65535.0 ? 0 : static_cast<uint16_t>(v);
}

std::string StampName(double stamp_s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", stamp_s);
  return buf;
}

// "timestamp tx ty tz qx qy qz qw" of a TUM pose line, without its newline.
static std::string PoseFields(double stamp, const Eigen::Isometry3d& T) {
  const auto p = perception::TumPose::FromIsometry(stamp, T);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f", stamp, p.t.x(), p.t.y(), p.t.z(), p.q.x(),
                p.q.y(), p.q.z(), p.q.w());
  return buf;
}

static std::string PoseLine(double stamp, const Eigen::Isometry3d& T) { return PoseFields(stamp, T) + "\n"; }

// One arm-link box of arm_boxes.txt (see perception/io/tum_reader.h): its pose in the camera
// optical frame, its half extents, its name.
static std::string ArmBoxLine(double stamp, const Eigen::Isometry3d& T_camera_box, const LinkBox& box) {
  char half[96];
  std::snprintf(half, sizeof half, " %.6f %.6f %.6f ", box.half_extents_m.x(), box.half_extents_m.y(),
                box.half_extents_m.z());
  return PoseFields(stamp, T_camera_box) + half + box.name + "\n";
}

TumWriter::TumWriter(std::string out_dir, bool frame_pcds, bool write_reported_poses)
    : dir_(out_dir), frame_pcds_(frame_pcds), reported_(write_reported_poses) {
  const std::string staging = dir_.path();
  std::error_code ec;
  for (const char* sub : {"rgb", "depth", "labels"}) fs::create_directories(fs::path(staging) / sub, ec);
  if (frame_pcds_) fs::create_directories(fs::path(staging) / "clouds", ec);
  if (ec) throw SimError("cannot create output folder " + staging + ": " + ec.message());
  auto open = [&](std::ofstream& f, const char* name, const char* header) {
    f.open(fs::path(staging) / name);
    if (!f) throw SimError("cannot write " + (fs::path(staging) / name).string());
    f << header;
  };
  open(rgb_txt_, "rgb.txt", "# color images\n# file: 'primscene'\n# timestamp filename\n");
  open(depth_txt_, "depth.txt", "# depth maps\n# file: 'primscene'\n# timestamp filename\n");
  open(labels_txt_, "labels.txt", "# surface label images (16-bit, see surfaces.json)\n# file: 'primscene'\n# timestamp filename\n");
  open(gt_txt_, "groundtruth.txt", "# ground truth trajectory (camera optical frame in the world)\n# file: 'primscene'\n# timestamp tx ty tz qx qy qz qw\n");
  if (reported_)
    open(reported_txt_, "reported_poses.txt", "# camera poses as reported to perception (with registration drift)\n# file: 'primscene'\n# timestamp tx ty tz qx qy qz qw\n");
}

void TumWriter::Add(const SimFrame& f) {
  const std::string stamp = StampName(f.frame.stamp_s);
  const fs::path dir(dir_.path());
  cv::Mat depth16(f.frame.depth_m.rows, f.frame.depth_m.cols, CV_16UC1);
  for (int v = 0; v < depth16.rows; ++v) {
    const float* src = f.frame.depth_m.ptr<float>(v);
    uint16_t* dst = depth16.ptr<uint16_t>(v);
    for (int u = 0; u < depth16.cols; ++u) dst[u] = EncodeDepth(src[u]);
  }
  // PNG compression level 1: 3-4x faster than the default for a few percent more bytes.
  const std::vector<int> png{cv::IMWRITE_PNG_COMPRESSION, 1};
  auto write = [&](const std::string& rel, const cv::Mat& img) {
    if (!cv::imwrite((dir / rel).string(), img, png)) throw SimError("cannot write " + (dir / rel).string());
  };
  write("depth/" + stamp + ".png", depth16);
  write("labels/" + stamp + ".png", f.labels);
  depth_txt_ << stamp << " depth/" << stamp << ".png\n";
  labels_txt_ << stamp << " labels/" << stamp << ".png\n";
  if (!f.frame.bgr.empty()) {
    write("rgb/" + stamp + ".png", f.frame.bgr);
    rgb_txt_ << stamp << " rgb/" << stamp << ".png\n";
    has_rgb_ = true;
  }
  gt_txt_ << PoseLine(f.frame.stamp_s, f.T_world_camera_true);
  if (reported_) reported_txt_ << PoseLine(f.frame.stamp_s, f.frame.T_world_camera);
  // The arm boxes relative to the true camera: what the robot's kinematics gives.
  if (!f.arm_boxes.empty()) {
    if (!arm_txt_.is_open()) {
      arm_txt_.open(dir / "arm_boxes.txt");
      if (!arm_txt_) throw SimError("cannot write " + (dir / "arm_boxes.txt").string());
      arm_txt_ << "# arm-link boxes (centre and axes in the camera optical frame, half extents in m)\n"
                  "# file: 'primscene'\n# timestamp tx ty tz qx qy qz qw hx hy hz name\n";
    }
    const Eigen::Isometry3d T_camera_world = f.T_world_camera_true.inverse();
    for (const auto& box : f.arm_boxes) arm_txt_ << ArmBoxLine(f.frame.stamp_s, T_camera_world * box.T_world_box, box);
  }
  if (frame_pcds_) {
    // The cloud of exactly what the files hold: quantised depth as the PNG stores it.
    perception::RgbdFrame q = f.frame;
    q.depth_m = f.frame.depth_m.clone();
    for (int v = 0; v < q.depth_m.rows; ++v)
      for (int u = 0; u < q.depth_m.cols; ++u) {
        const uint16_t d = depth16.at<uint16_t>(v, u);
        q.depth_m.at<float>(v, u) = d == 0 ? NAN : static_cast<float>(d) * static_cast<float>(1.0 / kTumDepthScale);
      }
    const auto cloud = perception::MakeOrganizedCloud(q, &f.labels);
    // VIEWPOINT = the camera's pose in the cloud's (world) frame, so readers know the sensor.
    const Eigen::Isometry3d& T = f.frame.T_world_camera;
    cloud->sensor_origin_ = Eigen::Vector4f(T.translation().x(), T.translation().y(), T.translation().z(), 0);
    cloud->sensor_orientation_ = Eigen::Quaternionf(T.linear().cast<float>()).normalized();
    if (pcl::io::savePCDFileBinary((dir / "clouds" / (stamp + ".pcd")).string(), *cloud) != 0)
      throw SimError("cannot write " + (dir / "clouds" / (stamp + ".pcd")).string());
  }
}

void TumWriter::Commit(const Scene& scene, const GroundTruthCloud& gt, const YAML::Node& resolved_config) {
  const fs::path dir(dir_.path());
  const std::pair<std::ofstream*, const char*> indices[] = {
      {&rgb_txt_, "rgb.txt"},           {&depth_txt_, "depth.txt"},
      {&labels_txt_, "labels.txt"},     {&gt_txt_, "groundtruth.txt"},
      {&reported_txt_, "reported_poses.txt"}, {&arm_txt_, "arm_boxes.txt"}};
  for (const auto& [f, name] : indices)
    if (f->is_open()) FinishFile(*f, (dir / name).string());
  if (!has_rgb_) fs::remove(dir / "rgb.txt");
  const perception::Intrinsics K = scene.intrinsics();
  {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "# pinhole intrinsics of the depth/colour images (registered, no distortion)\n"
                  "fx: %.17g\nfy: %.17g\ncx: %.17g\ncy: %.17g\nwidth: %d\nheight: %d\ndepth_scale: %g\n",
                  K.fx_px, K.fy_px, K.cx_px, K.cy_px, K.width_px, K.height_px, kTumDepthScale);
    WriteTextFile((dir / "camera.yaml").string(), buf);
  }
  {
    nlohmann::json j;
    j["robot_label"] = kRobotLabel;
    j["no_label"] = kNoLabel;
    j["surfaces"] = nlohmann::json::array();
    for (const auto& s : scene.surfaces()) j["surfaces"].push_back(ToJson(s));
    WriteTextFile((dir / "surfaces.json").string(), j.dump(1) + "\n");
  }
  {
    const auto cloud = gt.ToCloud();
    if (cloud.empty()) throw SimError("the ground-truth cloud is empty: no scene surface was seen by any view");
    if (pcl::io::savePCDFileBinary((dir / "gt_cloud.pcd").string(), cloud) != 0)
      throw SimError("cannot write " + (dir / "gt_cloud.pcd").string());
  }
  {
    std::ofstream cov(dir / "coverage.csv");
    cov << "view,gt_voxels_seen,fraction_of_final\n";
    const auto& h = gt.history();
    for (size_t i = 0; i < h.size(); ++i) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "%zu,%zu,%.6f\n", i, h[i], h.back() ? double(h[i]) / h.back() : 0.0);
      cov << buf;
    }
    FinishFile(cov, (dir / "coverage.csv").string());
  }
  WriteYamlFile(resolved_config, (dir / "config.yaml").string());
  try {
    dir_.Commit();
  } catch (const std::runtime_error& e) {
    throw SimError(e.what());
  }
}

}  // namespace primscene::sim
