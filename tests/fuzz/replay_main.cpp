// Replays inputs through a harness's LLVMFuzzerTestOneInput without libFuzzer, so that the
// ordinary (gcc, Release) build runs every seed and every regression input under ctest.
// Usage: <harness>_replay [--optional] DIR_OR_FILE...; a directory must hold at least one input
// unless --optional precedes it (files beginning with '.' and README files are skipped).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace fs = std::filesystem;

namespace {

bool skipped(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.empty() || name[0] == '.' || name.rfind("README", 0) == 0;
}

void run_one(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "replay: cannot read %s\n", p.c_str());
    std::exit(2);
  }
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  std::fprintf(stderr, "replay: %s (%zu bytes)\n", p.c_str(), bytes.size());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t total = 0;
  bool optional = false;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg = argv[i];
    if (arg == "--optional") {
      optional = true;
      continue;
    }
    const bool may_be_empty = optional;
    optional = false;
    if (fs::is_directory(arg)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(arg)) {
        if (e.is_regular_file() && !skipped(e.path())) files.push_back(e.path());
      }
      if (files.empty() && !may_be_empty) {
        std::fprintf(stderr, "replay: %s holds no inputs\n", arg.c_str());
        return 2;
      }
      std::sort(files.begin(), files.end());
      for (const auto& f : files) run_one(f);
      total += files.size();
    } else if (fs::is_regular_file(arg)) {
      run_one(arg);
      ++total;
    } else if (!may_be_empty) {
      std::fprintf(stderr, "replay: %s does not exist\n", arg.c_str());
      return 2;
    }
  }
  std::printf("replay: %zu input(s), no finding\n", total);
  return 0;
}
