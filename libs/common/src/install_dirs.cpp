#include "trackpick/common/install_dirs.hpp"

#include <filesystem>
#include <system_error>

namespace trackpick {

std::string executable_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return {};
  return exe.parent_path().string();
}

std::string find_share_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const std::string start = executable_dir();
  if (start.empty()) return {};
  std::error_code ec;
  for (fs::path dir = start;; dir = dir.parent_path()) {
    const fs::path candidate = dir / "share" / "trackpick" / name;
    if (fs::is_directory(candidate, ec)) return candidate.string();
    if (dir == dir.root_path() || dir.parent_path() == dir) break;
  }
  return {};
}

}  // namespace trackpick
