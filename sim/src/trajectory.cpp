#include "primscene/sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "primscene/sim/scene.h"
#include "primscene/sim/sim_error.h"

namespace primscene::sim {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

void Read(ConfigReader& r, TrajectoryConfig* c) {
  r.ReadChoice("type", &c->type, {"keyframes", "poses"});
  r.Read("period_s", &c->period_s, 1e-6, 1e6);
  r.Read("start_s", &c->start_s, 0, 1e10);
  if (r.Has("fixed_joints_deg")) {
    ConfigReader fixed = r.Child("fixed_joints_deg");
    for (const auto& name : r.Keys("fixed_joints_deg")) {
      double deg = 0;
      fixed.Read(name, &deg, -360, 360);
      c->fixed_joints[name] = deg * kDeg;
      c->degree_joints.insert(name);
    }
  }
  if (c->type == "poses") {
    YAML::Node poses = r.Raw("poses");
    if (!poses || !poses.IsSequence() || poses.size() == 0)
      throw ConfigError(r.Where("poses", "type poses needs a non-empty list of [tx, ty, tz, qx, qy, qz, qw]"));
    for (size_t i = 0; i < poses.size(); ++i) {
      std::vector<double> v;
      try {
        v = poses[i].as<std::vector<double>>();
      } catch (const YAML::Exception&) {
      }
      const std::string key = "poses[" + std::to_string(i) + "]";
      if (v.size() != 7) throw ConfigError(r.Where(key, "expected [tx, ty, tz, qx, qy, qz, qw]"));
      if (!std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
        throw ConfigError(r.Where(key, "contains a non-finite number"));
      Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
      if (!(q.norm() > 1e-6)) throw ConfigError(r.Where(key, "zero quaternion"));
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = q.normalized().toRotationMatrix();
      T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
      c->poses.push_back(T);
    }
    return;
  }
  const size_t n = r.SequenceSize("keyframes");
  if (n == 0) throw ConfigError(r.Where("keyframes", "type keyframes needs at least one keyframe"));
  int last_view = -1;
  for (size_t i = 0; i < n; ++i) {
    ConfigReader k = r.Item("keyframes", i);
    Keyframe kf;
    kf.view = last_view + 1;
    k.Read("view", &kf.view, 0, 1000000);
    if (kf.view <= last_view)
      throw ConfigError(k.Where("view", "views must increase from keyframe to keyframe"));
    last_view = kf.view;
    if (k.Has("base")) {
      std::vector<double> base;
      k.Read("base", &base, 3);
      kf.joints["base_x"] = base[0];
      kf.joints["base_y"] = base[1];
      kf.joints["base_yaw"] = base[2] * kDeg;
    }
    if (k.Has("torso_yaw_deg")) {
      double t = 0;
      k.Read("torso_yaw_deg", &t, -180, 180);
      kf.joints["torso_yaw"] = t * kDeg;
    }
    if (k.Has("neck")) {
      std::vector<double> neck;
      k.Read("neck", &neck, 3);
      kf.joints["neck_yaw"] = neck[0] * kDeg;
      kf.joints["neck_pitch"] = neck[1] * kDeg;
      kf.joints["neck_roll"] = neck[2] * kDeg;
    }
    if (k.Has("joints_deg")) {
      ConfigReader joints = k.Child("joints_deg");
      for (const auto& name : k.Keys("joints_deg")) {
        double deg = 0;
        joints.Read(name, &deg, -360, 360);
        kf.joints[name] = deg * kDeg;
        c->degree_joints.insert(name);
      }
    }
    c->keyframes.push_back(kf);
  }
}

std::vector<View> Expand(const TrajectoryConfig& c) {
  std::vector<View> views;
  if (c.type == "poses") {
    for (size_t i = 0; i < c.poses.size(); ++i) {
      View v;
      v.index = static_cast<int>(i);
      v.stamp_s = c.start_s + i * c.period_s;
      v.joints = c.fixed_joints;
      v.T_world_camera = c.poses[i];
      views.push_back(v);
    }
    return views;
  }
  // Resolve holds: every keyframe carries the full joint set.
  std::set<std::string> names;
  for (const auto& kf : c.keyframes)
    for (const auto& kv : kf.joints) names.insert(kv.first);
  std::vector<std::map<std::string, double>> full(c.keyframes.size());
  for (size_t i = 0; i < c.keyframes.size(); ++i) {
    for (const auto& name : names) {
      auto it = c.keyframes[i].joints.find(name);
      full[i][name] = it != c.keyframes[i].joints.end() ? it->second : (i > 0 ? full[i - 1][name] : 0.0);
    }
  }
  const int num_views = c.keyframes.back().view + 1;
  size_t k = 0;
  for (int i = 0; i < num_views; ++i) {
    while (k + 1 < c.keyframes.size() && c.keyframes[k + 1].view <= i) ++k;
    View v;
    v.index = i;
    v.stamp_s = c.start_s + i * c.period_s;
    v.joints = c.fixed_joints;
    if (i < c.keyframes.front().view || k + 1 >= c.keyframes.size()) {
      for (const auto& kv : full[k]) v.joints[kv.first] = kv.second;
    } else {
      const double t = double(i - c.keyframes[k].view) / (c.keyframes[k + 1].view - c.keyframes[k].view);
      for (const auto& name : names) v.joints[name] = (1 - t) * full[k][name] + t * full[k + 1][name];
    }
    views.push_back(v);
  }
  return views;
}

void Apply(const View& view, Scene* scene) {
  for (const auto& kv : view.joints) scene->SetJoint(kv.first, kv.second);
  if (view.T_world_camera) {
    scene->PlaceCamera(*view.T_world_camera);
  } else {
    scene->Forward();
  }
}

}  // namespace primscene::sim
