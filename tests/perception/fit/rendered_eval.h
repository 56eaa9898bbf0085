// Matched-surface evaluation of Extract() on rendered TUM folders (depth + surface labels +
// surfaces.json), shared by rendered_frames_test and the benchmark programs. A ground-truth surface
// with at least 500 labelled input points is matched when one primitive of its type holds at
// least half of those points among its inliers and its parameters agree (SurfaceMatchConfig's
// defaults: plane normal 2 deg, cylinder / sphere radius 5 mm, cone half-angle 3 deg).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "primscene/perception/core/labelled_cloud.h"
#include "primscene/perception/eval/surface_match.h"
#include "primscene/perception/fit/extraction.h"
#include "primscene/perception/io/tum_reader.h"

namespace primscene::perception::test {


struct GtSurface {
  PrimitiveType type = PrimitiveType::kNone;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // plane
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();    // cylinder / cone
  double radius_m = 0;                               // cylinder / sphere
  double half_angle_rad = 0;                         // cone
  std::string name;                                  // object/part
};

inline std::map<int, GtSurface> ReadSurfaces(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  const nlohmann::json j = nlohmann::json::parse(f);
  std::map<int, GtSurface> out;
  for (const auto& s : j.at("surfaces")) {
    GtSurface g;
    const std::string t = s.at("type");
    g.name = s.value("object", std::string()) + "/" + s.value("part", std::string());
    auto vec = [&](const char* k) {
      const auto& a = s.at(k);
      return Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
    };
    if (t == "plane") {
      g.type = PrimitiveType::kPlane;
      g.normal = vec("normal").normalized();
    } else if (t == "cylinder") {
      g.type = PrimitiveType::kCylinder;
      g.axis = vec("axis").normalized();
      g.radius_m = s.at("radius_m");
    } else if (t == "sphere") {
      g.type = PrimitiveType::kSphere;
      g.radius_m = s.at("radius_m");
    } else if (t == "cone") {
      g.type = PrimitiveType::kCone;
      g.axis = vec("axis").normalized();
      g.half_angle_rad = s.at("half_angle_rad");
    }
    out[s.at("label").get<int>()] = g;
  }
  return out;
}

struct MatchCounts {
  int surfaces = 0;  // ground-truth surfaces with >= 500 points
  int matched = 0;
  std::map<PrimitiveType, std::pair<int, int>> by_type;  // type -> (matched, surfaces)
  void Add(const MatchCounts& o) {
    surfaces += o.surfaces;
    matched += o.matched;
    for (const auto& [t, mc] : o.by_type) {
      by_type[t].first += mc.first;
      by_type[t].second += mc.second;
    }
  }
  double Rate() const { return surfaces ? static_cast<double>(matched) / surfaces : 1.0; }
};

// The acceptance rule itself is the library's (perception/eval/surface_match.h), shared with
// `primscene bench perception`; this adds per-type counts and readable misses.
inline MatchCounts MatchSurfaces(const LabelledCloud& cloud, const ExtractionResult& r,
                                 const std::map<int, GtSurface>& surfaces, std::vector<std::string>* misses = nullptr) {
  std::map<uint32_t, SurfaceTruth> truth;
  for (const auto& [label, g] : surfaces) truth[static_cast<uint32_t>(label)] = {g.type, g.normal, g.radius_m, g.half_angle_rad};
  std::vector<uint32_t> labels(cloud.size(), 0);
  for (size_t i = 0; i < cloud.size(); ++i)
    if (cloud[i].label >= 2 && std::isfinite(cloud[i].z)) labels[i] = cloud[i].label;
  // The rule, with the library's defaults (>= 500 points, half of them, 2 deg, 5 mm).
  const SurfaceMatchResult result = perception::MatchSurfaces(labels, r.point_primitive, r.primitives, truth);
  MatchCounts m;
  for (const SurfaceMatch& sm : result.surfaces) {
    const GtSurface& g = surfaces.at(static_cast<int>(sm.label));
    m.surfaces++;
    m.by_type[g.type].second++;
    if (sm.matched) {
      m.matched++;
      m.by_type[g.type].first++;
    } else if (misses) {
      char buf[256];
      if (sm.best_primitive >= 0) {
        const Primitive& p = r.primitives[static_cast<size_t>(sm.best_primitive)];
        std::snprintf(buf, sizeof buf, "%s %s (label %u, %d pts): best %s with %d pts (r %.4f vs %.4f)",
                      ToString(g.type), g.name.c_str(), sm.label, sm.points, ToString(p.type), sm.best_count, p.Radius(),
                      g.radius_m);
      } else {
        std::snprintf(buf, sizeof buf, "%s %s (label %u, %d pts): no primitive", ToString(g.type), g.name.c_str(), sm.label,
                      sm.points);
      }
      misses->push_back(buf);
    }
  }
  return m;
}

struct FrameRun {
  MatchCounts counts;
  double preprocess_ms = 0, segment_ms = 0, fit_ms = 0;
};

inline FrameRun RunFrame(const TumSequence& seq, size_t i, const std::map<int, GtSurface>& surfaces,
                         const ExtractionConfig& config, std::vector<std::string>* misses = nullptr) {
  cv::Mat labels;
  const RgbdFrame frame = seq.Load(i, &labels);
  const LabelledCloud::Ptr cloud = MakeOrganizedCloud(frame, &labels);
  const ExtractionResult r = Extract(*cloud, frame.T_world_camera, {}, config, frame.stamp_s);
  FrameRun fr;
  fr.counts = MatchSurfaces(*cloud, r, surfaces, misses);
  fr.preprocess_ms = r.preprocess_ms;
  fr.segment_ms = r.segment_ms;
  fr.fit_ms = r.fit_ms;
  return fr;
}

}  // namespace primscene::perception::test
