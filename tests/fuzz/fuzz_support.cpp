#include "fuzz_support.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace trackpick::fuzz {

std::string scratch_dir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path p = (tmp && *tmp) ? tmp : "/tmp";
    p /= "trackpick-fuzz-" + std::to_string(::getpid());
    std::filesystem::create_directories(p);
    return p.string();
  }();
  static const bool cleanup = [] {
    // removed at exit (a crash leaves it: the input is saved by libFuzzer anyway)
    return std::atexit([] {
             std::error_code ec;
             std::filesystem::remove_all(scratch_dir(), ec);
           }) == 0;
  }();
  (void)cleanup;
  return dir;
}

std::string write_scratch(const std::string& name, std::string_view bytes) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) finding("cannot write scratch file " + path);
  return path;
}

}  // namespace trackpick::fuzz
