// Grasp verifier files (data/verifier/): the classifier model and its skew estimator sidecar;
// the first input byte picks the reader.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/grasp/skew_estimator.hpp"
#include "trackpick/grasp/svm_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string path = trackpick::fuzz::write_scratch(
      "verifier.model", trackpick::fuzz::as_text(data + 1, size - 1));
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    if (data[0] % 2 == 0)
      (void)trackpick::grasp::VerifierModel::load(path);
    else
      (void)trackpick::grasp::SkewEstimator::load(path);
  });
  return 0;
}
