#pragma once
// Headless OpenGL context for MuJoCo's offscreen renderer: EGL on the surfaceless Mesa
// platform, else OSMesa (loaded at run time so its GL symbols never clash with libGL).
#include <memory>
#include <string>

namespace trackpick::sim {

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void make_current() = 0;
  virtual std::string backend() const = 0;
  /// Limit drawing and clears to the rectangle (0, 0, w, h) of the buffer (GL scissor test).
  void scissor(int w, int h);
  /// Block until all submitted GL work is done (glFinish), so a profile can time the raster.
  void finish();
  /// A GL entry point of this backend, nullptr if missing.
  virtual void* proc(const char* name) const = 0;
  /// TRACKPICK_GL=egl|osmesa forces one backend. @throws Error listing why each failed.
  static std::unique_ptr<GlContext> create(int max_width, int max_height);

 private:
  void load_entry_points();
  void (*enable_)(unsigned) = nullptr;
  void (*scissor_)(int, int, int, int) = nullptr;
  void (*finish_)() = nullptr;
  bool loaded_ = false;
};

}  // namespace trackpick::sim
