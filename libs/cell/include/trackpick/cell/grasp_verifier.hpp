#pragma once
/// @file The grasp verifier the cell uses after every grasp (thesis §3.3, §6.3.3): the shipped
/// model data/verifier/grasp_verifier.model, trained on the simulated cell's webcam images
/// (docs/verifier.md has the two commands that reproduce it).
#include <string>

#include "trackpick/grasp/grasp_check.hpp"

namespace trackpick::cell {

/// Path of the shipped model ($TRACKPICK_DATA/verifier/..., else the source tree's data/).
/// @throws Error naming the places looked in and the command that makes the model.
std::string default_grasp_verifier_path();
/// Loads the verifier once (`path` empty: the shipped model). @throws Error naming the file.
grasp::GraspVerifier load_grasp_verifier(const std::string& path = "");

}  // namespace trackpick::cell
