// Scene loading, the annotation sidecar and the ground-truth surface table.
#include "primscene/sim/scene.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <fstream>
#include <set>

#include "primscene/sim/sim_error.h"
#include "primscene/sim/simulator.h"
#include "primscene/sim/trajectory.h"
#include "sim_test_util.h"

namespace primscene::sim {
namespace {
using perception::PrimitiveType;
using testing::kDeg;
constexpr double kTol = 1e-6;  // surface parameters are computed from the model: near-exact

const Surface* Find(const Scene& scene, const std::string& object, const std::string& part) {
  for (const auto& s : scene.surfaces())
    if (s.object == object && s.part == part) return &s;
  return nullptr;
}

std::string ErrorOf(const SceneConfig& c) {
  try {
    Scene::Load(c);
  } catch (const SimError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, SurfaceTableMatchesTheTestModel) {
  auto scene = Scene::Load(testing::ModelConfig("test_scene.xml"));
  const Surface* top = Find(*scene, "box_a", "+z");
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(top->type, PrimitiveType::kPlane);
  EXPECT_NEAR(top->normal.z(), 1, kTol);
  EXPECT_NEAR(top->offset_m, 0.5, kTol);
  EXPECT_EQ(top->outline.size(), 4u);
  const Surface* front = Find(*scene, "box_a", "+x");  // box rotated 30 deg about z
  ASSERT_NE(front, nullptr);
  EXPECT_NEAR(front->normal.x(), std::cos(30 * kDeg), kTol);
  EXPECT_NEAR(front->normal.y(), std::sin(30 * kDeg), kTol);
  EXPECT_NEAR(front->offset_m, front->normal.dot(Eigen::Vector3d(1.6, 0.35, 0.25)) + 0.2, kTol);

  const Surface* wall = Find(*scene, "wall", "-x");
  ASSERT_NE(wall, nullptr);
  EXPECT_NEAR(wall->normal.x(), -1, kTol);
  EXPECT_NEAR(wall->offset_m, -3.0, kTol);  // front face at x = 3

  const Surface* side = Find(*scene, "cyl_a", "side");
  ASSERT_NE(side, nullptr);
  EXPECT_EQ(side->type, PrimitiveType::kCylinder);
  EXPECT_NEAR(side->radius_m, 0.1, kTol);
  EXPECT_NEAR(std::abs(side->axis.z()), 1, kTol);
  EXPECT_NEAR(side->axis_start.z() + side->axis_end.z(), 0.4, kTol);  // spans z 0..0.4
  EXPECT_NEAR(std::abs(side->axis_end.z() - side->axis_start.z()), 0.4, kTol);
  const Surface* cap = Find(*scene, "cyl_a", "cap+");
  ASSERT_NE(cap, nullptr);
  EXPECT_NEAR(cap->offset_m, 0.4, kTol);
  EXPECT_NEAR(cap->radius_m, 0.1, kTol);

  const Surface* lying = Find(*scene, "cyl_b", "side");  // axis along y
  ASSERT_NE(lying, nullptr);
  EXPECT_NEAR(std::abs(lying->axis.y()), 1, kTol);

  const Surface* ball = Find(*scene, "ball_a", "sphere");
  ASSERT_NE(ball, nullptr);
  EXPECT_NEAR((ball->center - Eigen::Vector3d(2.2, -0.05, 0.15)).norm(), 0, kTol);
  EXPECT_NEAR(ball->radius_m, 0.15, kTol);

  // The cone: MuJoCo re-centres the mesh; the true apex, axis and half-angle survive.
  const Surface* cone = Find(*scene, "cone_a", "side");
  ASSERT_NE(cone, nullptr);
  EXPECT_EQ(cone->type, PrimitiveType::kCone);
  EXPECT_NEAR((cone->apex - Eigen::Vector3d(1.8, -0.75, 0.3)).norm(), 0, 1e-5);
  EXPECT_NEAR(cone->axis.z(), -1, 1e-5);
  EXPECT_NEAR(cone->height_m, 0.3, 1e-5);
  EXPECT_NEAR(cone->half_angle_rad, std::atan(0.12 / 0.3), 1e-4);  // 48-gon: mean radius of the ring
  const Surface* base = Find(*scene, "cone_a", "base");
  ASSERT_NE(base, nullptr);
  EXPECT_NEAR(base->normal.z(), -1, 1e-5);
  EXPECT_NEAR(base->offset_m, 0, 1e-5);

  // Labels are unique and dense from kFirstSurfaceLabel.
  for (size_t i = 0; i < scene->surfaces().size(); ++i) EXPECT_EQ(scene->surfaces()[i].label, kFirstSurfaceLabel + i);
}

TEST(Scene, CoplanarTouchingFacesOfOneObjectAreOneSurface) {
  auto scene = Scene::Load(testing::ModelConfig("kitchen.xml"));
  std::vector<const Surface*> tops;
  for (const auto& s : scene->surfaces())
    if (s.object == "counter_top" && s.type == PrimitiveType::kPlane && s.normal.z() > 0.999) tops.push_back(&s);
  ASSERT_EQ(tops.size(), 1u) << "the counter top is several boxes but one plane";
  EXPECT_GE(tops[0]->geoms.size(), 2u);
  EXPECT_NEAR(tops[0]->offset_m, 0.90, 1e-6);
  EXPECT_EQ(tops[0]->outline.size(), 4 * tops[0]->geoms.size());
  // Every counter-top box's +z face maps to that label.
  const mjModel* m = scene->model();
  for (int g = 0; g < m->ngeom; ++g) {
    const std::string body = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]) ? mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]) : "";
    if (body == "counter_top" && m->geom_type[g] == mjGEOM_BOX) {
      EXPECT_EQ(scene->geom_face_labels()[g][4], tops[0]->label) << mj_id2name(m, mjOBJ_GEOM, g);
    }
  }
  // Faces of different objects never merge, even when coplanar (the drawer fronts).
  for (const auto& s : scene->surfaces()) {
    std::set<std::string> objects;
    for (const auto& g : s.geoms) {
      const int id = mj_name2id(m, mjOBJ_GEOM, g.c_str());
      ASSERT_GE(id, 0);
    }
    objects.insert(s.object);
    EXPECT_EQ(objects.size(), 1u);
  }
}

TEST(Scene, KitchenIsARealRoom) {
  auto scene = Scene::Load(testing::ModelConfig("kitchen.xml"));
  EXPECT_GE(scene->num_objects(), 30);
  EXPECT_GE(scene->surfaces().size(), 150u);
  std::set<std::string> classes;
  std::map<PrimitiveType, int> types;
  for (const auto& s : scene->surfaces()) {
    classes.insert(s.object_class);
    types[s.type]++;
  }
  for (const char* c : {"floor", "wall", "countertop", "cabinet", "drawer", "sink", "fridge", "table", "chair", "cup",
                        "bottle", "fruit", "box", "cone"})
    EXPECT_TRUE(classes.count(c)) << "no object of class " << c;
  EXPECT_GT(types[PrimitiveType::kCylinder], 5);
  EXPECT_GT(types[PrimitiveType::kSphere], 2);
  EXPECT_GE(types[PrimitiveType::kCone], 1);
  std::printf("[ kitchen ] %d objects, %zu surfaces (%d planes, %d cylinders, %d spheres, %d cones)\n",
              scene->num_objects(), scene->surfaces().size(), types[PrimitiveType::kPlane],
              types[PrimitiveType::kCylinder], types[PrimitiveType::kSphere], types[PrimitiveType::kCone]);
}

TEST(Scene, LyingConeKeepsItsTrueApex) {
  auto scene = Scene::Load(testing::ModelConfig("tabletop.xml"));
  const Surface* cone = Find(*scene, "cone_3", "side");
  ASSERT_NE(cone, nullptr);
  // The apex is vertex 0 as written, mapped through the geom's pose.
  const mjModel* m = scene->model();
  const int g = mj_name2id(m, mjOBJ_GEOM, cone->geoms[0].c_str());
  const int mesh = m->geom_dataid[g];
  const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = scene->data()->geom_xmat[9 * g + 3 * r + c];
  const Eigen::Vector3d apex = Eigen::Vector3d(scene->data()->geom_xpos + 3 * g) + R * Eigen::Vector3d(v[0], v[1], v[2]);
  EXPECT_NEAR((cone->apex - apex).norm(), 0, 1e-6);
  EXPECT_NEAR(cone->half_angle_rad, std::atan(0.04 / 0.12), 1e-3);
  EXPECT_NEAR(cone->height_m, 0.12, 1e-5);
  EXPECT_LT(std::abs(cone->axis.z()), 0.5) << "lying on its side";
}

TEST(Scene, ObjectsPlacedByConfig) {
  SceneConfig c = testing::ModelConfig("tabletop.xml");
  PlacedObject box{"rand_box", "box", "box", {0.05, 0.04, 0.03}, {1.0, 0.2, 0.78}, {0, 0, 30}};
  PlacedObject cyl{"rand_cup", "cup", "cylinder", {0.04, 0.06}, {0.9, -0.2, 0.81}};
  PlacedObject ball{"rand_ball", "fruit", "sphere", {0.035}, {1.1, 0.0, 0.785}};
  PlacedObject cone{"rand_cone", "cone", "cone", {0.05, 0.1}, {1.2, -0.35, 0.75}};
  c.objects = {box, cyl, ball, cone};
  auto scene = Scene::Load(c);
  const Surface* cone_side = Find(*scene, "rand_cone", "side");
  ASSERT_NE(cone_side, nullptr);
  EXPECT_EQ(cone_side->object_class, "cone");
  EXPECT_NEAR((cone_side->apex - Eigen::Vector3d(1.2, -0.35, 0.85)).norm(), 0, 1e-5);
  const Surface* top = Find(*scene, "rand_box", "+z");
  ASSERT_NE(top, nullptr);
  EXPECT_NEAR(top->offset_m, 0.81, 1e-6);
  EXPECT_EQ(Find(*scene, "rand_ball", "sphere")->object_class, "fruit");
  EXPECT_NEAR(Find(*scene, "rand_cup", "side")->radius_m, 0.04, 1e-9);
  // The temporary wrapper model is gone.
  for (const auto& e : std::filesystem::directory_iterator(PRIMSCENE_MODELS_DIR))
    EXPECT_EQ(e.path().filename().string().rfind(".primscene-", 0), std::string::npos) << e.path();
}

// scene.objects: every placed object's fields are checked when the config is read, each error
// naming the object's entry and field (an rgba component of 2 used to pass to MuJoCo as it was).
TEST(Scene, PlacedObjectFieldsAreChecked) {
  auto error = [](const std::string& objects) -> std::string {
    try {
      ConfigReader r(YAML::Load("{model: m.xml, objects: [" + objects + "]}"), "s.yaml");
      SceneConfig c;
      Read(r, ".", &c);
      r.Finish();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string box = "{name: b, class: box, type: box, size: [0.1, 0.1, 0.1], pos: [1, 0, 0]";
  EXPECT_EQ(error(box + "}"), "");
  EXPECT_NE(error(box + ", rgba: [1, 0, 0, 2]}").find("objects[0].rgba: every component must be in [0, 1]"),
            std::string::npos);
  EXPECT_NE(error("{name: b, class: box, type: box, size: [0.1, -1, 0.1], pos: [1, 0, 0]}").find("objects[0].size"),
            std::string::npos);
  EXPECT_NE(error(box + "}, " + box + "}").find("objects[1].name: duplicate object name 'b'"), std::string::npos);
  EXPECT_NE(error("{name: 'a\"b', class: box, type: box, size: [0.1, 0.1, 0.1], pos: [1, 0, 0]}")
                .find("objects[0].name: 'a\"b': letters, digits, '_' and '-' only"),
            std::string::npos);
  EXPECT_NE(error("{name: b, class: box, type: pill, size: [0.1], pos: [1, 0, 0]}").find("objects[0].type"),
            std::string::npos);
}

class BadScene : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest -j runs the tests of this fixture in parallel processes.
    dir_ = testing::TempDir(std::string("bad_scene_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  SceneConfig Write(const std::string& xml, const std::string& annotations) {
    std::ofstream(dir_ / "m.xml") << xml;
    std::ofstream(dir_ / "m.annotations.yaml") << annotations;
    SceneConfig c;
    c.model_file = (dir_ / "m.xml").string();
    c.robot_base_body = "bot";
    c.camera = "cam";
    return c;
  }
  std::filesystem::path dir_;
};

const char* kGoodXml = R"(<mujoco><worldbody>
  <geom name="floor" type="plane" size="3 3 0.1"/>
  <body name="thing" pos="1 0 0.2"><geom name="thing_g" type="box" size="0.1 0.1 0.1"/></body>
  <body name="bot"><camera name="cam" pos="0 0 1" xyaxes="0 -1 0 0 0 1"/></body>
</worldbody></mujoco>)";
const char* kGoodAnn = "objects:\n  floor: {class: floor}\n  thing: {class: box}\n";

TEST_F(BadScene, GoodModelLoads) { EXPECT_NO_THROW(Scene::Load(Write(kGoodXml, kGoodAnn))); }

TEST_F(BadScene, MissingModelNamesTheFile) {
  SceneConfig c = Write(kGoodXml, kGoodAnn);
  c.model_file = (dir_ / "nope.xml").string();
  EXPECT_NE(ErrorOf(c).find("nope.xml"), std::string::npos);
  // A folder given for the model (MuJoCo's "Include error: ... XML_ERROR_FILE_READ_ERROR").
  std::filesystem::create_directories(dir_ / "folder.xml");
  c.model_file = (dir_ / "folder.xml").string();
  EXPECT_NE(ErrorOf(c).find("folder.xml: a folder, not an MJCF file"), std::string::npos) << ErrorOf(c);
}

TEST_F(BadScene, MalformedMjcfNamesTheFileAndLine) {
  const std::string e = ErrorOf(Write("<mujoco><worldbody><geom type=\"box\" size=\"1\"></worldbody>", kGoodAnn));
  EXPECT_NE(e.find("m.xml"), std::string::npos) << e;
  EXPECT_NE(e.find("cannot load MJCF"), std::string::npos) << e;
}

// MuJoCo refuses a 'nan' in the XML but takes an 'inf' among a value's numbers as given (a box of
// size "0.1 0.1 inf" loaded, and its surface and its render with it): a non-finite number anywhere
// in the scene's geometry, poses, camera or lights is refused, naming the element and the field.
TEST_F(BadScene, InfiniteNumbersInTheModelAreRefused) {
  auto error_with = [&](const std::string& from, const std::string& to) {
    std::string xml = kGoodXml;
    const size_t at = xml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    xml.replace(at, from.size(), to);
    return ErrorOf(Write(xml, kGoodAnn));
  };
  const std::string size = error_with("size=\"0.1 0.1 0.1\"", "size=\"0.1 0.1 inf\"");
  EXPECT_NE(size.find("m.xml: geom 'thing_g': size[2] is inf"), std::string::npos) << size;
  const std::string pos = error_with("pos=\"1 0 0.2\"", "pos=\"1 -inf 0.2\"");
  EXPECT_NE(pos.find("m.xml: body 'thing': pos[1] is -inf"), std::string::npos) << pos;
  const std::string camera = error_with("<camera name=\"cam\" pos=\"0 0 1\"", "<camera name=\"cam\" pos=\"0 0 inf\"");
  EXPECT_NE(camera.find("camera 'cam': pos[2] is inf"), std::string::npos) << camera;
  const std::string light =
      error_with("<worldbody>", "<worldbody><light name=\"lamp\" pos=\"0 0 3\" specular=\"inf 0.1 0.1\"/>");
  EXPECT_NE(light.find("light 'lamp': specular[0] is inf"), std::string::npos) << light;
  // The same elements with finite numbers load.
  EXPECT_EQ(error_with("<worldbody>", "<worldbody><light name=\"lamp\" pos=\"0 0 3\" specular=\"0.3 0.1 0.1\"/>"), "");
}

TEST_F(BadScene, UnknownCameraAndBody) {
  SceneConfig c = Write(kGoodXml, kGoodAnn);
  c.camera = "eye";
  EXPECT_NE(ErrorOf(c).find("unknown camera 'eye'"), std::string::npos) << ErrorOf(c);
  c.camera = "cam";
  c.robot_base_body = "robbie";
  EXPECT_NE(ErrorOf(c).find("unknown body 'robbie'"), std::string::npos) << ErrorOf(c);
}

TEST_F(BadScene, UnannotatedGeomAndBadSidecar) {
  std::string e = ErrorOf(Write(kGoodXml, "objects:\n  floor: {class: floor}\n"));
  EXPECT_NE(e.find("thing_g"), std::string::npos) << e;
  e = ErrorOf(Write(kGoodXml, "objects:\n  floor: {clas: floor}\n"));
  EXPECT_NE(e.find("m.annotations.yaml"), std::string::npos) << e;
  e = ErrorOf(Write(kGoodXml, "objects: [\n"));
  EXPECT_NE(e.find("m.annotations.yaml"), std::string::npos) << e;
  // A name the model does not have (a misspelling was passed over without a word) and an empty class.
  e = ErrorOf(Write(kGoodXml, std::string(kGoodAnn) + "  thng: {class: box}\n"));
  EXPECT_NE(e.find("m.annotations.yaml: objects.thng: no body or geom of that name in"), std::string::npos) << e;
  e = ErrorOf(Write(kGoodXml, "objects:\n  floor: {class: floor}\n  thing: {class: ''}\n"));
  EXPECT_NE(e.find("m.annotations.yaml: objects.thing: the class is empty"), std::string::npos) << e;
  // A world geom's name is one (the floor here), as is a body's.
  EXPECT_EQ(ErrorOf(Write(kGoodXml, std::string(kGoodAnn) + "  thing_g: {class: box}\n")), "");
  std::filesystem::remove(dir_ / "m.annotations.yaml");
  e = ErrorOf([&] {
    SceneConfig c;
    c.model_file = (dir_ / "m.xml").string();
    c.robot_base_body = "bot";
    c.camera = "cam";
    return c;
  }());
  EXPECT_NE(e.find("annotation sidecar not found"), std::string::npos) << e;
}

// A placed object named like an object of the scene (here the floor, a world geom, which MuJoCo
// does not take as a repeated body name) joined it and gave it its class: the floor became a box.
TEST_F(BadScene, PlacedObjectNamedLikeASceneObjectIsRefused) {
  SceneConfig c = Write(kGoodXml, kGoodAnn);
  PlacedObject o;
  o.name = "floor";
  o.object_class = "box";
  o.size = {0.05, 0.05, 0.05};
  o.pos = {1, 1, 0.5};
  c.objects = {o};
  const std::string e = ErrorOf(c);
  EXPECT_NE(e.find("scene.objects[0].name: 'floor' is an object of the scene already"), std::string::npos) << e;
  c.objects[0].name = "crate";
  EXPECT_NO_THROW(Scene::Load(c));
}

// A trajectory that takes a limited joint outside its range (MuJoCo sets qpos as given, so the robot
// was drawn in a pose it cannot take) is refused before anything is rendered, in degrees for a hinge
// and metres for a slide.
// A robot with a slide joint (lift, metres) under a hinge (pan, degrees in the config).
const char* kJointedXml = R"(<mujoco><worldbody>
    <geom name="floor" type="plane" size="3 3 0.1"/>
    <body name="bot"><joint name="lift" type="slide" axis="0 0 1" range="0 0.5" limited="true"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
      <body name="head"><joint name="pan" type="hinge" axis="0 0 1" range="-30 60" limited="true"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <camera name="cam" pos="0 0 1" xyaxes="0 -1 0 0 0 1"/></body></body>
  </worldbody></mujoco>)";

TEST_F(BadScene, TrajectoryOutsideAJointsRangeIsRefused) {
  const std::string xml = kJointedXml;
  SimConfig c;
  c.scene = Write(xml, "objects:\n  floor: {class: floor}\n");
  auto error = [&](const std::string& joint, double value) {
    c.trajectory.keyframes = {Keyframe{0, {{joint, value}}}};
    try {
      Simulator s(c);
    } catch (const SimError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("pan", 100 * M_PI / 180).find("trajectory view 0 sets joint 'pan' to 100 deg, outside its range [-30, 60]"),
            std::string::npos)
      << error("pan", 100 * M_PI / 180);
  EXPECT_NE(error("lift", -0.25).find("sets joint 'lift' to -0.25 m, outside its range [0, 0.5]"), std::string::npos)
      << error("lift", -0.25);
}

// A camera's fovy in (0, 180) degrees and a positive statistic extent (the clip planes' scale):
// fovy -10 ended the process (exit 134, no file named), 0 gave infinite focal lengths, 180 and an
// extent of 0 an empty ground truth reported as a failed run.
TEST_F(BadScene, CameraFieldOfViewAndExtentAreChecked) {
  auto error_with = [&](const std::string& from, const std::string& to) {
    std::string xml = kGoodXml;
    xml.replace(xml.find(from), from.size(), to);
    return ErrorOf(Write(xml, kGoodAnn));
  };
  for (const char* fovy : {"-10", "0", "180"}) {
    const std::string e = error_with("<camera name=\"cam\"", std::string("<camera name=\"cam\" fovy=\"") + fovy + "\"");
    EXPECT_NE(e.find("m.xml: camera 'cam': fovy"), std::string::npos) << fovy << ": " << e;
    EXPECT_NE(e.find("must lie in (0, 180) degrees"), std::string::npos) << fovy << ": " << e;
  }
  EXPECT_EQ(error_with("<camera name=\"cam\"", "<camera name=\"cam\" fovy=\"60\""), "");
  const std::string extent = error_with("<worldbody>", "<statistic extent=\"0\"/><worldbody>");
  EXPECT_NE(extent.find("m.xml: statistic extent 0.000000 must be > 0"), std::string::npos) << extent;
}

// fixed_joints_deg and joints_deg give hinges' angles: a slide joint there (5 "degrees" of a base's
// x moved it 0.087 m) is refused; the keyframes' base x and y, in metres, still drive slides.
TEST_F(BadScene, DegreesForASlideJointAreRefused) {
  const std::string xml = kJointedXml;
  SimConfig c;
  c.scene = Write(xml, "objects:\n  floor: {class: floor}\n");
  c.trajectory.keyframes = {Keyframe{0, {{"pan", 10 * M_PI / 180}, {"lift", 0.2}}}};
  EXPECT_NO_THROW(Simulator s(c)) << "a slide in metres";
  c.trajectory.degree_joints = {"lift"};
  try {
    Simulator s(c);
    ADD_FAILURE() << "no error";
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("sets joint 'lift' in degrees, but it is not a hinge"), std::string::npos)
        << e.what();
  }
  c.trajectory.degree_joints = {"pan"};
  EXPECT_NO_THROW(Simulator s(c));
}

TEST_F(BadScene, UnsupportedGeomTypeIsNamed) {
  const std::string xml = R"(<mujoco><worldbody>
    <body name="thing"><geom name="pill" type="capsule" size="0.1 0.2"/></body>
    <body name="bot"><camera name="cam"/></body></worldbody></mujoco>)";
  const std::string e = ErrorOf(Write(xml, "objects:\n  thing: {class: pill}\n"));
  EXPECT_NE(e.find("pill"), std::string::npos) << e;
}

TEST(Trajectory, KeyframesInterpolateAndHold) {
  ConfigReader r(YAML::Load(R"({keyframes: [
      {view: 0, base: [0, 0, 0], neck: [0, 10, 0]},
      {view: 4, base: [2, 0, 90]},
      {view: 6, neck: [0, 30, 0], joints_deg: {arm_l_elbow: 20}}]})"),
                 "t.yaml");
  TrajectoryConfig c;
  Read(r, &c);
  r.Finish();
  const auto views = Expand(c);
  ASSERT_EQ(views.size(), 7u);
  EXPECT_DOUBLE_EQ(views[2].joints.at("base_x"), 1.0);
  EXPECT_DOUBLE_EQ(views[2].joints.at("base_yaw"), 45 * kDeg);
  EXPECT_DOUBLE_EQ(views[4].joints.at("neck_pitch"), 10 * kDeg);  // held from view 0 to view 4
  EXPECT_DOUBLE_EQ(views[5].joints.at("neck_pitch"), 20 * kDeg);
  EXPECT_DOUBLE_EQ(views[6].joints.at("base_x"), 2.0);
  EXPECT_DOUBLE_EQ(views[6].joints.at("arm_l_elbow"), 20 * kDeg);
  EXPECT_DOUBLE_EQ(views[3].stamp_s, 3.0);
  // The joints given in degrees by name, for the simulator's hinge check.
  EXPECT_EQ(c.degree_joints, std::set<std::string>{"arm_l_elbow"});
}

TEST(Trajectory, BadKeyframesAreConfigErrors) {
  auto error = [](const std::string& yaml) -> std::string {
    try {
      ConfigReader r(YAML::Load(yaml), "t.yaml");
      TrajectoryConfig c;
      Read(r, &c);
      r.Finish();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("{keyframes: [{view: 3}, {view: 2}]}").find("keyframes[1].view"), std::string::npos);
  EXPECT_NE(error("{keyframes: [{view: 0, base: [1, 2]}]}").find("keyframes[0].base"), std::string::npos);
  EXPECT_NE(error("{keyframes: [{view: 0, nek: [1, 2, 3]}]}").find("keyframes[0].nek"), std::string::npos);
  EXPECT_NE(error("{type: poses, poses: [[0, 0, 1]]}").find("poses[0]"), std::string::npos);
  // A NaN pose placed the camera nowhere: the render then failed with "the ground-truth cloud is empty".
  EXPECT_NE(error("{type: poses, poses: [[0, 0, 1, 0, 0, 0, 1], [0, .nan, 1, 0, 0, 0, 1]]}")
                .find("poses[1]: contains a non-finite number"),
            std::string::npos);
  EXPECT_NE(error("{type: spline}").find("type"), std::string::npos);
  EXPECT_NE(error("{keyframes: []}").find("keyframes"), std::string::npos);
}

TEST(Trajectory, ExplicitPosesPlaceTheCamera) {
  auto scene = Scene::Load(testing::ModelConfig("test_scene.xml"));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-1.9, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.5, -0.2, 1.4);
  View view;
  view.T_world_camera = T;
  Apply(view, scene.get());
  EXPECT_LT((scene->CameraPose().matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Scene, CameraLooksAlongTheRobotsXAtZeroJoints) {
  auto scene = Scene::Load(testing::ModelConfig("test_scene.xml"));
  scene->Forward();
  const Eigen::Isometry3d T = scene->CameraPose();
  EXPECT_NEAR(T.linear().col(2).x(), 1, 1e-9);   // optical z forward = world +x
  EXPECT_NEAR(T.linear().col(0).y(), -1, 1e-9);  // optical x right = world -y
  EXPECT_NEAR(T.linear().col(1).z(), -1, 1e-9);  // optical y down = world -z
  EXPECT_GT(T.translation().z(), 1.5);
  EXPECT_LT(T.translation().z(), 1.6);
  const auto K = scene->intrinsics();
  EXPECT_NEAR(K.fy_px, 240 / std::tan(22.5 * kDeg), 1e-9);
  EXPECT_EQ(K.width_px, 640);
}

}  // namespace
}  // namespace primscene::sim
