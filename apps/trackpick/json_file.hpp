#pragma once
// A JSON document written beside its name and renamed into place: a failed write leaves the old
// file (the evaluations rewrite their results.json after every run).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "trackpick/common/error.hpp"

namespace trackpick::app {

inline void write_json_atomically(const nlohmann::json& j, const std::filesystem::path& path) {
  const std::filesystem::path tmp = path.parent_path() / (".tmp." + path.filename().string());
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw Error(path.string() + ": cannot write JSON");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(path.string() + ": cannot write JSON (" + ec.message() + ")");
  }
}

}  // namespace trackpick::app
