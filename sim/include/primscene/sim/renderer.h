// Offscreen rendering of a Scene through MuJoCo's OpenGL renderer on an EGL context. One label
// pass (segmentation colours, no multisampling, no shadows) gives metric depth, the geom of every
// pixel and, from the hit point in that geom's frame, its ground-truth surface and normal.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

#include "primscene/sim/egl_context.h"
#include "primscene/sim/scene.h"

namespace primscene::sim {

struct RenderConfig {
  std::string egl_platform = "auto";  // auto | device | surfaceless | default (see EglContext)
  bool rgb = true;                    // also render the colour image
  int decode_threads = 2;             // threads turning colour ids into labels (results identical)
};
void Read(ConfigReader& reader, RenderConfig* config);

// What the label pass produces for one view (all images height x width, row 0 at the top).
struct LabelledDepth {
  cv::Mat depth_m;     // CV_32FC1 ideal metric depth along the optical axis, NaN = nothing hit
  cv::Mat labels;      // CV_16UC1 surface labels (kNoLabel, kRobotLabel or a surface)
  cv::Mat normals;     // CV_32FC3 unit surface normals in the optical frame (only if requested)
  cv::Mat geom_ids;    // CV_32SC1 MuJoCo geom id, -1 = none (only if requested)
};

// A shape drawn over the scene in the colour pass (e.g. fitted primitives in snapshots).
struct OverlayShape {
  enum class Kind { kBox, kCylinder, kSphere } kind = Kind::kBox;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();          // world frame [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    // columns: shape axes (cylinder axis = z)
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: half extents; cylinder: radius, half length; sphere: radius
  Eigen::Vector4f rgba{1, 1, 1, 0.6f};
};

// Where the time of the last RenderLabelledDepth call went [ms].
struct RenderTimings {
  double render_ms = 0;    // mjv_updateScene + mjr_render (GL draw)
  double readback_ms = 0;  // mjr_readPixels (colour ids + depth)
  double decode_ms = 0;    // ids -> geoms -> surfaces, depth linearisation, normals
};

class Renderer {
 public:
  // Creates the EGL context and MuJoCo's GL resources for `scene`. Throws SimError.
  Renderer(Scene* scene, const RenderConfig& config);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the current state of the scene (call Scene::Forward first).
  void RenderLabelledDepth(LabelledDepth* out, bool with_normals = true, bool with_geom_ids = false);
  // Colour image; `overlays` (optional) are drawn into the scene first.
  void RenderRgb(cv::Mat* bgr, const std::vector<OverlayShape>* overlays = nullptr);

  const EglContext& gl() const { return *egl_; }
  const RenderTimings& last_timings() const { return timings_; }

 private:
  struct Impl;
  Scene* scene_;
  RenderConfig config_;
  std::unique_ptr<EglContext> egl_;
  std::unique_ptr<Impl> impl_;
  RenderTimings timings_;
};

}  // namespace primscene::sim
