// JSON (de)serialisation of primitives, so fused results can be stored and evaluated offline
// (eval/metrics.h on a labelled cloud from disk). Doubles are written with full precision, so a
// round trip is exact.
//
// {"id", "type": "plane|cylinder|sphere|cone|none", "coefficients": [..],
//  "obb": {"centre": [3], "rotation": [9, row-major], "half_extents_m": [3]},
//  "visual_centroid": [3], "geometric_centroid": [3], "inlier_count", "inlier_ratio",
//  "rms_error_m", "stamp_s", "segment_id", "first_seen_s", "last_seen_s", "observation_count",
//  "inliers": [[x, y, z], ...]  (optional)}
// A file holds {"primitives": [...]}.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "primscene/perception/core/primitive.h"

namespace primscene::perception {

nlohmann::json PrimitiveToJson(const Primitive& p, bool with_inliers = true);
// False (with a message naming the field) for a missing or malformed field. Without "inliers"
// the inlier matrix is empty; *inlier_count (optional) receives the stored count either way.
bool PrimitiveFromJson(const nlohmann::json& j, Primitive* p, std::string* error, int* inlier_count = nullptr);

nlohmann::json PrimitivesToJson(const std::vector<Primitive>& ps, bool with_inliers = true);
bool PrimitivesFromJson(const nlohmann::json& j, std::vector<Primitive>* ps, std::string* error);

// Written to a temporary file and renamed. False with a message (naming the file) on failure.
bool SavePrimitives(const std::string& path, const std::vector<Primitive>& ps, bool with_inliers, std::string* error);
bool LoadPrimitives(const std::string& path, std::vector<Primitive>* ps, std::string* error);

}  // namespace primscene::perception
