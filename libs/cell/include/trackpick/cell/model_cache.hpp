#pragma once
/// @file The model database the cell recognizes with, built from the CAD folder on first use
/// and cached on disk under a key of the meshes' contents and the build parameters (a changed
/// mesh or parameter builds a new DB; a corrupt cache file is rebuilt, never used).
#include <functional>
#include <string>

#include "trackpick/perception/model_db.hpp"

namespace trackpick::cell {

/// Cache folder: env TRACKPICK_CACHE, else $XDG_CACHE_HOME/trackpick, else ~/.cache/trackpick.
std::string default_cache_dir();

/// Load the DB for the meshes in `models_dir` built with `params` from `cache_dir`, or build it
/// (calling `progress`) and store it there (atomically). `*built` tells which happened.
/// @throws Error when the folder has no meshes or the DB cannot be built.
perception::ModelDb load_or_build_model_db(const std::string& models_dir,
                                           const perception::DbParams& params,
                                           const std::string& cache_dir,
                                           const perception::ProgressFn& progress = {},
                                           bool* built = nullptr);

}  // namespace trackpick::cell
