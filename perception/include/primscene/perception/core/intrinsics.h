// Pinhole camera intrinsics in the OpenCV/TUM convention: x right, y down, z forward (optical
// axis); pixel (u, v) = (column, row) with integer coordinates at pixel centres.
#pragma once

#include <Eigen/Core>

namespace primscene::perception {

struct Intrinsics {
  double fx_px = 0;  // focal length along x [px], > 0
  double fy_px = 0;  // focal length along y [px], > 0
  double cx_px = 0;  // principal point, column [px]
  double cy_px = 0;  // principal point, row [px]
  int width_px = 0;   // image width [px], > 0
  int height_px = 0;  // image height [px], > 0

  bool Valid() const { return fx_px > 0 && fy_px > 0 && width_px > 0 && height_px > 0; }

  // Camera-frame point at depth z_m (along the optical axis) seen through pixel (u, v).
  Eigen::Vector3d Backproject(double u_px, double v_px, double z_m) const {
    return {(u_px - cx_px) / fx_px * z_m, (v_px - cy_px) / fy_px * z_m, z_m};
  }
  // Pixel coordinates of a camera-frame point with z > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const {
    return {fx_px * p_cam.x() / p_cam.z() + cx_px, fy_px * p_cam.y() / p_cam.z() + cy_px};
  }

  // Intrinsics of an ideal camera with square pixels, vertical field of view `fovy_rad` and the
  // principal point in the image centre ((W-1)/2, (H-1)/2) — what an OpenGL projection gives.
  static Intrinsics FromFovy(double fovy_rad, int width_px, int height_px);
};

}  // namespace primscene::perception
