// The cell's grasp check (see grasp_check.hpp).
#include "trackpick/grasp/grasp_check.hpp"

#include <algorithm>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {

const char* to_string(GraspCheckResult r) {
  switch (r) {
    case GraspCheckResult::no_part:
      return "no_part";
    case GraspCheckResult::correct:
      return "correct";
    case GraspCheckResult::skewed_cw:
      return "skewed_cw";
    case GraspCheckResult::skewed_ccw:
      return "skewed_ccw";
  }
  return "?";
}

GraspVerifier GraspVerifier::load(const std::string& model_path) {
  return GraspVerifier(VerifierModel::load(model_path));
}

GraspVerifier::GraspVerifier(VerifierModel model) : model_(std::move(model)) {}

std::vector<std::string> GraspVerifier::part_types() const {
  std::vector<std::string> out;
  for (const auto& c : model_.classifiers())
    if (c.part_type != "*" && std::find(out.begin(), out.end(), c.part_type) == out.end())
      out.push_back(c.part_type);
  return out;
}

GraspCheck GraspVerifier::check(const hal::RgbFrame& frame, const std::string& part_type,
                                int stable_pose) const {
  const Stopwatch sw;
  const ImageView view{frame.rgb.data.data(), frame.rgb.width, frame.rgb.height, 3,
                       static_cast<std::size_t>(frame.rgb.width) * 3};
  if (frame.rgb.data.size() != static_cast<std::size_t>(frame.rgb.width) * frame.rgb.height * 3)
    throw Error("grasp check: webcam frame '" + frame.frame_id + "' holds " +
                std::to_string(frame.rgb.data.size()) + " bytes, not width x height x 3");
  const std::vector<std::string> own = part_types();
  const bool has_own = std::find(own.begin(), own.end(), part_type) != own.end();
  const VerifierVerdict v =
      model_.classify(view, has_own ? part_type : std::string(), has_own ? stable_pose : -1);
  GraspCheck c;
  c.result = static_cast<GraspCheckResult>(static_cast<int>(v.label));
  c.score = v.score;
  c.classifier = v.classifier;
  c.calculation_ms = sw.micros() * 1e-3;
  return c;
}

}  // namespace trackpick::grasp
