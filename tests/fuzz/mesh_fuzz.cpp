// CAD meshes (perception, through assimp): load_mesh on an STL (binary or ASCII) or OBJ file;
// the first input byte picks the file name extension.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/perception/mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kExt[] = {"stl", "obj", "ply"};
  const std::string path = trackpick::fuzz::write_scratch(
      std::string("mesh.") + kExt[data[0] % 3], trackpick::fuzz::as_text(data + 1, size - 1));
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    (void)trackpick::perception::load_mesh(path, trackpick::perception::MeshUnits::millimetres);
  });
  return 0;
}
