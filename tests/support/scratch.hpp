#pragma once
/// @file Scratch files for tests: ctest runs the tests of one binary as separate processes side by
/// side (and a sanitizer build may run beside the release one), so a fixed name under /tmp races.
#include <filesystem>
#include <string_view>

namespace trackpick::test {
/// `<temp>/trackpick_<stem>_<running test's name>_<pid>`: unique to this test in this process.
std::filesystem::path scratch_path(std::string_view stem);
/// scratch_path(stem), emptied and created as a folder.
std::filesystem::path scratch_dir(std::string_view stem);
}  // namespace trackpick::test
