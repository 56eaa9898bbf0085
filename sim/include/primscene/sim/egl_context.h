// Headless OpenGL through EGL: NVIDIA's EGL device platform where a GPU exists, Mesa's
// surfaceless platform (llvmpipe) otherwise. No display, no window.
#pragma once

#include <memory>
#include <string>

namespace primscene::sim {

class EglContext {
 public:
  // platform: "auto" (a hardware EGL device if there is one, else Mesa surfaceless), "device",
  // "surfaceless", or "default" (eglGetDisplay(EGL_DEFAULT_DISPLAY), honouring $EGL_PLATFORM).
  // Throws SimError with one clear message when no EGL display or OpenGL context can be made.
  explicit EglContext(const std::string& platform = "auto");
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void MakeCurrent();
  const std::string& vendor() const { return vendor_; }      // GL_VENDOR
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER
  const std::string& platform() const { return platform_; }  // the EGL platform that worked

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string vendor_, renderer_, platform_;
};

}  // namespace primscene::sim
