#include "trackpick/robot/data_path.hpp"

#include <cstdlib>
#include <filesystem>

#include "trackpick/common/error.hpp"
#include "trackpick/common/install_dirs.hpp"

namespace trackpick::robot {

std::string data_path(const std::string& relative) {
  namespace fs = std::filesystem;
  std::string tried;
  if (const char* env = std::getenv("TRACKPICK_DATA"); env && *env) {
    const fs::path p = fs::path(env) / relative;
    if (fs::exists(p)) return p.string();
    tried = p.string() + " (TRACKPICK_DATA)";
  }
  if (const std::string share = find_share_dir("data"); !share.empty()) {
    const fs::path p = fs::path(share) / relative;
    if (fs::exists(p)) return p.string();
    tried += (tried.empty() ? "" : ", ") + p.string();
  } else {
    tried += std::string(tried.empty() ? "" : ", ") + "share/trackpick/data above " +
             (executable_dir().empty() ? std::string("the executable") : executable_dir());
  }
  throw Error("data file '" + relative + "' not found (looked in: " + tried +
              "; set TRACKPICK_DATA or pass --data-dir DIR)");
}

std::string default_robot_path() { return data_path("robot/iceira_arm_one.yaml"); }

}  // namespace trackpick::robot
