#include "src/physics/egl_context.hpp"

#include <EGL/eglext.h>
#include <GL/gl.h>

#include <cstdio>
#include <stdexcept>
#include <utility>

namespace quadtrack::physics {

EglContext::EglContext(std::string what) : what_(std::move(what)) {
  try {
    open();
  } catch (...) {
    close();  // a constructor that throws runs no destructor
    throw;
  }
}

EglContext::~EglContext() { close(); }

void EglContext::open() {
  // The surfaceless platform needs no display server (EGL_MESA_platform_surfaceless).
  auto get_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_display) throw std::runtime_error(error("no eglGetPlatformDisplayEXT"));
  display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, &major_, &minor_)) {
    display_ = EGL_NO_DISPLAY;
    throw std::runtime_error(error("no surfaceless EGL display"));
  }
  const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                               EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_DEPTH_SIZE, 24,
                               EGL_NONE};
  EGLConfig config;
  EGLint count = 0;
  if (!eglChooseConfig(display_, attributes, &config, 1, &count) || count < 1)
    throw std::runtime_error(error("no OpenGL-capable EGL configuration"));
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(error("EGL cannot bind OpenGL"));
  context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, nullptr);
  if (context_ == EGL_NO_CONTEXT || !eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw std::runtime_error(error("no OpenGL context"));
}

void EglContext::close() {
  if (context_ != EGL_NO_CONTEXT) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    context_ = EGL_NO_CONTEXT;
  }
  if (display_ != EGL_NO_DISPLAY) eglTerminate(display_);
  display_ = EGL_NO_DISPLAY;
}

bool EglContext::tryMakeCurrent() const noexcept {
  return eglGetCurrentContext() == context_ ||
         eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE;
}

void EglContext::makeCurrent() const {
  if (!tryMakeCurrent()) throw std::runtime_error(error("cannot make the context current"));
}

std::string EglContext::description() const {
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return "EGL " + std::to_string(major_) + "." + std::to_string(minor_) + ", " +
         (renderer ? renderer : "unknown OpenGL renderer");
}

std::string EglContext::error(const std::string& step) const {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
  return what_ + ": " + step + " (EGL error " + code + ")";
}

}  // namespace quadtrack::physics
