// Perception model DB (binary, built by `trackpick perception build-db`): load_model_db. The
// first input byte picks the mode: even = the rest is the file as is (header, size, checksum
// checks); odd = the rest is the payload, wrapped here with a valid magic, version, size and
// checksum so that the search reaches the payload reader.
#include <cstring>
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/perception/model_db.hpp"

namespace {

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

template <class T>
void append(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string_view rest = trackpick::fuzz::as_text(data + 1, size - 1);
  std::string file;
  if (data[0] % 2 == 0) {
    file = rest;
  } else {
    file = "TPMODELS";
    append(file, trackpick::perception::ModelDb::kFormatVersion);
    append(file, static_cast<std::uint64_t>(rest.size()));
    file += rest;
    append(file, fnv1a(rest));
  }
  const std::string path = trackpick::fuzz::write_scratch("models.db", file);
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::perception::load_model_db(path); });
  return 0;
}
