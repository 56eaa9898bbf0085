// A MuJoCo scene seen by the robot's head camera: model loading with MuJoCo's errors turned into
// messages, the semantic annotation sidecar, the robot's joints and camera, and the ground-truth
// surface table of every scene geom.
#pragma once

#include <Eigen/Geometry>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "primscene/perception/core/config.h"
#include "primscene/perception/core/intrinsics.h"
#include "primscene/sim/surfaces.h"

struct mjModel_;
struct mjData_;

namespace primscene::sim {

// An object placed by configuration on top of the scene file (randomised tabletop scenes).
struct PlacedObject {
  std::string name;            // body name, unique in the scene
  std::string object_class;    // semantic class
  std::string type = "box";    // box | cylinder | sphere | cone
  std::vector<double> size;    // box: half extents (3); cylinder: radius, half height; sphere: radius;
                               // cone: base radius, height   [m]
  std::vector<double> pos{0, 0, 0};        // body position in the world [m]; for a cone, its base centre
  std::vector<double> euler_deg{0, 0, 0};  // body orientation, MuJoCo xyz Euler angles [deg]
  std::vector<double> rgba{0.6, 0.6, 0.6, 1};
};

struct SceneConfig {
  std::string model_file;        // MJCF scene, relative paths resolved against the config's folder
  std::string annotations_file;  // sidecar; default: <model without .xml>.annotations.yaml
  std::string robot_base_body = "armar_base";  // root body of the robot (its subtree is the robot)
  std::string camera = "head_rgbd";            // MuJoCo camera of the RGB-D sensor
  int width_px = 640, height_px = 480;         // Xtion Pro: 640 x 480
  double znear_m = 0.1;   // GL near plane [m]; depth precision falls with z^2 / znear
  double zfar_m = 12.0;   // GL far plane [m]
  // Tessellation of spheres and cylinders in the renderer (MuJoCo's quality.numslices/numstacks).
  // MuJoCo's defaults (28, 16) put a 15 cm sphere's facets up to 3 mm inside the true surface; 64
  // and 32 keep it below 0.4 mm, so rendered depth matches the analytic ground truth.
  int slices = 80;  // [8, 512]
  int stacks = 40;  // [4, 256]
  std::vector<PlacedObject> objects;
};

// Reads the `scene` section. `base_dir` resolves relative paths. Throws ConfigError.
void Read(ConfigReader& reader, const std::string& base_dir, SceneConfig* config);

// An oriented box of one of the robot's links (for the robot-arm point filter).
struct LinkBox {
  std::string name;  // geom name
  Eigen::Isometry3d T_world_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
};

class Scene {
 public:
  // Loads and compiles the model, the annotations and the surface table. Throws SimError with a
  // message naming the file (and element/line for malformed MJCF, the body/geom for annotations).
  static std::unique_ptr<Scene> Load(const SceneConfig& config);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  const mjModel_* model() const { return model_; }
  mjModel_* mutable_model() { return model_; }
  mjData_* data() { return data_; }
  const mjData_* data() const { return data_; }
  const SceneConfig& config() const { return config_; }

  // Sets joint `name` (hinge in radians, slide in metres) in qpos. Throws SimError if unknown.
  void SetJoint(const std::string& name, double value);
  double Joint(const std::string& name) const;
  bool HasJoint(const std::string& name) const;
  // The range of a limited joint (hinge in radians, slide in metres); false for an unlimited or
  // unknown one.
  bool JointRange(const std::string& name, double* lo, double* hi) const;
  // True for a hinge (an angle), false for a slide (a length).
  bool IsHinge(const std::string& name) const;
  // Places the sensor camera so that the optical frame is at `T_world_camera` for the current
  // joint state (moves the camera within its body; used for explicit-pose trajectories).
  void PlaceCamera(const Eigen::Isometry3d& T_world_camera);
  // Runs MuJoCo's forward kinematics (positions of bodies, geoms and cameras).
  void Forward();

  int camera_id() const { return camera_id_; }
  perception::Intrinsics intrinsics() const { return intrinsics_; }
  // Optical frame (x right, y down, z forward) of the sensor in the world, from MuJoCo's kinematics.
  Eigen::Isometry3d CameraPose() const;

  bool IsRobotGeom(int geom_id) const { return geom_is_robot_[geom_id]; }
  const std::vector<Surface>& surfaces() const { return surfaces_; }  // index = label - kFirstSurfaceLabel
  const Surface* FindSurface(uint16_t label) const;
  int num_objects() const { return static_cast<int>(object_of_geom_.empty() ? 0 : num_objects_); }

  // Per geom: the surface label of each local face (box: +x -x +y -y +z -z; cylinder: side, cap+,
  // cap-; sphere/plane: one; cone: side, base). The robot's geoms map to kRobotLabel.
  const std::vector<std::vector<uint16_t>>& geom_face_labels() const { return geom_face_labels_; }
  // Cone geoms: apex and base centre in the geom's local frame (after MuJoCo's re-centring).
  struct LocalCone {
    Eigen::Vector3d apex, base_center;
    double radius_m = 0;
  };
  const std::map<int, LocalCone>& cones() const { return cones_; }

  // The robot's box-shaped link geoms in the arms (names starting with "arm_") at the current state.
  std::vector<LinkBox> ArmLinkBoxes() const;

 private:
  Scene() = default;
  void BuildSurfaces(const std::map<std::string, std::string>& classes);

  SceneConfig config_;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  int camera_id_ = -1;
  perception::Intrinsics intrinsics_;
  std::vector<bool> geom_is_robot_;
  std::vector<int> object_of_geom_;  // index into object names, -1 for the robot
  int num_objects_ = 0;
  std::vector<Surface> surfaces_;
  std::vector<std::vector<uint16_t>> geom_face_labels_;
  std::map<int, LocalCone> cones_;
};

}  // namespace primscene::sim
