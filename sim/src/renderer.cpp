#include "primscene/sim/renderer.h"

#include <EGL/egl.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "primscene/sim/sim_error.h"

namespace primscene::sim {

void Read(ConfigReader& r, RenderConfig* c) {
  r.ReadChoice("egl_platform", &c->egl_platform, {"auto", "device", "surfaceless", "default"});
  r.Read("rgb", &c->rgb);
  r.Read("decode_threads", &c->decode_threads, 1, 64);
}

namespace {
constexpr int kMaxOverlays = 4096;  // overlay shapes beyond this are not drawn
}  // namespace

struct Renderer::Impl {
  mjvScene scn;
  mjvOption opt;
  mjvCamera cam;
  mjvPerturb pert;
  mjrContext con;
  mjrRect viewport{0, 0, 0, 0};
  std::vector<unsigned char> rgb;
  std::vector<float> depth;
  std::vector<uint32_t> bgra;      // label pass colour ids, GL's native 8-bit BGRA
  std::vector<uint32_t> depth24s8;  // label pass depth as stored (24-bit depth, 8-bit stencil)
  PFNGLBINDFRAMEBUFFERPROC bind_framebuffer = nullptr;
  // Per-geom transform from the optical frame into the geom's frame, for the current view.
  std::vector<Eigen::Matrix3f> A;
  std::vector<Eigen::Vector3f> b;
};

Renderer::Renderer(Scene* scene, const RenderConfig& config)
    : scene_(scene), config_(config), impl_(std::make_unique<Impl>()) {
  egl_ = std::make_unique<EglContext>(config.egl_platform);
  Impl& I = *impl_;
  mjModel* m = scene_->mutable_model();
  mjv_defaultScene(&I.scn);
  mjv_defaultOption(&I.opt);
  mjv_defaultCamera(&I.cam);
  mjv_defaultPerturb(&I.pert);
  mjr_defaultContext(&I.con);
  mjv_makeScene(m, &I.scn, m->ngeom + kMaxOverlays + 64);
  mjr_makeContext(m, &I.con, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &I.con);
  if (I.con.currentBuffer != mjFB_OFFSCREEN) throw SimError("MuJoCo: offscreen framebuffer not supported by this GL");
  const int W = scene_->config().width_px, H = scene_->config().height_px;
  if (I.con.offWidth < W || I.con.offHeight < H)
    throw SimError("MuJoCo offscreen buffer " + std::to_string(I.con.offWidth) + "x" +
                   std::to_string(I.con.offHeight) + " is smaller than the requested image");
  I.viewport = {0, 0, W, H};
  I.cam.type = mjCAMERA_FIXED;
  I.cam.fixedcamid = scene_->camera_id();
  I.rgb.resize(static_cast<size_t>(W) * H * 3);
  I.bgra.resize(static_cast<size_t>(W) * H);
  I.depth24s8.resize(static_cast<size_t>(W) * H);
  // Reading the label pass in the framebuffer's own formats avoids llvmpipe's per-pixel format
  // conversion in glReadPixels (GL_RGB + GL_FLOAT cost about 5 ms per 640x480 frame).
  I.bind_framebuffer = reinterpret_cast<PFNGLBINDFRAMEBUFFERPROC>(eglGetProcAddress("glBindFramebuffer"));
  I.depth.resize(static_cast<size_t>(W) * H);
  I.A.resize(m->ngeom);
  I.b.resize(m->ngeom);
  // Neither pass needs these; shadows and reflections would also cost time.
  I.scn.flags[mjRND_SHADOW] = 0;
  I.scn.flags[mjRND_REFLECTION] = 0;
  I.scn.flags[mjRND_SKYBOX] = 0;
  I.scn.flags[mjRND_FOG] = 0;
  I.scn.flags[mjRND_HAZE] = 0;
}

Renderer::~Renderer() {
  try {
    egl_->MakeCurrent();  // MuJoCo frees its GL objects in the current context
  } catch (const SimError&) {
    // The context is gone already; its GL objects went with it. Destructors must not throw.
  }
  mjr_freeContext(&impl_->con);
  mjv_freeScene(&impl_->scn);
}

namespace {

// Local face index and local normal of a hit point q in the frame of geom g (see
// Scene::geom_face_labels for the face order); `eye` is the camera centre in that frame. A hit
// goes to the nearest face among those facing the camera: the unprojected depth is a few tenths
// of a millimetre off, and near an edge the nearest face can be one the camera cannot see (the
// bottom of a wall standing on the floor), which gave the ground truth one-pixel surfaces.
inline int ClassifyFace(int type, const double* size, const Scene::LocalCone* cone, const Eigen::Vector3f& q,
                        const Eigen::Vector3f& eye, Eigen::Vector3f* n) {
  switch (type) {
    case mjGEOM_BOX: {
      int best = -1;
      float best_d = std::numeric_limits<float>::infinity();
      float best_sign = 1.f;
      for (int pass = 0; pass < 2 && best < 0; ++pass)  // pass 1: every face (a camera inside the box)
        for (int a = 0; a < 3; ++a) {
          const float sign = q[a] >= 0 ? 1.f : -1.f;
          if (pass == 0 && sign * eye[a] <= static_cast<float>(size[a])) continue;  // faces away
          const float d = std::abs(static_cast<float>(size[a]) - std::abs(q[a]));
          if (d < best_d) {
            best_d = d;
            best = a;
            best_sign = sign;
          }
        }
      *n = Eigen::Vector3f::Zero();
      (*n)[best] = best_sign;
      return 2 * best + (best_sign > 0 ? 0 : 1);
    }
    case mjGEOM_CYLINDER: {
      const float rho = std::hypot(q.x(), q.y());
      float d_side = std::abs(rho - static_cast<float>(size[0]));
      float d_cap = std::abs(std::abs(q.z()) - static_cast<float>(size[1]));
      const bool cap_faces_eye = (q.z() >= 0 ? eye.z() : -eye.z()) > static_cast<float>(size[1]);
      const bool side_faces_eye = std::hypot(eye.x(), eye.y()) > static_cast<float>(size[0]);
      if (cap_faces_eye != side_faces_eye) {
        if (!cap_faces_eye) d_cap = std::numeric_limits<float>::infinity();
        else d_side = std::numeric_limits<float>::infinity();
      }
      if (d_side <= d_cap && rho > 0) {
        *n = Eigen::Vector3f(q.x() / rho, q.y() / rho, 0);
        return 0;
      }
      *n = Eigen::Vector3f(0, 0, q.z() >= 0 ? 1.f : -1.f);
      return q.z() >= 0 ? 1 : 2;
    }
    case mjGEOM_SPHERE:
      *n = q.normalized();
      return 0;
    case mjGEOM_PLANE:
      *n = Eigen::Vector3f::UnitZ();
      return 0;
    case mjGEOM_MESH: {  // a cone
      const Eigen::Vector3f apex = cone->apex.cast<float>(), base = cone->base_center.cast<float>();
      const Eigen::Vector3f axis_vec = base - apex;
      const float h = axis_vec.norm();
      const Eigen::Vector3f w = axis_vec / h;  // apex -> base
      const float r = static_cast<float>(cone->radius_m);
      const Eigen::Vector3f d = q - apex;
      const float along = d.dot(w);
      const Eigen::Vector3f radial_vec = d - along * w;
      const float rho = radial_vec.norm();
      float d_base = std::abs(along - h);
      if ((eye - apex).dot(w) <= h) d_base = std::numeric_limits<float>::infinity();  // base faces away
      const float s = std::sqrt(h * h + r * r);
      const float d_side = std::abs(rho * h - along * r) / s;  // distance from the side
      if (d_side <= d_base && rho > 0) {
        const Eigen::Vector3f e = radial_vec / rho;
        *n = (h * e - r * w) / s;
        return 0;
      }
      *n = w;
      return 1;
    }
    default:
      *n = Eigen::Vector3f::Zero();
      return 0;
  }
}

}  // namespace

void Renderer::RenderLabelledDepth(LabelledDepth* out, bool with_normals, bool with_geom_ids) {
  egl_->MakeCurrent();
  Impl& I = *impl_;
  const mjModel* m = scene_->model();
  mjData* d = scene_->data();
  const int W = I.viewport.width, H = I.viewport.height;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  mjv_updateScene(m, d, &I.opt, &I.pert, &I.cam, mjCAT_ALL, &I.scn);
  I.scn.flags[mjRND_SEGMENT] = 1;
  I.scn.flags[mjRND_IDCOLOR] = 1;
  mjr_render(I.viewport, &I.scn, &I.con);
  glFinish();  // llvmpipe rasterises asynchronously: without this the draw would be timed as readback
  const auto t1 = Clock::now();
  const bool raw = I.bind_framebuffer != nullptr && I.con.offFBO != 0;
  if (raw) {
    I.bind_framebuffer(GL_READ_FRAMEBUFFER, I.con.offFBO);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, W, H, GL_BGRA, GL_UNSIGNED_BYTE, I.bgra.data());
    glReadPixels(0, 0, W, H, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, I.depth24s8.data());
    mjr_restoreBuffer(&I.con);
  } else {
    mjr_readPixels(I.rgb.data(), I.depth.data(), I.viewport, &I.con);
  }
  const auto t2 = Clock::now();
  I.scn.flags[mjRND_SEGMENT] = 0;
  I.scn.flags[mjRND_IDCOLOR] = 0;

  out->depth_m.create(H, W, CV_32FC1);
  out->labels.create(H, W, CV_16UC1);
  if (with_normals) out->normals.create(H, W, CV_32FC3);
  if (with_geom_ids) out->geom_ids.create(H, W, CV_32SC1);

  const perception::Intrinsics K = scene_->intrinsics();
  const Eigen::Isometry3d T_wc = scene_->CameraPose();
  const double znear = m->vis.map.znear * m->stat.extent, zfar = m->vis.map.zfar * m->stat.extent;
  const float a = static_cast<float>(znear), c = static_cast<float>(1.0 - znear / zfar);
  const float inv_fx = static_cast<float>(1 / K.fx_px), inv_fy = static_cast<float>(1 / K.fy_px);
  const float cx = static_cast<float>(K.cx_px), cy = static_cast<float>(K.cy_px);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto& face_labels = scene_->geom_face_labels();
  const auto& cones = scene_->cones();
  // Optical frame -> geom frame of every geom in view, computed before the (parallel) pixel loop.
  for (int k = 0; k < I.scn.ngeom; ++k) {
    if (I.scn.geoms[k].objtype != mjOBJ_GEOM) continue;
    const int geom = I.scn.geoms[k].objid;
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int j = 0; j < 3; ++j) R(r, j) = d->geom_xmat[9 * geom + 3 * r + j];
    const Eigen::Vector3d x(d->geom_xpos + 3 * geom);
    I.A[geom] = (R.transpose() * T_wc.linear()).cast<float>();
    I.b[geom] = (R.transpose() * (T_wc.translation() - x)).cast<float>();
  }

  // Each pixel depends only on its own buffers: rows are split between threads.
  auto decode_rows = [&](int v_begin, int v_end) {
  for (int v = v_begin; v < v_end; ++v) {
    const int src_row = H - 1 - v;  // GL reads bottom-up
    const unsigned char* rgb_row = I.rgb.data() + static_cast<size_t>(src_row) * W * 3;
    const float* depth_row = I.depth.data() + static_cast<size_t>(src_row) * W;
    const uint32_t* bgra_row = I.bgra.data() + static_cast<size_t>(src_row) * W;
    const uint32_t* d24_row = I.depth24s8.data() + static_cast<size_t>(src_row) * W;
    float* z_out = out->depth_m.ptr<float>(v);
    uint16_t* label_out = out->labels.ptr<uint16_t>(v);
    cv::Vec3f* n_out = with_normals ? out->normals.ptr<cv::Vec3f>(v) : nullptr;
    int* g_out = with_geom_ids ? out->geom_ids.ptr<int>(v) : nullptr;
    for (int u = 0; u < W; ++u) {
      int id;
      if (raw) {
        id = static_cast<int>(bgra_row[u] & 0xFFFFFFu);  // little-endian BGRA word: 0xAARRGGBB
        id = ((id >> 16) & 0xFF) + 256 * ((id >> 8) & 0xFF) + 65536 * (id & 0xFF);
      } else {
        const unsigned char* px = rgb_row + 3 * u;
        id = px[0] + 256 * px[1] + 65536 * px[2];
      }
      int geom = -1;
      if (id > 0 && id <= I.scn.ngeom && I.scn.geoms[id - 1].objtype == mjOBJ_GEOM) geom = I.scn.geoms[id - 1].objid;
      if (g_out) g_out[u] = geom;
      if (geom < 0) {
        z_out[u] = nan;
        label_out[u] = kNoLabel;
        if (n_out) n_out[u] = cv::Vec3f(nan, nan, nan);
        continue;
      }
      // The depth buffer holds round(d * (2^24 - 1)) in the upper 24 bits.
      const float d_buf = raw ? static_cast<float>(static_cast<double>(d24_row[u] >> 8) * (1.0 / 16777215.0)) : depth_row[u];
      const float z = a / (1.f - d_buf * c);
      z_out[u] = z;
      if (scene_->IsRobotGeom(geom)) {
        label_out[u] = kRobotLabel;
        if (n_out) n_out[u] = cv::Vec3f(0, 0, -1);  // no surface model: treat as facing the camera
        continue;
      }
      const Eigen::Vector3f p((u - cx) * inv_fx * z, (v - cy) * inv_fy * z, z);
      const Eigen::Vector3f q = I.A[geom] * p + I.b[geom];
      const auto cone_it = m->geom_type[geom] == mjGEOM_MESH ? cones.find(geom) : cones.end();
      Eigen::Vector3f n_local;
      const int face = ClassifyFace(m->geom_type[geom], m->geom_size + 3 * geom,
                                    cone_it == cones.end() ? nullptr : &cone_it->second, q, I.b[geom], &n_local);
      label_out[u] = face_labels[geom][face];
      if (n_out) {
        const Eigen::Vector3f n_cam = I.A[geom].transpose() * n_local;
        n_out[u] = cv::Vec3f(n_cam.x(), n_cam.y(), n_cam.z());
      }
    }
  }
  };
  const int threads = std::max(1, std::min(config_.decode_threads, H));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(decode_rows, H * t / threads, H * (t + 1) / threads);
  decode_rows(0, H / threads);
  for (auto& th : pool) th.join();
  const auto t3 = Clock::now();
  timings_.render_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  timings_.readback_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  timings_.decode_ms = std::chrono::duration<double, std::milli>(t3 - t2).count();
}

void Renderer::RenderRgb(cv::Mat* bgr, const std::vector<OverlayShape>* overlays) {
  egl_->MakeCurrent();
  Impl& I = *impl_;
  const int W = I.viewport.width, H = I.viewport.height;
  mjv_updateScene(scene_->model(), scene_->data(), &I.opt, &I.pert, &I.cam, mjCAT_ALL, &I.scn);
  if (overlays) {
    for (const auto& o : *overlays) {
      if (I.scn.ngeom >= I.scn.maxgeom) break;
      mjtNum size[3] = {o.size.x(), o.size.y(), o.size.z()}, pos[3] = {o.centre.x(), o.centre.y(), o.centre.z()};
      mjtNum mat[9];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) mat[3 * r + c] = o.rotation(r, c);
      const float rgba[4] = {o.rgba[0], o.rgba[1], o.rgba[2], o.rgba[3]};
      const int type = o.kind == OverlayShape::Kind::kBox        ? mjGEOM_BOX
                       : o.kind == OverlayShape::Kind::kCylinder ? mjGEOM_CYLINDER
                                                                  : mjGEOM_SPHERE;
      mjvGeom* g = I.scn.geoms + I.scn.ngeom;
      mjv_initGeom(g, type, size, pos, mat, rgba);
      g->category = mjCAT_DECOR;
      ++I.scn.ngeom;
    }
  }
  mjr_render(I.viewport, &I.scn, &I.con);
  mjr_readPixels(I.rgb.data(), nullptr, I.viewport, &I.con);
  bgr->create(H, W, CV_8UC3);
  for (int v = 0; v < H; ++v) {
    const unsigned char* src = I.rgb.data() + static_cast<size_t>(H - 1 - v) * W * 3;
    unsigned char* dst = bgr->ptr<unsigned char>(v);
    for (int u = 0; u < W; ++u) {
      dst[3 * u + 0] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u + 0];
    }
  }
}

}  // namespace primscene::sim
