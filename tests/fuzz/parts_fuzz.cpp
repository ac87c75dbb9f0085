// Parts file (data/parts/parts.yaml): model::load_parts on a folder holding the input as
// parts.yaml next to the real part meshes.
#include <filesystem>
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/model/parts.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  static const std::string dir = [] {
    const fs::path d = fs::path(trackpick::fuzz::scratch_dir()) / "parts";
    fs::create_directories(d);
    for (const char* stl : {"bracket.stl", "hexbar.stl", "hub.stl"}) {
      const fs::path to = d / stl;
      if (!fs::exists(to)) fs::copy_file(fs::path(TRACKPICK_FUZZ_DATA) / "parts" / stl, to);
    }
    return d.string();
  }();
  const std::string path =
      trackpick::fuzz::write_scratch("parts/parts.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(path,
                                               [&] { (void)trackpick::model::load_parts(dir); });
  return 0;
}
