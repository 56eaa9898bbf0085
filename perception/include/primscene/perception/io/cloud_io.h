// Point cloud files of real (or exported) data: PCD and PLY, organized or not, with or without
// colour (rgb / rgba), normals (normal_x/y/z) or a per-point `label` field.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>

#include "primscene/perception/core/labelled_cloud.h"

namespace primscene::perception {

struct CloudFileInfo {
  bool has_color = false;
  bool has_normals = false;
  bool has_label = false;
  bool organized = false;  // height > 1
};

// Whether `path` names a point cloud file ReadCloud reads: a .pcd or .ply extension, in any case.
bool IsCloudFileName(const std::string& path);

// Reads a .pcd or .ply file (chosen by extension, case-insensitive). Missing fields get defaults
// (colour 0, label 0). `normals` (optional) receives the file's normals, or is cleared when it has
// none. Throws std::runtime_error naming the file when it is missing, unreadable or of an unknown
// extension.
LabelledCloud::Ptr ReadCloud(const std::string& path, pcl::PointCloud<pcl::Normal>* normals = nullptr,
                             CloudFileInfo* info = nullptr);

// Writes x y z rgb label (binary PCD / binary or ASCII PLY), keeping width x height. Writes to a
// temporary file and renames it. Throws std::runtime_error naming the file on failure.
void WritePcd(const std::string& path, const LabelledCloud& cloud, bool binary = true);
void WritePly(const std::string& path, const LabelledCloud& cloud, bool binary = true);

}  // namespace primscene::perception
