// Normals of an organized cloud from the mean 3D gradient over a square pixel window: the
// estimator of PCL's integral-image AVERAGE_3D_GRADIENT method (Holzer et al., IROS 2012), with
// its depth-change rule, its window (s px from s/2 px before the pixel, s the smoothing size or
// the distance to the nearest depth edge if smaller) and its zero differences on the image's outer
// rows and columns, but computed directly on the world-frame cloud (the depth rule reads the range
// along the sensor's optical axis) over flat arrays. One deliberate difference: at the image
// border the window is clamped instead of the image being mirrored. PCL's mirror path calls a
// std::function per pixel and took most of a frame's preprocessing (about 9 of 10.5 ms per
// 320 x 240 frame); this takes about 2 ms. OrganizedNormals.AgreesWithPclIntegralImageNormals
// compares the two; the figures of both on the kitchen run are in experiments/MEASUREMENTS.md.
#pragma once

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vector>

#include "primscene/perception/core/labelled_cloud.h"

namespace primscene::perception {

struct OrganizedNormalsParams {
  // Neighbouring pixels whose depths differ by more than 2 * factor * (depth + 1) [m] are a depth
  // edge (PCL's rule for max_depth_change_factor); the smoothing window never reaches over one.
  double max_depth_change_factor = 0.02;
  // Window edge [px]; near an edge it shrinks to the (chamfer) distance to the edge. Which pixels
  // near an edge get no normal at all: min_edge_distance_px and min_far_edge_distance_px below
  // (with PCL's 2 / 2, a pixel whose window would be under 2 px).
  double smoothing_size_px = 10.0;
  // Pixels at most this far (chamfer distance, px) from an edge pixel get no normal (PCL: 2 for
  // every edge pixel). Two kinds of edge pixel: the nearer pixel of a depth jump, on the occluder's
  // side (a curved object's silhouette, seen at a grazing angle: min_edge_distance_px), and the
  // farther one or a valid pixel next to an invalid one (a surface cut off by an occluder or a
  // shadow: min_far_edge_distance_px). Below 1 the pixels next to such an edge get a normal from
  // their own central differences, which never cross the edge either: a strip two or three pixels
  // wide between an occluder and a crease (a plinth under a cabinet) then has normals.
  double min_edge_distance_px = 2.0;
  double min_far_edge_distance_px = 2.0;
  // A second, finer window edge [px] for `fine_normals` (0: none), shrunk near edges as the first:
  // from the same integral images, it costs one more pair of box sums per pixel.
  double fine_smoothing_size_px = 0.0;
  // With SSE2, two neighbouring pixels of one window size at a time, each lane the one-pixel
  // code's double operations in their order (the same normals to the bit; false: one at a time,
  // which OrganizedNormals.PixelPairsAreThePixelLoop compares them with). Not a config key.
  bool pixel_pairs = true;
};

// `cloud` organized (width x height), world frame, NaN where invalid. Writes one normal per pixel
// to `normals` (world frame, unit, facing the sensor at T_world_sensor's origin, curvature 0; NaN
// where invalid or too close to a depth edge), and with params.fine_smoothing_size_px > 0 and
// `fine_normals` given, the finer window's normals at the same pixels, unnormalised and of either
// sign (zero elsewhere): their tests compare |n . a| with cos(angle) |n|.
void OrganizedGradientNormals(const LabelledCloud& cloud, const Eigen::Isometry3d& T_world_sensor,
                              const OrganizedNormalsParams& params, pcl::PointCloud<pcl::Normal>* normals,
                              std::vector<Eigen::Vector3f>* fine_normals = nullptr);

}  // namespace primscene::perception
