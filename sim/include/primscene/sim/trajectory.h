// Scripted camera trajectories: keyframes of robot joint targets (base x, y, yaw; torso; neck;
// arms) interpolated linearly over the view index, or explicit camera poses.
#pragma once

#include <Eigen/Geometry>

#include <map>
#include <set>
#include <optional>
#include <string>
#include <vector>

#include "primscene/perception/core/config.h"

namespace primscene::sim {

class Scene;

// One keyframe. Joints not given hold the previous keyframe's value (0 at the first).
struct Keyframe {
  int view = 0;                          // view index this keyframe is reached at
  std::map<std::string, double> joints;  // joint name -> value (hinges in radians, slides in m)
};

struct TrajectoryConfig {
  std::string type = "keyframes";  // keyframes | poses
  double period_s = 1.0;           // time between views [s] (timestamps = start_s + i * period_s)
  double start_s = 0.0;            // timestamp of view 0 [s]
  std::vector<Keyframe> keyframes;             // type keyframes
  std::vector<Eigen::Isometry3d> poses;        // type poses: optical frame in the world
  std::map<std::string, double> fixed_joints;  // joints set once for every view (e.g. arms), rad/m
  std::set<std::string> degree_joints;         // the joints the config gave in degrees: hinges (Simulator checks)
};

// Reads the `trajectory` section. Keyframe fields (angles in degrees, positions in metres):
//   view: N, base: [x, y, yaw_deg], torso_yaw_deg: a, neck: [yaw_deg, pitch_deg, roll_deg],
//   joints_deg: {name: deg}  (any hinge, e.g. arm joints)
// type poses: poses: [[tx, ty, tz, qx, qy, qz, qw], ...].   Throws ConfigError.
void Read(ConfigReader& reader, TrajectoryConfig* config);

struct View {
  int index = 0;
  double stamp_s = 0;
  std::map<std::string, double> joints;           // all joint targets of this view
  std::optional<Eigen::Isometry3d> T_world_camera;  // explicit pose (type poses)
};

// Expands the trajectory into one View per rendered frame.
std::vector<View> Expand(const TrajectoryConfig& config);

// Puts the scene into the view's state (joints or explicit camera pose) and runs kinematics.
// Throws SimError for a joint the scene does not have.
void Apply(const View& view, Scene* scene);

}  // namespace primscene::sim
