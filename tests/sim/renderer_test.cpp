// The label renderer against MuJoCo's analytic ray caster (mj_ray), on the test scene.
#include "primscene/sim/renderer.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "primscene/sim/sim_error.h"
#include "sim_test_util.h"

namespace primscene::sim {
namespace {
using testing::kDeg;

// Tolerances of the issue: depth within 1 mm up to 3.5 m (noise off); labels agree with mj_ray's
// geom on >= 99.5 % of non-edge pixels.
constexpr double kDepthTol_m = 1e-3;
constexpr double kMaxTestDepth_m = 3.5;
constexpr double kMinLabelAgreement = 0.995;
constexpr int kStride_px = 4;  // every 4th pixel in both directions: 19200 rays per view
// MuJoCo renders spheres and cylinders as facets (scene.slices x scene.stacks = 64 x 32: at most
// 0.2 mm inside a 15 cm sphere). Along a grazing ray that radial gap grows as 1 / cos(incidence),
// so the 1 mm depth bound is checked up to 75 deg incidence (the sensor model drops pixels above
// 80 deg anyway); at any incidence the gap measured along the surface normal stays below 0.5 mm.
constexpr double kMaxDepthCheckIncidence_rad = 75 * M_PI / 180;
constexpr double kNormalTol_m = 0.5e-3;

class RendererTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = Scene::Load(testing::ModelConfig("test_scene.xml")).release();
    renderer_ = new Renderer(scene_, RenderConfig{});
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete scene_;
  }
  // Puts the head at a view and renders it.
  static void View(double base_x, double base_y, double yaw_deg, double neck_yaw_deg, double pitch_deg,
                   LabelledDepth* out) {
    scene_->SetJoint("base_x", base_x);
    scene_->SetJoint("base_y", base_y);
    scene_->SetJoint("base_yaw", yaw_deg * kDeg);
    scene_->SetJoint("neck_yaw", neck_yaw_deg * kDeg);
    scene_->SetJoint("neck_pitch", pitch_deg * kDeg);
    scene_->Forward();
    renderer_->RenderLabelledDepth(out, true, true);
  }
  // World ray of pixel (u, v).
  static Eigen::Vector3d Ray(int u, int v) {
    const auto K = scene_->intrinsics();
    return scene_->CameraPose().linear() * K.Backproject(u, v, 1.0).normalized();
  }
  static bool IsEdge(const cv::Mat& geom_ids, int u, int v) {
    const int g = geom_ids.at<int>(v, u);
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= geom_ids.cols || vv >= geom_ids.rows) return true;
        if (geom_ids.at<int>(vv, uu) != g) return true;
      }
    return false;
  }
  static Scene* scene_;
  static Renderer* renderer_;
};
Scene* RendererTest::scene_ = nullptr;
Renderer* RendererTest::renderer_ = nullptr;

struct ViewParams {
  double x, y, yaw, neck_yaw, pitch;
};
const ViewParams kViews[] = {{0, 0, 0, 0, 20}, {0.3, 0.2, 10, -15, 30}, {-0.5, -0.3, -5, 10, 15}};

TEST_F(RendererTest, DepthAndGeomMatchMjRay) {
  for (const auto& vp : kViews) {
    LabelledDepth ld;
    View(vp.x, vp.y, vp.yaw, vp.neck_yaw, vp.pitch, &ld);
    const Eigen::Vector3d origin = scene_->CameraPose().translation();
    const Eigen::Vector3d optical_axis = scene_->CameraPose().linear().col(2);
    int compared = 0, agree = 0, depth_checked = 0, grazing = 0;
    double max_gap = 0;
    double max_err = 0;
    for (int v = 1; v < ld.depth_m.rows - 1; v += kStride_px)
      for (int u = 1; u < ld.depth_m.cols - 1; u += kStride_px) {
        if (IsEdge(ld.geom_ids, u, v)) continue;
        const Eigen::Vector3d dir = Ray(u, v);
        int geom = -1;
        const double dist = mj_ray(scene_->model(), scene_->data(), origin.data(), dir.data(), nullptr, 1, -1, &geom);
        ++compared;
        const int rendered = ld.geom_ids.at<int>(v, u);
        if (rendered == geom) ++agree;
        if (geom >= 0 && rendered == geom) {
          const double z_ray = dist * dir.dot(optical_axis);
          const cv::Vec3f n = ld.normals.at<cv::Vec3f>(v, u);
          const Eigen::Vector3d n_world = scene_->CameraPose().linear() * Eigen::Vector3d(n[0], n[1], n[2]);
          const double cos_incidence = std::abs(n_world.dot(dir));
          const double normal_gap = std::abs(ld.depth_m.at<float>(v, u) - z_ray) / dir.dot(optical_axis) * cos_incidence;
          if (z_ray <= kMaxTestDepth_m) {
            EXPECT_LE(normal_gap, kNormalTol_m) << "at (" << u << ", " << v << ")";
            max_gap = std::max(max_gap, normal_gap);
          }
          if (z_ray <= kMaxTestDepth_m && std::acos(std::min(1.0, cos_incidence)) > kMaxDepthCheckIncidence_rad) {
            ++grazing;
          } else if (z_ray <= kMaxTestDepth_m) {
            const double err = std::abs(ld.depth_m.at<float>(v, u) - z_ray);
            if (err > kDepthTol_m) {
              ADD_FAILURE() << "depth error " << 1000 * err << " mm at (" << u << ", " << v << ") on geom "
                            << mj_id2name(scene_->model(), mjOBJ_GEOM, geom);
            }
            max_err = std::max(max_err, err);
            ++depth_checked;
          }
        } else if (geom < 0) {
          EXPECT_TRUE(std::isnan(ld.depth_m.at<float>(v, u))) << "no hit but depth at " << u << "," << v;
        } else {
          // mj_ray and the renderer disagree on the geom: counted above, nothing more to check.
        }
      }
    ASSERT_GT(compared, 10000);
    ASSERT_GT(depth_checked, 5000);
    EXPECT_GE(double(agree) / compared, kMinLabelAgreement) << agree << " of " << compared;
    std::printf("[ view base (%.1f, %.1f) ] %d rays, geom agreement %.4f, depth max error %.3g mm over %d pixels (%d grazing > 75 deg), max gap along the normal %.3g mm\n",
                vp.x, vp.y, compared, double(agree) / compared, 1000 * max_err, depth_checked, grazing, 1000 * max_gap);
  }
}

TEST_F(RendererTest, PixelsLandOnTheirSurface) {
  // The hit point of mj_ray lies on the surface the pixel's label names (right box face, right
  // cylinder cap or side, right cone part): distance below 2 mm.
  for (const auto& vp : kViews) {
    LabelledDepth ld;
    View(vp.x, vp.y, vp.yaw, vp.neck_yaw, vp.pitch, &ld);
    const Eigen::Vector3d origin = scene_->CameraPose().translation();
    int checked = 0, on_surface = 0;
    std::map<std::string, int> parts_seen;
    for (int v = 1; v < ld.depth_m.rows - 1; v += kStride_px)
      for (int u = 1; u < ld.depth_m.cols - 1; u += kStride_px) {
        const uint16_t label = ld.labels.at<uint16_t>(v, u);
        const Surface* s = scene_->FindSurface(label);
        if (!s || IsEdge(ld.geom_ids, u, v)) continue;
        // Skip pixels next to a label change (face edges within one geom).
        bool label_edge = false;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) label_edge |= ld.labels.at<uint16_t>(v + dv, u + du) != label;
        if (label_edge) continue;
        const Eigen::Vector3d dir = Ray(u, v);
        int geom = -1;
        const double dist = mj_ray(scene_->model(), scene_->data(), origin.data(), dir.data(), nullptr, 1, -1, &geom);
        if (geom < 0) continue;
        ++checked;
        const Eigen::Vector3d hit = origin + dist * dir;
        if (std::abs(s->Distance(hit)) < 2e-3) ++on_surface;
        parts_seen[s->object + ":" + s->part]++;
      }
    ASSERT_GT(checked, 5000);
    EXPECT_GE(double(on_surface) / checked, kMinLabelAgreement) << on_surface << " of " << checked;
    if (vp.pitch == 20) {
      // Box faces and cylinder caps are told apart.
      EXPECT_GT(parts_seen["box_a:+z"], 20);
      EXPECT_GT(parts_seen["box_a:-x"] + parts_seen["box_a:-y"] + parts_seen["box_a:+y"], 20);
      EXPECT_GT(parts_seen["cyl_a:cap+"], 20);
      EXPECT_GT(parts_seen["cyl_a:side"], 20);
      EXPECT_GT(parts_seen["cone_a:side"], 20);
      EXPECT_GT(parts_seen["ball_a:sphere"], 20);
    }
  }
}

TEST_F(RendererTest, PlanesBackProjectOntoTheTruePlane) {
  LabelledDepth ld;
  View(0, 0, 0, 0, 20, &ld);
  const auto K = scene_->intrinsics();
  const Eigen::Isometry3d T = scene_->CameraPose();
  std::map<std::string, double> max_err;
  std::map<std::string, int> count;
  for (int v = 0; v < ld.depth_m.rows; ++v)
    for (int u = 0; u < ld.depth_m.cols; ++u) {
      const Surface* s = scene_->FindSurface(ld.labels.at<uint16_t>(v, u));
      const float z = ld.depth_m.at<float>(v, u);
      if (!s || s->type != perception::PrimitiveType::kPlane || !(z <= kMaxTestDepth_m)) continue;
      const double err = std::abs(s->Distance(T * K.Backproject(u, v, z)));
      const std::string key = s->object + ":" + s->part;
      max_err[key] = std::max(max_err[key], err);
      count[key]++;
    }
  ASSERT_GT(count["floor:+z"], 10000);
  ASSERT_GT(count["wall:-x"], 10000);
  for (const auto& kv : max_err) {
    if (count[kv.first] < 200) continue;  // tiny slivers are all edge pixels
    EXPECT_LE(kv.second, kDepthTol_m) << kv.first << " over " << count[kv.first] << " pixels";
  }
}

// Every pixel's face faces the camera, edge pixels included: a hit near an edge goes to the
// nearest face the camera can see (before, the unprojection's few tenths of a millimetre sent some
// to the face behind the edge, e.g. a box's bottom, and the ground truth had one-pixel surfaces).
TEST_F(RendererTest, NormalsAreUnitAndFaceTheCamera) {
  LabelledDepth ld;
  View(0, 0, 0, 0, 20, &ld);
  const auto K = scene_->intrinsics();
  int checked = 0, bad = 0;
  for (int v = 0; v < ld.depth_m.rows; ++v)
    for (int u = 0; u < ld.depth_m.cols; ++u) {
      if (ld.labels.at<uint16_t>(v, u) < kFirstSurfaceLabel) continue;
      const cv::Vec3f n = ld.normals.at<cv::Vec3f>(v, u);
      const Eigen::Vector3d nn(n[0], n[1], n[2]);
      const Eigen::Vector3d ray = K.Backproject(u, v, 1).normalized();
      ++checked;
      if (std::abs(nn.norm() - 1) > 1e-3 || nn.dot(ray) > 0.02) ++bad;  // outward normals face the camera
    }
  ASSERT_GT(checked, 200000);
  EXPECT_EQ(bad, 0) << bad << " of " << checked;
}

TEST_F(RendererTest, TheHeadIsNeverSeen) {
  // Looking straight ahead, up and to the sides, no robot geom is in view (arms hang down).
  for (double pitch : {-20.0, 0.0, 20.0})
    for (double yaw : {-60.0, 0.0, 60.0}) {
      LabelledDepth ld;
      View(0, 0, 0, yaw, pitch, &ld);
      EXPECT_EQ(cv::countNonZero(ld.labels == kRobotLabel), 0) << "yaw " << yaw << " pitch " << pitch;
    }
}

// In the kitchen (long ranges, objects standing on the floor and against walls), no pixel is
// labelled with a plane face that faces away from the camera: before faces had to face the camera,
// edge pixels went to faces such as the bottom of a wall, and the 58-view ground-truth cloud had 31
// one-point surfaces.
TEST(RendererKitchen, NoPixelIsLabelledWithAFaceThatFacesAway) {
  auto scene = Scene::Load(testing::ModelConfig("kitchen.xml"));
  Renderer renderer(scene.get(), RenderConfig{});
  // Base [x, y, yaw] and neck [yaw, pitch] of kitchen58 views 0, 10 and 22.
  const double views[][5] = {{1.7, 1.5, 180, -50, 35}, {1.7, 2.3, 90, 60, 35}, {2.9, 2.3, 90, 50, 30}};
  const auto K = scene->intrinsics();
  int checked = 0, away = 0;
  for (const auto& vw : views) {
    scene->SetJoint("base_x", vw[0]);
    scene->SetJoint("base_y", vw[1]);
    scene->SetJoint("base_yaw", vw[2] * kDeg);
    scene->SetJoint("neck_yaw", vw[3] * kDeg);
    scene->SetJoint("neck_pitch", vw[4] * kDeg);
    scene->Forward();
    LabelledDepth ld;
    renderer.RenderLabelledDepth(&ld, false, false);
    const Eigen::Isometry3d T = scene->CameraPose();
    for (int v = 0; v < ld.labels.rows; ++v)
      for (int u = 0; u < ld.labels.cols; ++u) {
        const Surface* s = scene->FindSurface(ld.labels.at<uint16_t>(v, u));
        const float z = ld.depth_m.at<float>(v, u);
        if (!s || s->type != perception::PrimitiveType::kPlane || !std::isfinite(z)) continue;
        const Eigen::Vector3d to_eye = (T.translation() - T * K.Backproject(u, v, z)).normalized();
        ++checked;
        if (s->normal.dot(to_eye) < -0.05) ++away;
      }
  }
  ASSERT_GT(checked, 500000);
  EXPECT_EQ(away, 0) << away << " of " << checked << " plane pixels";
}

TEST(RendererTabletop, ArmsAreLabelledAsTheRobot) {
  auto scene = Scene::Load(testing::ModelConfig("tabletop.xml"));
  Renderer renderer(scene.get(), RenderConfig{});
  for (const char* side : {"l", "r"}) {
    const double roll = side[0] == 'l' ? -15 : 15;
    scene->SetJoint(std::string("arm_") + side + "_shoulder_pitch", -75 * kDeg);
    scene->SetJoint(std::string("arm_") + side + "_shoulder_roll", roll * kDeg);
    scene->SetJoint(std::string("arm_") + side + "_elbow", 30 * kDeg);
    scene->SetJoint(std::string("arm_") + side + "_wrist", 15 * kDeg);
  }
  scene->SetJoint("neck_pitch", 40 * kDeg);
  scene->Forward();
  LabelledDepth ld;
  renderer.RenderLabelledDepth(&ld, false, true);
  const int robot_pixels = cv::countNonZero(ld.labels == kRobotLabel);
  EXPECT_GT(robot_pixels, 2000);
  int wrong = 0;
  for (int v = 0; v < ld.labels.rows; ++v)
    for (int u = 0; u < ld.labels.cols; ++u) {
      const int g = ld.geom_ids.at<int>(v, u);
      if (g >= 0 && scene->IsRobotGeom(g) != (ld.labels.at<uint16_t>(v, u) == kRobotLabel)) ++wrong;
    }
  EXPECT_EQ(wrong, 0);
  // No surface of the table is attributed to the robot, and the arm boxes are reported.
  for (const auto& s : scene->surfaces()) EXPECT_NE(s.object, "armar_base");
  const auto boxes = scene->ArmLinkBoxes();
  EXPECT_GE(boxes.size(), 6u);
  std::printf("[ tabletop ] robot pixels %d, arm link boxes %zu\n", robot_pixels, boxes.size());
}

// The renderer's offscreen buffer is the image's size, single-sampled and without a shadow map,
// whatever the model's <visual> asks: offsamples="-1", shadowsize="-1" or offwidth="100000" ended
// the process in MuJoCo's "framebuffer is not complete" (exit 3), and offsamples="64" read every
// label back empty. Each such model renders the plain model's depth and labels, to the bit.
TEST(RendererVisual, TheModelsBufferSettingsDoNotReachTheRender) {
  const auto dir = testing::TempDir("renderer_visual");
  std::filesystem::copy(PRIMSCENE_MODELS_DIR, dir / "models", std::filesystem::copy_options::recursive);
  const std::string plain_visual =
      "<global offwidth=\"640\" offheight=\"480\"/>\n    <quality offsamples=\"0\" shadowsize=\"0\"/>";
  std::stringstream text;
  text << std::ifstream(dir / "models" / "test_scene.xml").rdbuf();
  const std::string xml = text.str();
  ASSERT_NE(xml.find(plain_visual), std::string::npos);
  auto render = [&](const std::string& visual) {
    std::string variant = xml;
    variant.replace(variant.find(plain_visual), plain_visual.size(), visual);
    std::ofstream(dir / "models" / "variant.xml") << variant;
    std::filesystem::copy_file(dir / "models" / "test_scene.annotations.yaml",
                               dir / "models" / "variant.annotations.yaml",
                               std::filesystem::copy_options::overwrite_existing);
    SceneConfig c;
    c.model_file = (dir / "models" / "variant.xml").string();
    auto scene = Scene::Load(c);
    Renderer renderer(scene.get(), RenderConfig{});
    scene->SetJoint("neck_pitch", 20 * kDeg);
    scene->Forward();
    LabelledDepth ld;
    renderer.RenderLabelledDepth(&ld, false);
    return ld;
  };
  const LabelledDepth plain = render(plain_visual);
  ASSERT_GT(cv::countNonZero(plain.labels >= kFirstSurfaceLabel), 100000);
  for (const std::string visual :
       {"<global offwidth=\"100000\" offheight=\"480\"/>\n    <quality offsamples=\"0\" shadowsize=\"0\"/>",
        "<global offwidth=\"640\" offheight=\"480\"/>\n    <quality offsamples=\"-1\" shadowsize=\"-1\"/>",
        "<global offwidth=\"64\" offheight=\"48\"/>\n    <quality offsamples=\"64\" shadowsize=\"100000\"/>"}) {
    const LabelledDepth ld = render(visual);
    EXPECT_EQ(cv::countNonZero(ld.labels != plain.labels), 0) << visual;
    // Depth: NaN where nothing is hit in both, so compare the patterns and the values apart.
    cv::Mat a = plain.depth_m.clone(), b = ld.depth_m.clone();
    EXPECT_EQ(cv::countNonZero(a != a), cv::countNonZero(b != b)) << visual;
    cv::patchNaNs(a, -1);
    cv::patchNaNs(b, -1);
    EXPECT_EQ(cv::countNonZero(a != b), 0) << visual;
  }
  std::filesystem::remove_all(dir);
}

TEST(EglContext, ARendererSurvivesTheDestructionOfAnother) {
  // EGL displays are shared by the whole process: destroying one renderer must not terminate the
  // display under another one (this broke `run` with experiment.repeat > 1).
  auto scene_a = Scene::Load(testing::ModelConfig("test_scene.xml"));
  auto scene_b = Scene::Load(testing::ModelConfig("test_scene.xml"));
  auto first = std::make_unique<Renderer>(scene_a.get(), RenderConfig{});
  Renderer second(scene_b.get(), RenderConfig{});
  first.reset();
  scene_b->SetJoint("neck_pitch", 20 * kDeg);
  scene_b->Forward();
  LabelledDepth ld;
  ASSERT_NO_THROW(second.RenderLabelledDepth(&ld, false));
  EXPECT_GT(cv::countNonZero(ld.labels >= kFirstSurfaceLabel), 100000);
}

TEST(EglContext, UnknownPlatformIsASetupError) {
  EXPECT_THROW(EglContext("wayland"), SimError);
}

}  // namespace
}  // namespace primscene::sim
