#include "support/scratch.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace trackpick::test {

std::filesystem::path scratch_path(std::string_view stem) {
  std::string name = "trackpick_" + std::string(stem);
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    name.append("_").append(info->test_suite_name()).append(".").append(info->name());
  }
  name.append("_").append(std::to_string(::getpid()));
  for (char& c : name) {
    if (c == '/') c = '_';  // parameterized test names carry a slash
  }
  return std::filesystem::temp_directory_path() / name;
}

std::filesystem::path scratch_dir(std::string_view stem) {
  const auto dir = scratch_path(stem);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace trackpick::test
