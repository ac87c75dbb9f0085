#include "gl_context.hpp"

#include <dlfcn.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <vector>

#include "trackpick/common/error.hpp"

namespace trackpick::sim {
namespace {

class EglContext final : public GlContext {
 public:
  static std::unique_ptr<GlContext> create(std::string& why) {
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) {
      why = "EGL: eglGetPlatformDisplayEXT unavailable";
      return nullptr;
    }
    EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor)) {
      why = "EGL: no surfaceless Mesa display";
      return nullptr;
    }
    const EGLint attribs[] = {EGL_SURFACE_TYPE,
                              EGL_PBUFFER_BIT,
                              EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT,
                              EGL_RED_SIZE,
                              8,
                              EGL_GREEN_SIZE,
                              8,
                              EGL_BLUE_SIZE,
                              8,
                              EGL_ALPHA_SIZE,
                              8,
                              EGL_DEPTH_SIZE,
                              24,
                              EGL_NONE};
    EGLConfig cfg;
    EGLint n = 0;
    if (!eglChooseConfig(dpy, attribs, &cfg, 1, &n) || n < 1) {
      eglTerminate(dpy);
      why = "EGL: no pbuffer/OpenGL config";
      return nullptr;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      eglTerminate(dpy);
      why = "EGL: cannot bind the OpenGL API";
      return nullptr;
    }
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, nullptr);
    if (ctx == EGL_NO_CONTEXT) {
      eglTerminate(dpy);
      why = "EGL: context creation failed";
      return nullptr;
    }
    auto c = std::unique_ptr<EglContext>(new EglContext(dpy, ctx));
    c->make_current();
    return c;
  }
  ~EglContext() override {
    eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy_, ctx_);
    eglTerminate(dpy_);
  }
  void make_current() override {
    if (eglGetCurrentContext() == ctx_) return;
    if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_))
      throw Error("EGL: eglMakeCurrent failed");
  }
  std::string backend() const override { return "egl"; }
  void* proc(const char* name) const override {
    return reinterpret_cast<void*>(eglGetProcAddress(name));
  }

 private:
  EglContext(EGLDisplay d, EGLContext c) : dpy_(d), ctx_(c) {}
  EGLDisplay dpy_;
  EGLContext ctx_;
};

// OSMesa through dlopen: the few entry points we need
class OsMesaContext final : public GlContext {
  using CreateFn = void* (*)(unsigned, int, int, int, void*);
  using MakeCurrentFn = unsigned char (*)(void*, void*, unsigned, int, int);
  using DestroyFn = void (*)(void*);

 public:
  static std::unique_ptr<GlContext> create(int w, int h, std::string& why) {
    void* lib = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL);
    if (!lib) lib = dlopen("libOSMesa.so", RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      why = "OSMesa: libOSMesa not found";
      return nullptr;
    }
    auto create_fn = reinterpret_cast<CreateFn>(dlsym(lib, "OSMesaCreateContextExt"));
    auto make_fn = reinterpret_cast<MakeCurrentFn>(dlsym(lib, "OSMesaMakeCurrent"));
    auto destroy_fn = reinterpret_cast<DestroyFn>(dlsym(lib, "OSMesaDestroyContext"));
    if (!create_fn || !make_fn || !destroy_fn) {
      why = "OSMesa: entry points missing";
      return nullptr;
    }
    constexpr unsigned kOsmesaRgba = 0x1908;  // GL_RGBA
    void* ctx = create_fn(kOsmesaRgba, 24, 8, 0, nullptr);
    if (!ctx) {
      why = "OSMesa: context creation failed";
      return nullptr;
    }
    auto c = std::unique_ptr<OsMesaContext>(new OsMesaContext(lib, ctx, make_fn, destroy_fn, w, h));
    c->make_current();
    return c;
  }
  ~OsMesaContext() override { destroy_(ctx_); }
  void make_current() override {
    constexpr unsigned kUnsignedByte = 0x1401;  // GL_UNSIGNED_BYTE
    if (!make_(ctx_, buffer_.data(), kUnsignedByte, w_, h_))
      throw Error("OSMesa: OSMesaMakeCurrent failed");
  }
  std::string backend() const override { return "osmesa"; }
  void* proc(const char* name) const override { return dlsym(lib_, name); }

 private:
  OsMesaContext(void* lib, void* ctx, MakeCurrentFn m, DestroyFn d, int w, int h)
      : lib_(lib),
        ctx_(ctx),
        make_(m),
        destroy_(d),
        w_(w),
        h_(h),
        buffer_(static_cast<std::size_t>(w) * h * 4) {}
  void* lib_;
  void* ctx_;
  MakeCurrentFn make_;
  DestroyFn destroy_;
  int w_, h_;
  std::vector<unsigned char> buffer_;
};

}  // namespace

void GlContext::load_entry_points() {
  enable_ = reinterpret_cast<void (*)(unsigned)>(proc("glEnable"));
  scissor_ = reinterpret_cast<void (*)(int, int, int, int)>(proc("glScissor"));
  finish_ = reinterpret_cast<void (*)()>(proc("glFinish"));
  if (!enable_ || !scissor_ || !finish_)
    throw Error("GL backend " + backend() + " lacks glEnable/glScissor/glFinish");
  loaded_ = true;
}

void GlContext::scissor(int w, int h) {
  if (!loaded_) load_entry_points();
  constexpr unsigned kScissorTest = 0x0C11;  // GL_SCISSOR_TEST
  enable_(kScissorTest);
  scissor_(0, 0, w, h);
}

void GlContext::finish() {
  if (!loaded_) load_entry_points();
  finish_();
}

std::unique_ptr<GlContext> GlContext::create(int max_width, int max_height) {
  const char* force = std::getenv("TRACKPICK_GL");
  const std::string want = force ? force : "";
  std::string why_egl = "EGL: not tried", why_osmesa = "OSMesa: not tried";
  if (want.empty() || want == "egl")
    if (auto c = EglContext::create(why_egl)) return c;
  if (want.empty() || want == "osmesa")
    if (auto c = OsMesaContext::create(max_width, max_height, why_osmesa)) return c;
  throw Error("no OpenGL context for offscreen rendering (" + why_egl + "; " + why_osmesa +
              "); install libegl1-mesa / libosmesa6 (scripts/packages.txt)");
}

}  // namespace trackpick::sim
