#include "primscene/perception/core/rgbd_frame.h"

#include <cmath>
#include <stdexcept>

#include "primscene/perception/core/labelled_cloud.h"

namespace primscene::perception {

int RgbdFrame::ValidDepthCount() const {
  int n = 0;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* row = depth_m.ptr<float>(v);
    for (int u = 0; u < depth_m.cols; ++u) n += std::isfinite(row[u]) ? 1 : 0;
  }
  return n;
}

Eigen::Isometry3d TumPose::ToIsometry() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

TumPose TumPose::FromIsometry(double stamp_s, const Eigen::Isometry3d& T) {
  TumPose p;
  p.stamp_s = stamp_s;
  p.t = T.translation();
  p.q = Eigen::Quaterniond(T.linear()).normalized();
  if (p.q.w() < 0) p.q.coeffs() *= -1;  // one canonical sign, so files compare byte for byte
  return p;
}

LabelledCloud::Ptr MakeOrganizedCloud(const RgbdFrame& frame, const cv::Mat* labels, CloudFrame frame_id) {
  auto cloud = std::make_shared<LabelledCloud>();
  const int W = frame.depth_m.cols, H = frame.depth_m.rows;
  cloud->width = W;
  cloud->height = H;
  cloud->is_dense = false;
  cloud->points.resize(static_cast<size_t>(W) * H);
  const Eigen::Isometry3d T =
      frame_id == CloudFrame::kWorld ? frame.T_world_camera : Eigen::Isometry3d::Identity();
  const bool has_rgb = !frame.bgr.empty();
  const bool has_labels = labels != nullptr && !labels->empty();
  // Read pixel by pixel at the depth's (u, v): another size would be read beyond its rows.
  if (has_rgb && (frame.bgr.cols != W || frame.bgr.rows != H || frame.bgr.type() != CV_8UC3))
    throw std::invalid_argument("MakeOrganizedCloud: the colour image is not 8-bit BGR of the depth image's size");
  if (has_labels && (labels->cols != W || labels->rows != H || labels->type() != CV_16UC1))
    throw std::invalid_argument("MakeOrganizedCloud: the label image is not 16-bit of the depth image's size");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < H; ++v) {
    const float* depth_row = frame.depth_m.ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      LabelledPoint& p = cloud->points[static_cast<size_t>(v) * W + u];
      if (has_rgb) {
        const cv::Vec3b c = frame.bgr.at<cv::Vec3b>(v, u);
        p.b = c[0];
        p.g = c[1];
        p.r = c[2];
      }
      p.label = has_labels ? labels->at<uint16_t>(v, u) : 0;
      const float z = depth_row[u];
      if (!std::isfinite(z)) {
        p.x = p.y = p.z = nan;
        p.label = 0;
        continue;
      }
      const Eigen::Vector3d w = T * frame.K.Backproject(u, v, z);
      p.x = static_cast<float>(w.x());
      p.y = static_cast<float>(w.y());
      p.z = static_cast<float>(w.z());
    }
  }
  return cloud;
}

}  // namespace primscene::perception
