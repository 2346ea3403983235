#pragma once
// One OpenGL context on Mesa's surfaceless EGL platform (no display server),
// current on the calling thread from construction: what MuJoCo's offscreen
// renderer needs, shared by the robot's view (offscreen.cpp) and the lit
// arena (arena_render.cpp).

#include <EGL/egl.h>

#include <string>

namespace quadtrack::physics {

class EglContext {
 public:
  /// `what` starts every error message ("offscreen rendering", "arena rendering").
  /// Throws std::runtime_error naming the EGL step and error code that failed.
  explicit EglContext(std::string what);
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  /// Makes the context current on this thread if it is not (a renderer may be
  /// used from another thread than the one that made it).
  void makeCurrent() const;
  /// The same without throwing (for destructors): whether it is current.
  bool tryMakeCurrent() const noexcept;
  /// "EGL 1.5, <the OpenGL renderer's name>".
  std::string description() const;
  /// "<what>: <step> (EGL error 0x....)", with EGL's last error.
  std::string error(const std::string& step) const;

 private:
  void open();
  void close();

  std::string what_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLint major_ = 0, minor_ = 0;
};

}  // namespace quadtrack::physics
