// Binary STL reader of the simulator (data/parts/*.stl): model::read_stl.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/model/parts.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("part.stl", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    const auto mesh = trackpick::model::read_stl(path);
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] < 0 || static_cast<std::size_t>(t[k]) >= mesh.vertices.size())
          trackpick::fuzz::finding("read_stl returned a triangle index out of range");
  });
  return 0;
}
