#include "primscene/sim/scene.h"

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <atomic>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>

#include "primscene/sim/sim_error.h"

namespace fs = std::filesystem;

namespace primscene::sim {
using perception::PrimitiveType;

// --- MuJoCo's error and warning callbacks -------------------------------------------------------
namespace {

std::mutex g_warning_mutex;
std::vector<std::string> g_warnings;

// MuJoCo calls this for fatal internal errors; its default handler calls exit() with no context.
// We must not throw through MuJoCo's C frames, so print a clear message and exit non-zero.
void OnMujocoError(const char* msg) {
  std::fprintf(stderr, "primscene: fatal MuJoCo error: %s\n", msg);
  std::fflush(stderr);
  std::_Exit(3);
}

void OnMujocoWarning(const char* msg) {
  std::lock_guard<std::mutex> lock(g_warning_mutex);
  g_warnings.emplace_back(msg);
}

void InstallMujocoHandlers() {
  mju_user_error = OnMujocoError;
  mju_user_warning = OnMujocoWarning;
}

std::string Name(const mjModel* m, mjtObj type, int id) {
  const char* n = mj_id2name(m, type, id);
  return n ? n : "";
}

Eigen::Matrix3d GeomRotation(const mjData* d, int g) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = d->geom_xmat[9 * g + 3 * r + c];
  return R;
}
Eigen::Vector3d GeomPosition(const mjData* d, int g) {
  return {d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]};
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Writes an MJCF file that includes `model_file` and adds the configured objects. It is written
// next to the model (MuJoCo resolves include paths relative to the top-level file's folder).
std::string WriteWrapperModel(const SceneConfig& c) {
  static std::atomic<int> counter{0};
  const fs::path model(c.model_file);
  const fs::path wrapper =
      model.parent_path() / (".primscene-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + ".xml");
  std::ostringstream assets, bodies;
  for (const auto& o : c.objects) {
    const Eigen::Quaterniond q = Eigen::AngleAxisd(o.euler_deg[0] * M_PI / 180, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(o.euler_deg[1] * M_PI / 180, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(o.euler_deg[2] * M_PI / 180, Eigen::Vector3d::UnitZ());
    bodies << "    <body name=\"" << o.name << "\" pos=\"" << Fmt(o.pos[0]) << " " << Fmt(o.pos[1]) << " "
           << Fmt(o.pos[2]) << "\" quat=\"" << Fmt(q.w()) << " " << Fmt(q.x()) << " " << Fmt(q.y()) << " "
           << Fmt(q.z()) << "\">\n      <geom name=\"" << o.name << "_geom\" contype=\"0\" conaffinity=\"0\" rgba=\""
           << Fmt(o.rgba[0]) << " " << Fmt(o.rgba[1]) << " " << Fmt(o.rgba[2]) << " " << Fmt(o.rgba[3]) << "\" ";
    if (o.type == "box") {
      bodies << "type=\"box\" size=\"" << Fmt(o.size[0]) << " " << Fmt(o.size[1]) << " " << Fmt(o.size[2]) << "\"";
    } else if (o.type == "cylinder") {
      bodies << "type=\"cylinder\" size=\"" << Fmt(o.size[0]) << " " << Fmt(o.size[1]) << "\"";
    } else if (o.type == "sphere") {
      bodies << "type=\"sphere\" size=\"" << Fmt(o.size[0]) << "\"";
    } else {  // cone: apex first, then the base ring (see models/README conventions)
      assets << "    <mesh name=\"cone_" << o.name << "\" vertex=\"0 0 " << Fmt(o.size[1]);
      for (int i = 0; i < 48; ++i) {
        const double a = 2 * M_PI * i / 48;
        assets << "  " << Fmt(o.size[0] * std::cos(a)) << " " << Fmt(o.size[0] * std::sin(a)) << " 0";
      }
      assets << "\"/>\n";
      bodies << "type=\"mesh\" mesh=\"cone_" << o.name << "\"";
    }
    bodies << "/>\n    </body>\n";
  }
  std::ofstream f(wrapper);
  if (!f) throw SimError("cannot write the scene wrapper next to " + c.model_file + " (is the folder writable?)");
  f << "<mujoco model=\"" << model.stem().string() << "+objects\">\n  <include file=\"" << model.filename().string()
    << "\"/>\n  <asset>\n" << assets.str() << "  </asset>\n  <worldbody>\n" << bodies.str() << "  </worldbody>\n</mujoco>\n";
  return wrapper.string();
}

std::map<std::string, std::string> LoadAnnotations(const std::string& file) {
  YAML::Node root;
  try {
    root = LoadYamlFile(file);
  } catch (const ConfigError& e) {
    throw SimError(std::string("annotations: ") + e.what());
  }
  std::map<std::string, std::string> classes;
  const YAML::Node objects = root["objects"];
  if (!objects || !objects.IsMap()) throw SimError(file + ": expected a mapping 'objects: {name: {class: ...}}'");
  for (const auto& kv : objects) {
    const std::string name = kv.first.Scalar();
    if (!kv.second.IsMap() || !kv.second["class"] || !kv.second["class"].IsScalar())
      throw SimError(file + ": objects." + name + ": expected {class: <name>}");
    for (const auto& field : kv.second)
      if (field.first.Scalar() != "class")
        throw SimError(file + ": objects." + name + ": unknown key '" + field.first.Scalar() + "'");
    classes[name] = kv.second["class"].Scalar();
    if (classes[name].empty()) throw SimError(file + ": objects." + name + ": the class is empty");
  }
  for (const auto& kv : root)
    if (kv.first.Scalar() != "objects") throw SimError(file + ": unknown key '" + kv.first.Scalar() + "'");
  return classes;
}

// Union-find over faces.
struct Dsu {
  std::vector<int> parent;
  explicit Dsu(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int i) { return parent[i] == i ? i : parent[i] = Find(parent[i]); }
  void Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// A planar rectangle (box face) for the coplanar-touching merge.
struct Rect {
  int object = -1;
  Eigen::Vector3d n, c, u, v;
  double hu = 0, hv = 0;
};

bool CoplanarTouching(const Rect& a, const Rect& b) {
  constexpr double kCosTol = 0.99996;  // 0.5 deg
  constexpr double kTol_m = 1e-3;
  if (a.object != b.object || a.n.dot(b.n) < kCosTol) return false;
  if (std::abs(a.n.dot(b.c - a.c)) > kTol_m) return false;
  for (const Eigen::Vector3d& w : {a.u, a.v, b.u, b.v}) {
    const double ra = a.hu * std::abs(a.u.dot(w)) + a.hv * std::abs(a.v.dot(w));
    const double rb = b.hu * std::abs(b.u.dot(w)) + b.hv * std::abs(b.v.dot(w));
    if (std::abs((b.c - a.c).dot(w)) > ra + rb + kTol_m) return false;
  }
  return true;
}

}  // namespace

// --- config -----------------------------------------------------------------------------------
void Read(ConfigReader& r, const std::string& base_dir, SceneConfig* c) {
  r.ReadPath("model", &c->model_file, base_dir);
  if (c->model_file.empty()) throw ConfigError(r.Where("model", "required: the MJCF scene file"));
  r.ReadPath("annotations", &c->annotations_file, base_dir);
  r.Read("robot_base_body", &c->robot_base_body);
  r.Read("camera", &c->camera);
  r.Read("width_px", &c->width_px, 16, 4096);
  r.Read("height_px", &c->height_px, 16, 4096);
  r.Read("znear_m", &c->znear_m, 1e-3, 10);
  r.Read("zfar_m", &c->zfar_m, 0.1, 1000);
  r.Read("slices", &c->slices, 8, 512);
  r.Read("stacks", &c->stacks, 4, 256);
  if (c->zfar_m <= c->znear_m) throw ConfigError(r.Where("zfar_m", "must be larger than znear_m"));
  const size_t n = r.SequenceSize("objects");
  std::set<std::string> names;
  for (size_t i = 0; i < n; ++i) {
    ConfigReader o = r.Item("objects", i);
    PlacedObject p;
    o.Read("name", &p.name);
    if (p.name.empty()) throw ConfigError(o.Where("name", "required"));
    // The name goes into the MJCF the object is placed by (a body, a geom, a mesh): a quote in it
    // broke that XML, reported at a line of a file the user never saw.
    if (!std::all_of(p.name.begin(), p.name.end(),
                     [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-'; }))
      throw ConfigError(o.Where("name", "'" + p.name + "': letters, digits, '_' and '-' only"));
    if (!names.insert(p.name).second) throw ConfigError(o.Where("name", "duplicate object name '" + p.name + "'"));
    o.Read("class", &p.object_class);
    if (p.object_class.empty()) throw ConfigError(o.Where("class", "required"));
    o.ReadChoice("type", &p.type, {"box", "cylinder", "sphere", "cone"});
    const int expected = p.type == "box" ? 3 : p.type == "sphere" ? 1 : 2;
    o.Read("size", &p.size, expected);
    for (double s : p.size)
      if (!(s > 0)) throw ConfigError(o.Where("size", "every size must be > 0"));
    o.Read("pos", &p.pos, 3);
    o.Read("euler_deg", &p.euler_deg, 3);
    o.Read("rgba", &p.rgba, 4);
    for (double v : p.rgba)
      if (!(v >= 0 && v <= 1)) throw ConfigError(o.Where("rgba", "every component must be in [0, 1]"));
    c->objects.push_back(p);
  }
}

// --- Scene ------------------------------------------------------------------------------------
Scene::~Scene() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

namespace {

// MuJoCo refuses a 'nan' in the XML (a warning, an error here) but takes 'inf' among a value's
// numbers as given: a box of size "0.3 0.6 inf", a light of specular "inf 0.1 0.1". The scene's
// geometry, poses, camera, lights and colours must be finite; the first value that is not is named
// with its element.
void RequireFiniteModel(const mjModel* m, const std::string& file) {
  auto check = [&](const auto* values, int count, int width, mjtObj type, const char* kind, const char* field) {
    for (int i = 0; i < count; ++i)
      for (int k = 0; k < width; ++k) {
        const double v = static_cast<double>(values[static_cast<size_t>(i) * width + k]);
        if (std::isfinite(v)) continue;
        const char* name = type == mjOBJ_UNKNOWN ? nullptr : mj_id2name(m, type, i);
        const std::string element =
            std::string(kind) + (name ? " '" + std::string(name) + "'" : " #" + std::to_string(i));
        throw SimError(file + ": " + element + ": " + field + "[" + std::to_string(k) + "] is " +
                       (std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf") + "; the scene's numbers must be finite");
      }
  };
  check(m->body_pos, m->nbody, 3, mjOBJ_BODY, "body", "pos");
  check(m->body_quat, m->nbody, 4, mjOBJ_BODY, "body", "quat");
  check(m->body_ipos, m->nbody, 3, mjOBJ_BODY, "body", "ipos");
  check(m->body_iquat, m->nbody, 4, mjOBJ_BODY, "body", "iquat");
  check(m->geom_size, m->ngeom, 3, mjOBJ_GEOM, "geom", "size");
  check(m->geom_pos, m->ngeom, 3, mjOBJ_GEOM, "geom", "pos");
  check(m->geom_quat, m->ngeom, 4, mjOBJ_GEOM, "geom", "quat");
  check(m->geom_rbound, m->ngeom, 1, mjOBJ_GEOM, "geom", "rbound");
  check(m->geom_rgba, m->ngeom, 4, mjOBJ_GEOM, "geom", "rgba");
  check(m->jnt_range, m->njnt, 2, mjOBJ_JOINT, "joint", "range");
  check(m->qpos0, m->nq, 1, mjOBJ_UNKNOWN, "qpos0", "value");
  check(m->cam_pos, m->ncam, 3, mjOBJ_CAMERA, "camera", "pos");
  check(m->cam_quat, m->ncam, 4, mjOBJ_CAMERA, "camera", "quat");
  check(m->cam_fovy, m->ncam, 1, mjOBJ_CAMERA, "camera", "fovy");
  check(m->light_pos, m->nlight, 3, mjOBJ_LIGHT, "light", "pos");
  check(m->light_dir, m->nlight, 3, mjOBJ_LIGHT, "light", "dir");
  check(m->light_attenuation, m->nlight, 3, mjOBJ_LIGHT, "light", "attenuation");
  check(m->light_ambient, m->nlight, 3, mjOBJ_LIGHT, "light", "ambient");
  check(m->light_diffuse, m->nlight, 3, mjOBJ_LIGHT, "light", "diffuse");
  check(m->light_specular, m->nlight, 3, mjOBJ_LIGHT, "light", "specular");
  check(m->mat_emission, m->nmat, 1, mjOBJ_MATERIAL, "material", "emission");
  check(m->mat_specular, m->nmat, 1, mjOBJ_MATERIAL, "material", "specular");
  check(m->mat_shininess, m->nmat, 1, mjOBJ_MATERIAL, "material", "shininess");
  check(m->mat_reflectance, m->nmat, 1, mjOBJ_MATERIAL, "material", "reflectance");
  check(m->mat_rgba, m->nmat, 4, mjOBJ_MATERIAL, "material", "rgba");
  for (int i = 0; i < m->nmesh; ++i)
    check(m->mesh_vert + 3 * static_cast<size_t>(m->mesh_vertadr[i]), 1, 3 * m->mesh_vertnum[i], mjOBJ_UNKNOWN,
          (std::string("mesh '") + mj_id2name(m, mjOBJ_MESH, i) + "'").c_str(), "vertex");
  check(m->vis.headlight.ambient, 1, 3, mjOBJ_UNKNOWN, "visual/headlight", "ambient");
  check(m->vis.headlight.diffuse, 1, 3, mjOBJ_UNKNOWN, "visual/headlight", "diffuse");
  check(m->vis.headlight.specular, 1, 3, mjOBJ_UNKNOWN, "visual/headlight", "specular");
  check(&m->stat.extent, 1, 1, mjOBJ_UNKNOWN, "statistic", "extent");
  check(m->stat.center, 1, 3, mjOBJ_UNKNOWN, "statistic", "center");
}

}  // namespace

std::unique_ptr<Scene> Scene::Load(const SceneConfig& config) {
  InstallMujocoHandlers();
  std::unique_ptr<Scene> scene(new Scene());
  scene->config_ = config;
  SceneConfig& c = scene->config_;
  if (!fs::exists(c.model_file)) throw SimError("scene model not found: " + c.model_file);
  if (fs::is_directory(c.model_file)) throw SimError(c.model_file + ": a folder, not an MJCF file (scene.model)");
  if (c.annotations_file.empty()) {
    fs::path p(c.model_file);
    c.annotations_file = (p.parent_path() / (p.stem().string() + ".annotations.yaml")).string();
  }

  {
    std::lock_guard<std::mutex> lock(g_warning_mutex);
    g_warnings.clear();
  }
  char error[1024] = "";
  std::string load_file = c.model_file;
  if (!c.objects.empty()) load_file = WriteWrapperModel(c);
  scene->model_ = mj_loadXML(load_file.c_str(), nullptr, error, sizeof error);
  if (load_file != c.model_file) fs::remove(load_file);
  if (!scene->model_) throw SimError(c.model_file + ": cannot load MJCF: " + error);
  {
    std::lock_guard<std::mutex> lock(g_warning_mutex);
    if (!g_warnings.empty()) throw SimError(c.model_file + ": MuJoCo warning while loading: " + g_warnings.front());
  }
  RequireFiniteModel(scene->model_, c.model_file);
  mjModel* m = scene->model_;
  scene->data_ = mj_makeData(m);
  if (!fs::exists(c.annotations_file))
    throw SimError("annotation sidecar not found: " + c.annotations_file + " (for " + c.model_file + ")");
  auto classes = LoadAnnotations(c.annotations_file);
  // Every annotated name is a body or a geom of the model: a misspelt one ("boxx_1") was passed
  // over without a word, as an unknown config key would be, and its object then failed as
  // unannotated or, below an annotated body, took that body's class.
  for (const auto& entry : classes)
    if (mj_name2id(m, mjOBJ_BODY, entry.first.c_str()) < 0 && mj_name2id(m, mjOBJ_GEOM, entry.first.c_str()) < 0)
      throw SimError(c.annotations_file + ": objects." + entry.first + ": no body or geom of that name in " +
                     c.model_file);
  // A placed object named like one of the scene's (a body, or a world geom such as the floor) would
  // become part of it, and give it its class: the floor came out as a box.
  for (size_t i = 0; i < c.objects.size(); ++i)
    if (classes.count(c.objects[i].name))
      throw SimError("scene.objects[" + std::to_string(i) + "].name: '" + c.objects[i].name +
                     "' is an object of the scene already (" + c.annotations_file + ")");
  for (const auto& o : c.objects) classes[o.name] = o.object_class;

  scene->camera_id_ = mj_name2id(m, mjOBJ_CAMERA, c.camera.c_str());
  if (scene->camera_id_ < 0) throw SimError(c.model_file + ": unknown camera '" + c.camera + "' (scene.camera)");
  const int robot_body = mj_name2id(m, mjOBJ_BODY, c.robot_base_body.c_str());
  if (robot_body < 0)
    throw SimError(c.model_file + ": unknown body '" + c.robot_base_body + "' (scene.robot_base_body)");
  // A field of view in (0, 180) degrees: -10 ended the process in the sensor model's check (exit
  // 134, naming no file), 0 gave infinite focal lengths and 180 an empty ground truth.
  const double fovy = m->cam_fovy[scene->camera_id_];
  if (!(fovy > 0 && fovy < 180))
    throw SimError(c.model_file + ": camera '" + c.camera + "': fovy " + std::to_string(fovy) +
                   " must lie in (0, 180) degrees");
  // The clip planes below are divided by it: extent="0" gave an empty ground truth, reported as a
  // failed run.
  if (!(m->stat.extent > 0))
    throw SimError(c.model_file + ": statistic extent " + std::to_string(m->stat.extent) + " must be > 0");
  scene->intrinsics_ = perception::Intrinsics::FromFovy(fovy * M_PI / 180.0, c.width_px, c.height_px);
  // Metric clip planes, whatever the scene's statistic.extent.
  m->vis.map.znear = static_cast<float>(c.znear_m / m->stat.extent);
  m->vis.map.zfar = static_cast<float>(c.zfar_m / m->stat.extent);
  m->vis.quality.numslices = c.slices;
  m->vis.quality.numstacks = c.stacks;
  // The renderer's offscreen buffer is the image's size, single-sampled and without a shadow map,
  // whatever the model's <visual> asks: the label pass must read each pixel's own geom (a
  // multisampled buffer blends them, and its labels read back empty), and shadows are never drawn.
  // A model's offsamples="-1", shadowsize="-1" or offwidth="100000" ended the process in MuJoCo's
  // "framebuffer is not complete" (exit 3, naming neither file nor attribute); offsamples="64" gave
  // an empty ground truth.
  m->vis.global.offwidth = c.width_px;
  m->vis.global.offheight = c.height_px;
  m->vis.quality.offsamples = 0;
  m->vis.quality.shadowsize = 0;

  // The robot: the subtree of robot_base_body.
  std::vector<bool> body_is_robot(m->nbody, false);
  for (int b = 1; b < m->nbody; ++b)
    for (int a = b; a > 0; a = m->body_parentid[a])
      if (a == robot_body) {
        body_is_robot[b] = true;
        break;
      }
  scene->geom_is_robot_.resize(m->ngeom);
  for (int g = 0; g < m->ngeom; ++g) scene->geom_is_robot_[g] = body_is_robot[m->geom_bodyid[g]];

  mj_forward(m, scene->data_);
  scene->BuildSurfaces(classes);
  return scene;
}

void Scene::BuildSurfaces(const std::map<std::string, std::string>& classes) {
  const mjModel* m = model_;
  const mjData* d = data_;
  // Objects: nearest annotated body up the tree, or the geom's own name on the world body.
  std::vector<std::string> object_names;
  std::map<std::string, int> object_index;
  object_of_geom_.assign(m->ngeom, -1);
  for (int g = 0; g < m->ngeom; ++g) {
    if (geom_is_robot_[g]) continue;
    std::string object;
    for (int b = m->geom_bodyid[g]; b > 0 && object.empty(); b = m->body_parentid[b])
      if (classes.count(Name(m, mjOBJ_BODY, b))) object = Name(m, mjOBJ_BODY, b);
    if (object.empty() && classes.count(Name(m, mjOBJ_GEOM, g))) object = Name(m, mjOBJ_GEOM, g);
    if (object.empty()) {
      const std::string gname = Name(m, mjOBJ_GEOM, g), bname = Name(m, mjOBJ_BODY, m->geom_bodyid[g]);
      throw SimError(config_.annotations_file + ": geom '" + (gname.empty() ? "#" + std::to_string(g) : gname) +
                     "' (body '" + bname + "') belongs to no annotated object; add its body to 'objects'");
    }
    auto it = object_index.emplace(object, static_cast<int>(object_names.size()));
    if (it.second) object_names.push_back(object);
    object_of_geom_[g] = it.first->second;
  }
  num_objects_ = static_cast<int>(object_names.size());

  // Faces of every geom, before merging. Each face becomes one Surface candidate.
  struct Face {
    int geom;
    Surface surface;
    bool is_rect = false;
    Rect rect;
  };
  std::vector<Face> faces;
  geom_face_labels_.assign(m->ngeom, {});
  std::vector<std::vector<int>> geom_faces(m->ngeom);
  for (int g = 0; g < m->ngeom; ++g) {
    if (geom_is_robot_[g]) {
      geom_face_labels_[g].assign(6, kRobotLabel);
      continue;
    }
    const Eigen::Matrix3d R = GeomRotation(d, g);
    const Eigen::Vector3d x = GeomPosition(d, g);
    const double* size = m->geom_size + 3 * g;
    const std::string gname = Name(m, mjOBJ_GEOM, g);
    Surface base;
    base.object = object_names[object_of_geom_[g]];
    base.object_class = classes.at(base.object);
    base.geoms = {gname};
    auto add = [&](Surface s, const Rect* rect = nullptr) {
      Face f;
      f.geom = g;
      f.surface = std::move(s);
      if (rect) {
        f.is_rect = true;
        f.rect = *rect;
        f.rect.object = object_of_geom_[g];
      }
      geom_faces[g].push_back(static_cast<int>(faces.size()));
      faces.push_back(std::move(f));
    };
    auto plane = [&](const Eigen::Vector3d& n, const Eigen::Vector3d& c, const char* part) {
      Surface s = base;
      s.type = PrimitiveType::kPlane;
      s.normal = n;
      s.offset_m = n.dot(c);
      s.part = part;
      return s;
    };
    switch (m->geom_type[g]) {
      case mjGEOM_PLANE:
        add(plane(R.col(2), x, "+z"));
        break;
      case mjGEOM_BOX: {
        static const char* kParts[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
        for (int k = 0; k < 6; ++k) {
          const int a = k / 2;
          const double sign = (k % 2 == 0) ? 1.0 : -1.0;
          const Eigen::Vector3d n = sign * R.col(a);
          const Eigen::Vector3d c = x + sign * size[a] * R.col(a);
          Surface s = plane(n, c, kParts[k]);
          Rect rect;
          rect.n = n;
          rect.c = c;
          rect.u = R.col((a + 1) % 3);
          rect.v = R.col((a + 2) % 3);
          rect.hu = size[(a + 1) % 3];
          rect.hv = size[(a + 2) % 3];
          for (int cu : {-1, 1})
            for (int cv : {-1, 1}) s.outline.push_back(c + cu * rect.hu * rect.u + cv * cu * rect.hv * rect.v);
          add(s, &rect);
        }
        break;
      }
      case mjGEOM_CYLINDER: {
        const Eigen::Vector3d w = R.col(2);
        Surface side = base;
        side.type = PrimitiveType::kCylinder;
        side.part = "side";
        side.axis = w;
        side.axis_start = x - size[1] * w;
        side.axis_end = x + size[1] * w;
        side.radius_m = size[0];
        add(side);
        for (double sign : {1.0, -1.0}) {
          Surface cap = plane(sign * w, x + sign * size[1] * w, sign > 0 ? "cap+" : "cap-");
          cap.center = x + sign * size[1] * w;
          cap.radius_m = size[0];
          add(cap);
        }
        break;
      }
      case mjGEOM_SPHERE: {
        Surface s = base;
        s.type = PrimitiveType::kSphere;
        s.part = "sphere";
        s.center = x;
        s.radius_m = size[0];
        add(s);
        break;
      }
      case mjGEOM_MESH: {
        const int mesh = m->geom_dataid[g];
        const std::string mname = Name(m, mjOBJ_MESH, mesh);
        if (mname.rfind("cone", 0) != 0)
          throw SimError(config_.model_file + ": geom '" + gname + "': mesh '" + mname +
                         "' has no ground-truth surface model (only meshes named cone* are cones)");
        const int nv = m->mesh_vertnum[mesh];
        const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
        auto vert = [&](int i) { return Eigen::Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]); };
        // The apex is the one vertex off the plane of all the others (order-independent, so it
        // survives MuJoCo's re-centring and any reordering).
        int apex = -1;
        double best = std::numeric_limits<double>::infinity();
        for (int i = 0; i < nv; ++i) {
          Eigen::Vector3d mean = Eigen::Vector3d::Zero();
          for (int k = 0; k < nv; ++k)
            if (k != i) mean += vert(k);
          mean /= (nv - 1);
          Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
          for (int k = 0; k < nv; ++k)
            if (k != i) cov += (vert(k) - mean) * (vert(k) - mean).transpose();
          const double flat = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues()(0);
          if (flat < best) {
            best = flat;
            apex = i;
          }
        }
        LocalCone lc;
        lc.apex = vert(apex);
        lc.base_center = Eigen::Vector3d::Zero();
        for (int k = 0; k < nv; ++k)
          if (k != apex) lc.base_center += vert(k);
        lc.base_center /= (nv - 1);
        for (int k = 0; k < nv; ++k)
          if (k != apex) lc.radius_m += (vert(k) - lc.base_center).norm() / (nv - 1);
        cones_[g] = lc;
        Surface side = base;
        side.type = PrimitiveType::kCone;
        side.part = "side";
        side.apex = x + R * lc.apex;
        const Eigen::Vector3d base_w = x + R * lc.base_center;
        side.height_m = (base_w - side.apex).norm();
        side.axis = (base_w - side.apex) / side.height_m;
        side.radius_m = lc.radius_m;
        side.half_angle_rad = std::atan(lc.radius_m / side.height_m);
        add(side);
        Surface bottom = plane(side.axis, base_w, "base");
        bottom.center = base_w;
        bottom.radius_m = lc.radius_m;
        add(bottom);
        break;
      }
      default:
        throw SimError(config_.model_file + ": geom '" + gname +
                       "': geom type has no ground-truth surface model; use box, cylinder, sphere, "
                       "plane or a cone mesh");
    }
  }

  // Merge coplanar touching box faces of one object. Only faces of the same object can merge, so
  // compare within each object's faces.
  Dsu dsu(static_cast<int>(faces.size()));
  std::map<int, std::vector<int>> rects_of_object;
  for (size_t i = 0; i < faces.size(); ++i)
    if (faces[i].is_rect) rects_of_object[faces[i].rect.object].push_back(static_cast<int>(i));
  for (const auto& kv : rects_of_object) {
    const auto& ids = kv.second;
    for (size_t a = 0; a < ids.size(); ++a)
      for (size_t b = a + 1; b < ids.size(); ++b)
        if (faces[ids[a]].geom != faces[ids[b]].geom && CoplanarTouching(faces[ids[a]].rect, faces[ids[b]].rect))
          dsu.Unite(ids[a], ids[b]);
  }
  std::map<int, uint16_t> label_of_root;
  for (size_t i = 0; i < faces.size(); ++i) {
    const int root = dsu.Find(static_cast<int>(i));
    auto it = label_of_root.find(root);
    if (it == label_of_root.end()) {
      if (surfaces_.size() + kFirstSurfaceLabel > 65535) throw SimError("more than 65533 surfaces");
      const uint16_t label = static_cast<uint16_t>(surfaces_.size() + kFirstSurfaceLabel);
      it = label_of_root.emplace(root, label).first;
      Surface s = faces[i].surface;
      s.label = label;
      surfaces_.push_back(std::move(s));
    } else if (static_cast<int>(i) != root) {
      Surface& s = surfaces_[it->second - kFirstSurfaceLabel];
      const std::string& g = faces[i].surface.geoms.front();
      if (std::find(s.geoms.begin(), s.geoms.end(), g) == s.geoms.end()) s.geoms.push_back(g);
      s.outline.insert(s.outline.end(), faces[i].surface.outline.begin(), faces[i].surface.outline.end());
    }
  }
  for (int g = 0; g < m->ngeom; ++g)
    for (int f : geom_faces[g]) geom_face_labels_[g].push_back(label_of_root.at(dsu.Find(f)));
}

const Surface* Scene::FindSurface(uint16_t label) const {
  if (label < kFirstSurfaceLabel || label - kFirstSurfaceLabel >= static_cast<int>(surfaces_.size())) return nullptr;
  return &surfaces_[label - kFirstSurfaceLabel];
}

bool Scene::HasJoint(const std::string& name) const { return mj_name2id(model_, mjOBJ_JOINT, name.c_str()) >= 0; }

bool Scene::JointRange(const std::string& name, double* lo, double* hi) const {
  const int j = mj_name2id(model_, mjOBJ_JOINT, name.c_str());
  if (j < 0 || !model_->jnt_limited[j]) return false;
  *lo = model_->jnt_range[2 * j];
  *hi = model_->jnt_range[2 * j + 1];
  return true;
}

bool Scene::IsHinge(const std::string& name) const {
  const int j = mj_name2id(model_, mjOBJ_JOINT, name.c_str());
  return j >= 0 && model_->jnt_type[j] == mjJNT_HINGE;
}

void Scene::SetJoint(const std::string& name, double value) {
  const int j = mj_name2id(model_, mjOBJ_JOINT, name.c_str());
  if (j < 0) throw SimError(config_.model_file + ": unknown joint '" + name + "'");
  if (model_->jnt_type[j] != mjJNT_HINGE && model_->jnt_type[j] != mjJNT_SLIDE)
    throw SimError(config_.model_file + ": joint '" + name + "' is not a hinge or slide");
  data_->qpos[model_->jnt_qposadr[j]] = value;
}

double Scene::Joint(const std::string& name) const {
  const int j = mj_name2id(model_, mjOBJ_JOINT, name.c_str());
  if (j < 0) throw SimError(config_.model_file + ": unknown joint '" + name + "'");
  return data_->qpos[model_->jnt_qposadr[j]];
}

void Scene::Forward() {
  mj_kinematics(model_, data_);
  mj_comPos(model_, data_);
  mj_camlight(model_, data_);
}

// MuJoCo cameras look along -z with +y up; the optical frame is that rotated 180 deg about x.
static const Eigen::Matrix3d kMujocoFromOptical = Eigen::Vector3d(1, -1, -1).asDiagonal();

Eigen::Isometry3d Scene::CameraPose() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = data_->cam_xmat[9 * camera_id_ + 3 * r + c];
  T.linear() = R * kMujocoFromOptical;
  T.translation() = Eigen::Vector3d(data_->cam_xpos + 3 * camera_id_);
  return T;
}

void Scene::PlaceCamera(const Eigen::Isometry3d& T_world_camera) {
  mj_kinematics(model_, data_);
  const int body = model_->cam_bodyid[camera_id_];
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = data_->xmat[9 * body + 3 * r + c];
  T_world_body.linear() = R;
  T_world_body.translation() = Eigen::Vector3d(data_->xpos + 3 * body);
  Eigen::Isometry3d T_world_mjcam = T_world_camera;
  T_world_mjcam.linear() = T_world_camera.linear() * kMujocoFromOptical;  // kMujocoFromOptical is its own inverse
  const Eigen::Isometry3d T_body_cam = T_world_body.inverse() * T_world_mjcam;
  const Eigen::Quaterniond q(T_body_cam.linear());
  for (int i = 0; i < 3; ++i) model_->cam_pos[3 * camera_id_ + i] = T_body_cam.translation()(i);
  model_->cam_quat[4 * camera_id_ + 0] = q.w();
  model_->cam_quat[4 * camera_id_ + 1] = q.x();
  model_->cam_quat[4 * camera_id_ + 2] = q.y();
  model_->cam_quat[4 * camera_id_ + 3] = q.z();
  Forward();
}

std::vector<LinkBox> Scene::ArmLinkBoxes() const {
  std::vector<LinkBox> boxes;
  for (int g = 0; g < model_->ngeom; ++g) {
    if (!geom_is_robot_[g] || model_->geom_type[g] != mjGEOM_BOX) continue;
    const std::string name = Name(model_, mjOBJ_GEOM, g);
    if (name.rfind("arm_", 0) != 0) continue;
    LinkBox b;
    b.name = name;
    b.T_world_box.linear() = GeomRotation(data_, g);
    b.T_world_box.translation() = GeomPosition(data_, g);
    b.half_extents_m = Eigen::Vector3d(model_->geom_size + 3 * g);
    boxes.push_back(b);
  }
  return boxes;
}

}  // namespace primscene::sim
