#include "primscene/sim/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>

#include <map>
#include <mutex>
#include <vector>

#include "primscene/sim/sim_error.h"

namespace primscene::sim {

struct EglContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {

// eglInitialize / eglTerminate act on the process-wide display, not per caller: terminating it
// while another EglContext still uses it kills that context. Count the users per display.
std::mutex g_display_mutex;
std::map<EGLDisplay, int> g_display_users;

void RetainDisplay(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  ++g_display_users[d];
}
// True when the caller was the last user (and should terminate the display).
bool ReleaseDisplay(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  auto it = g_display_users.find(d);
  if (it == g_display_users.end() || --it->second > 0) return false;
  g_display_users.erase(it);
  return true;
}
bool DisplayInUse(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  return g_display_users.count(d) > 0;
}

std::string EglErrorString(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error " + std::to_string(e);
  }
}

// Tries to initialise `display` and create a desktop-GL context on it; returns "" on success or
// the reason it failed.
std::string TryDisplay(EGLDisplay display, EGLContext* context) {
  if (display == EGL_NO_DISPLAY) return "no display";
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return "eglInitialize: " + EglErrorString(eglGetError());
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                   EGL_RED_SIZE,     8,               EGL_GREEN_SIZE,      8,
                                   EGL_BLUE_SIZE,    8,               EGL_DEPTH_SIZE,      24,
                                   EGL_NONE};
  EGLConfig config;
  EGLint n = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1) {
    if (!DisplayInUse(display)) eglTerminate(display);
    return "no EGL config with desktop OpenGL and pbuffers";
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    if (!DisplayInUse(display)) eglTerminate(display);
    return "eglBindAPI(EGL_OPENGL_API): " + EglErrorString(eglGetError());
  }
  *context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (*context == EGL_NO_CONTEXT) {
    if (!DisplayInUse(display)) eglTerminate(display);
    return "eglCreateContext: " + EglErrorString(eglGetError());
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, *context)) {
    eglDestroyContext(display, *context);
    if (!DisplayInUse(display)) eglTerminate(display);
    return "eglMakeCurrent: " + EglErrorString(eglGetError());
  }
  return "";
}

bool HasExtension(const char* list, const std::string& name) {
  if (!list) return false;
  const std::string s(list);
  size_t pos = 0;
  while ((pos = s.find(name, pos)) != std::string::npos) {
    const size_t end = pos + name.size();
    if ((pos == 0 || s[pos - 1] == ' ') && (end == s.size() || s[end] == ' ')) return true;
    pos = end;
  }
  return false;
}

}  // namespace

EglContext::EglContext(const std::string& platform) : impl_(std::make_unique<Impl>()) {
  if (platform != "auto" && platform != "device" && platform != "surfaceless" && platform != "default")
    throw SimError("render.egl_platform: '" + platform + "' is not one of {auto, device, surfaceless, default}");
  std::vector<std::string> tried;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));

  auto accept = [&](EGLDisplay display, const std::string& name) {
    EGLContext context = EGL_NO_CONTEXT;
    const std::string why = TryDisplay(display, &context);
    if (!why.empty()) {
      tried.push_back(name + ": " + why);
      return false;
    }
    impl_->display = display;
    impl_->context = context;
    RetainDisplay(display);
    platform_ = name;
    return true;
  };

  bool ok = false;
  if ((platform == "auto" || platform == "device") && get_platform_display &&
      HasExtension(client_ext, "EGL_EXT_platform_device")) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLDeviceEXT devices[16];
    EGLint num = 0;
    if (query_devices && query_devices(16, devices, &num)) {
      for (EGLint i = 0; i < num && !ok; ++i) {
        // In "auto", only hardware devices: Mesa's software device is taken below as surfaceless.
        const char* ext = query_device_string ? query_device_string(devices[i], EGL_EXTENSIONS) : nullptr;
        if (platform == "auto" && HasExtension(ext, "EGL_MESA_device_software")) continue;
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        ok = accept(d, "device" + std::to_string(i));
      }
      if (num == 0) tried.push_back("device: no EGL devices");
    } else {
      tried.push_back("device: eglQueryDevicesEXT failed");
    }
  } else if (platform == "device") {
    tried.push_back("device: EGL_EXT_platform_device not supported");
  }
  if (!ok && (platform == "auto" || platform == "surfaceless")) {
    if (get_platform_display && HasExtension(client_ext, "EGL_MESA_platform_surfaceless")) {
      ok = accept(get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
                  "surfaceless");
    } else {
      tried.push_back("surfaceless: EGL_MESA_platform_surfaceless not supported");
    }
  }
  if (!ok && (platform == "auto" || platform == "default")) {
    ok = accept(eglGetDisplay(EGL_DEFAULT_DISPLAY), "default");
  }
  if (!ok) {
    std::string msg = "no usable EGL display for headless OpenGL (render.egl_platform = " + platform + "):";
    for (const auto& t : tried) msg += "\n  " + t;
    msg += "\n  install libegl-mesa0 and libgl1-mesa-dri (scripts/setup.sh) or a GPU driver with EGL";
    throw SimError(msg);
  }
  const char* vendor = reinterpret_cast<const char*>(glGetString(GL_VENDOR));
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  vendor_ = vendor ? vendor : "?";
  renderer_ = renderer ? renderer : "?";
}

EglContext::~EglContext() {
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
    if (ReleaseDisplay(impl_->display)) eglTerminate(impl_->display);
  }
}

void EglContext::MakeCurrent() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw SimError("eglMakeCurrent failed: " + EglErrorString(eglGetError()));
}

}  // namespace primscene::sim
