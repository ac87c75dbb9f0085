// The cell's grasp verifier (see grasp_verifier.hpp).
#include "trackpick/cell/grasp_verifier.hpp"

#include "trackpick/common/error.hpp"
#include "trackpick/robot/data_path.hpp"

namespace trackpick::cell {

std::string default_grasp_verifier_path() {
  try {
    return robot::data_path("verifier/grasp_verifier.model");
  } catch (const Error& e) {
    throw Error(std::string(e.what()) +
                "; make it with `trackpick dataset grasp --per-class 240 --out DIR --seed 7` and "
                "`trackpick train-verifier --data DIR --out data/verifier/grasp_verifier.model`");
  }
}

grasp::GraspVerifier load_grasp_verifier(const std::string& path) {
  return grasp::GraspVerifier::load(path.empty() ? default_grasp_verifier_path() : path);
}

}  // namespace trackpick::cell
