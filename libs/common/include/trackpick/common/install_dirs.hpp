#pragma once
/// @file Where an installed (or built) trackpick keeps its shared files: `share/trackpick/<name>`
/// above the running executable's folder. No source or install path is compiled in, so an install
/// prefix can be moved and a build tree finds its own `share/` (the build links it to the
/// repository's data/ and report scripts).
#include <string>

namespace trackpick {

/// The running executable's folder ("" when the system cannot tell).
std::string executable_dir();

/// The first folder `<ancestor>/share/trackpick/<name>` that exists, going up from the executable's
/// folder (bin/ of an install prefix, or any folder of a build tree); "" if there is none.
std::string find_share_dir(const std::string& name);

}  // namespace trackpick
