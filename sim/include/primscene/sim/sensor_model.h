// Noise model of a structured-light RGB-D sensor (ASUS Xtion Pro / Kinect v1 class): lateral and
// axial depth noise after Nguyen, Izadi & Lovell (2012), disparity quantisation, range / incidence
// / projector-shadow validity, and a random-walk drift of the reported camera pose.
//
// Frames: the OpenCV optical frame of perception::Intrinsics (x right, y down, z forward); the
// projector sits at +baseline_m along camera x, rectified with the camera (same orientation).
//
// Projector shadow side: a point at depth z in column u is lit by projector column
// u_p = u - fx * b / z. Behind an occluder at z_near, the background at z_far is hidden from the
// projector in a band of fx * b * (1 / z_near - 1 / z_far) px that lies on the -u side (left in
// the image) of the occluder's left edge: the projector looks from the right, so its shadow falls
// to the left. (With fx = 579.4 px, b = 0.075 m: 26 px behind a box at 1 m in front of a wall at
// 2.5 m.)
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/intrinsics.h"

namespace primscene::sim {

struct SensorNoiseConfig {
  // Master switch. false: ApplyDepth copies the ideal depth unchanged (labels untouched) and
  // ApplyPose returns the true pose; no random numbers are drawn.
  bool enabled = true;

  // Axial noise, Nguyen, Izadi & Lovell (2012):
  //   sigma_z(z, theta) = a + b (z - c)^2 + d / sqrt(z) * theta^2 / (pi/2 - theta)^2   [m]
  // with z [m] along the optical axis and theta [rad] the incidence angle.
  double axial_a_m = 0.0012;  // constant term [m], [0, 1]
  double axial_b = 0.0019;    // quadratic coefficient [1/m], [0, 1]
  double axial_c_m = 0.4;     // depth of the quadratic's minimum [m], [0, 10]
  double axial_d = 0.0001;    // incidence coefficient [m^1.5], [0, 1]

  // Lateral noise (Nguyen 2012): sigma_L(theta) = a + b * theta / (pi/2 - theta)   [px]. Each
  // pixel takes depth, normal, label and shadow flag from a source pixel displaced by
  // round(N(0, sigma_L)) in u and in v (clamped to the image).
  double lateral_a_px = 0.8;    // [px], [0, 10]
  double lateral_b_px = 0.035;  // [px], [0, 10]
  bool lateral_enabled = true;

  // Disparity quantisation: d = fx * b / z [px], rounded to 1 / subpixel_steps px.
  double baseline_m = 0.075;  // camera-projector baseline b [m], [0.001, 1]; also sets the shadow
  int subpixel_steps = 8;     // disparity sub-pixel resolution [1/px], [1, 1024]
  bool quantisation_enabled = true;

  // Validity: pixels outside [min_range_m, max_range_m], at grazing incidence or in the
  // projector's shadow have no depth (NaN) and label 0.
  double min_range_m = 0.45;       // [m], [0, 100], < max_range_m
  double max_range_m = 4.5;        // [m], [0.001, 100]
  double max_incidence_deg = 80;   // incidence angle above this -> invalid [deg], [0, 89.9]
  bool shadow_enabled = true;      // projector shadow (see the top of this file)
  double shadow_tolerance = 0.02;  // relative depth tolerance of the shadow z-buffer test, [0, 1]

  // Pose noise: the reported camera pose drifts from the true one (registration error), as a
  // random walk with one step per ApplyPose call (see SensorModel::ApplyPose).
  bool pose_noise_enabled = false;
  double pose_sigma_translation_m = 0.005;  // per-step std of each translation component [m], [0, 1]
  double pose_sigma_rotation_deg = 0.2;     // per-step std of each rotation-vector component [deg], [0, 45]
};

// Checks ranges and cross-field constraints (min_range_m < max_range_m); one message per
// problem, each naming the field. Empty when the configuration is usable.
std::vector<std::string> Validate(const SensorNoiseConfig& config);

// Reads the mapping `reader` points at (keys = the field names above; absent keys keep the value
// in `*config`). Throws ConfigError naming the field and file for a wrong type, an out-of-range
// value or min_range_m >= max_range_m. Unknown keys: when `reader` is the root of its document,
// Read() calls reader.Finish(), so a misspelt key throws ConfigError naming it; for a sub-mapping
// (reader = root.Child("sensor")) the owner's root Finish() reports it as "sensor.<key>".
void Read(ConfigReader& reader, SensorNoiseConfig* config);

class SensorModel {
 public:
  // Throws std::invalid_argument when Validate(config) reports a problem or the intrinsics are
  // invalid. `seed` seeds the depth-noise engine; the pose-noise engine gets a seed derived from
  // it, so turning pose noise on or off does not change the depth noise.
  SensorModel(const SensorNoiseConfig& config, const perception::Intrinsics& intrinsics, uint64_t seed);

  // ideal_depth_m: CV_32FC1, depth along the optical axis [m], NaN (or <= 0) = nothing hit.
  // normals_cam:   CV_32FC3, surface normals in the camera optical frame, either orientation.
  // depth_m:       out, CV_32FC1, NaN where invalid. May be the same Mat as ideal_depth_m.
  // labels:        in/out, CV_16UC1 surface labels (0 = none); may be nullptr. An empty Mat is
  //                read as all zeros.
  // All images must be intrinsics.width_px x intrinsics.height_px (std::invalid_argument
  // otherwise). Steps per pixel, row-major, drawing random numbers in that order:
  // (1) lateral shift (depth, normal, label and shadow flag move together); (2) validity: range,
  // incidence, projector shadow; (3) axial noise; (4) disparity quantisation. Every invalid pixel
  // gets label 0, so an output NaN depth always has label 0. The shadow is a property of the true
  // geometry: it is evaluated on the ideal depth (every finite depth, in range or not, occludes)
  // and travels with the lateral shift. The sigmas are evaluated per pixel in float (polynomial
  // acos, Newton 1/sqrt) and agree with AxialSigma / LateralSigmaPx to float precision.
  // Random numbers: 32 bits per normal sample (two per engine draw); lateral u, lateral v, then
  // axial for each pixel that is valid. Labels of a pixel that stays valid but whose source had
  // label 0 stay 0 (an unlabelled surface).
  void ApplyDepth(const cv::Mat& ideal_depth_m, const cv::Mat& normals_cam, cv::Mat* depth_m, cv::Mat* labels);

  // Returns the reported pose T_world_camera_reported = T_drift * T_world_camera_true, where the
  // world-frame drift starts at identity and takes one random-walk step per call before it is
  // applied: T_drift <- T_step * T_drift, T_step = (rotation exp([w]), translation t),
  // w ~ N(0, pose_sigma_rotation_deg) and t ~ N(0, pose_sigma_translation_m) per component.
  // With pose noise off (or enabled = false) returns the true pose and the drift stays identity.
  Eigen::Isometry3d ApplyPose(const Eigen::Isometry3d& T_world_camera_true);

  // sigma_z of the axial noise [m] at depth z_m, incidence theta_rad in [0, pi/2).
  double AxialSigma(double z_m, double theta_rad) const;
  // sigma_L of the lateral noise [px] at incidence theta_rad in [0, pi/2).
  double LateralSigmaPx(double theta_rad) const;
  // Depth step of one 1/subpixel_steps px disparity step at z_m [m]: z^2 / (fx b steps).
  double QuantisationStep(double z_m) const;

  // The accumulated world-frame drift (identity until ApplyPose is called with pose noise on).
  const Eigen::Isometry3d& pose_drift() const { return drift_; }
  const SensorNoiseConfig& config() const { return config_; }
  const perception::Intrinsics& intrinsics() const { return intrinsics_; }

 private:
  // Per-pixel maps of the ideal image into the member buffers: sigma_L and sigma_z of each pixel,
  // with sigma_z NaN where the pixel is invalid (range, incidence, projector shadow).
  void ComputeMaps(const cv::Mat& ideal_depth_m, const cv::Mat& normals_cam);
  void MarkShadow(const cv::Mat& ideal_depth_m);

  SensorNoiseConfig config_;
  perception::Intrinsics intrinsics_;
  std::mt19937_64 depth_rng_;
  std::mt19937_64 pose_rng_;
  Eigen::Isometry3d drift_ = Eigen::Isometry3d::Identity();

  // Per-frame scratch, reused between calls (no per-pixel or steady-state per-frame allocation).
  std::vector<float> ray_x_;   // (u - cx) / fx per column
  std::vector<float> ray_y_;   // (v - cy) / fy per row
  std::vector<double> quantised_depth_m_;  // [n] = fx b steps / n: depth of disparity n / steps
  cv::Mat sigma_axial_m_;      // CV_32FC1 sigma_z of each ideal pixel [m], NaN = invalid
  cv::Mat sigma_lateral_px_;   // CV_32FC1 sigma_L of each ideal pixel's incidence [px]
  cv::Mat depth_in_;           // copy of the ideal depth when the output aliases it
  cv::Mat labels_in_;          // copy of the input labels (the output overwrites them)
  std::vector<float> row_r_;   // theta / (pi/2 - theta) of each pixel of a row
  std::vector<float> row_up_;  // projector column u_p of each pixel of a row
  std::vector<float> zbuffer_; // per-row projector z-buffer
};

}  // namespace primscene::sim
