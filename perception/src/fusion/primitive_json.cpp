#include "primscene/perception/fusion/primitive_json.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace primscene::perception {
namespace {

using nlohmann::json;

json Vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

bool GetVec(const json& j, const char* key, int size, Eigen::VectorXd* out, std::string* err) {
  if (!j.contains(key) || !j[key].is_array() || (size >= 0 && static_cast<int>(j[key].size()) != size)) {
    *err = std::string("primitive field '") + key + "' missing or not an array" +
           (size >= 0 ? " of " + std::to_string(size) + " numbers" : "");
    return false;
  }
  out->resize(j[key].size());
  for (size_t i = 0; i < j[key].size(); ++i) {
    if (!j[key][i].is_number()) {
      *err = std::string("primitive field '") + key + "' holds a non-number";
      return false;
    }
    (*out)[i] = j[key][i].get<double>();
  }
  return true;
}

template <typename T>
bool GetNum(const json& j, const char* key, T* out, std::string* err) {
  if (!j.contains(key)) return true;  // optional, default kept
  if (!j[key].is_number()) {
    *err = std::string("primitive field '") + key + "' is not a number";
    return false;
  }
  *out = j[key].get<T>();
  return true;
}

}  // namespace

json PrimitiveToJson(const Primitive& p, bool with_inliers) {
  json j;
  j["id"] = p.id;
  j["type"] = ToString(p.type);
  j["coefficients"] = Vec(p.coefficients);
  Eigen::VectorXd rot(9);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) rot[3 * r + c] = p.obb.rotation(r, c);
  j["obb"] = {{"centre", Vec(p.obb.centre)}, {"rotation", Vec(rot)}, {"half_extents_m", Vec(p.obb.half_extents_m)}};
  j["visual_centroid"] = Vec(p.visual_centroid);
  j["geometric_centroid"] = Vec(p.geometric_centroid);
  j["inlier_count"] = p.inliers_world.cols();
  j["inlier_ratio"] = p.inlier_ratio;
  j["rms_error_m"] = p.rms_error_m;
  j["stamp_s"] = p.stamp_s;
  j["segment_id"] = p.segment_id;
  j["first_seen_s"] = p.first_seen_s;
  j["last_seen_s"] = p.last_seen_s;
  j["observation_count"] = p.observation_count;
  if (with_inliers) {
    json pts = json::array();
    for (Eigen::Index i = 0; i < p.inliers_world.cols(); ++i)
      pts.push_back({p.inliers_world(0, i), p.inliers_world(1, i), p.inliers_world(2, i)});
    j["inliers"] = std::move(pts);
  }
  return j;
}

bool PrimitiveFromJson(const json& j, Primitive* p, std::string* err, int* inlier_count) {
  std::string local;
  if (!err) err = &local;
  if (!j.is_object()) {
    *err = "primitive is not a JSON object";
    return false;
  }
  Primitive q;
  if (!j.contains("type") || !j["type"].is_string() || !ParsePrimitiveType(j["type"].get<std::string>(), &q.type)) {
    *err = "primitive field 'type' missing or unknown";
    return false;
  }
  Eigen::VectorXd v;
  if (!GetVec(j, "coefficients", CoefficientCount(q.type), &q.coefficients, err)) return false;
  if (!j.contains("obb") || !j["obb"].is_object()) {
    *err = "primitive field 'obb' missing";
    return false;
  }
  const json& o = j["obb"];
  if (!GetVec(o, "centre", 3, &v, err)) return false;
  q.obb.centre = v;
  if (!GetVec(o, "half_extents_m", 3, &v, err)) return false;
  q.obb.half_extents_m = v;
  if (!GetVec(o, "rotation", 9, &v, err)) return false;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) q.obb.rotation(r, c) = v[3 * r + c];
  if (j.contains("visual_centroid")) {
    if (!GetVec(j, "visual_centroid", 3, &v, err)) return false;
    q.visual_centroid = v;
  }
  if (j.contains("geometric_centroid")) {
    if (!GetVec(j, "geometric_centroid", 3, &v, err)) return false;
    q.geometric_centroid = v;
  }
  int count = 0;
  if (!GetNum(j, "id", &q.id, err) || !GetNum(j, "inlier_count", &count, err) ||
      !GetNum(j, "inlier_ratio", &q.inlier_ratio, err) || !GetNum(j, "rms_error_m", &q.rms_error_m, err) ||
      !GetNum(j, "stamp_s", &q.stamp_s, err) || !GetNum(j, "segment_id", &q.segment_id, err) ||
      !GetNum(j, "first_seen_s", &q.first_seen_s, err) || !GetNum(j, "last_seen_s", &q.last_seen_s, err) ||
      !GetNum(j, "observation_count", &q.observation_count, err))
    return false;
  if (j.contains("inliers")) {
    const json& pts = j["inliers"];
    if (!pts.is_array()) {
      *err = "primitive field 'inliers' is not an array";
      return false;
    }
    q.inliers_world.resize(3, static_cast<Eigen::Index>(pts.size()));
    for (size_t i = 0; i < pts.size(); ++i) {
      if (!pts[i].is_array() || pts[i].size() != 3 || !pts[i][0].is_number() || !pts[i][1].is_number() ||
          !pts[i][2].is_number()) {
        *err = "primitive field 'inliers' item " + std::to_string(i) + " is not [x, y, z]";
        return false;
      }
      for (int a = 0; a < 3; ++a) q.inliers_world(a, static_cast<Eigen::Index>(i)) = pts[i][a].get<float>();
    }
    if (!j.contains("inlier_count")) count = static_cast<int>(pts.size());
  }
  if (inlier_count) *inlier_count = count;
  *p = std::move(q);
  return true;
}

json PrimitivesToJson(const std::vector<Primitive>& ps, bool with_inliers) {
  json a = json::array();
  for (const auto& p : ps) a.push_back(PrimitiveToJson(p, with_inliers));
  return json{{"primitives", std::move(a)}};
}

bool PrimitivesFromJson(const json& j, std::vector<Primitive>* ps, std::string* err) {
  std::string local;
  if (!err) err = &local;
  if (!j.is_object() || !j.contains("primitives") || !j["primitives"].is_array()) {
    *err = "expected {\"primitives\": [...]}";
    return false;
  }
  std::vector<Primitive> out;
  for (size_t i = 0; i < j["primitives"].size(); ++i) {
    Primitive p;
    if (!PrimitiveFromJson(j["primitives"][i], &p, err)) {
      *err = "primitives[" + std::to_string(i) + "]: " + *err;
      return false;
    }
    out.push_back(std::move(p));
  }
  *ps = std::move(out);
  return true;
}

bool SavePrimitives(const std::string& path, const std::vector<Primitive>& ps, bool with_inliers, std::string* err) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) {
      if (err) *err = path + ": cannot write";
      return false;
    }
    f << PrimitivesToJson(ps, with_inliers).dump(1) << "\n";
    if (!f) {
      if (err) *err = path + ": write failed";
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    if (err) *err = path + ": rename failed: " + ec.message();
    std::filesystem::remove(tmp, ec);
    return false;
  }
  return true;
}

bool LoadPrimitives(const std::string& path, std::vector<Primitive>* ps, std::string* err) {
  std::string local;
  if (!err) err = &local;
  std::ifstream f(path);
  if (!f) {
    *err = path + ": cannot open";
    return false;
  }
  json j;
  try {
    j = json::parse(f);
  } catch (const json::exception& e) {
    *err = path + ": malformed JSON: " + e.what();
    return false;
  }
  if (!PrimitivesFromJson(j, ps, err)) {
    *err = path + ": " + *err;
    return false;
  }
  return true;
}

}  // namespace primscene::perception
