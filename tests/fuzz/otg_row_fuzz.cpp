// OTG problem rows (`trackpick otg solve` input): parse a row, then calculate the trajectory.
// A malformed row must be reported, a parsed one must give a result code (never a crash, a hang
// or a sanitizer report), and a success must have a finite, non-negative duration.
#include <cmath>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "trackpick/motion/otg.hpp"
#include "trackpick/motion/otg_row.hpp"

using namespace trackpick::motion;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;  // a row of 64 DoF fits; longer inputs only slow the search
  const std::string line(trackpick::fuzz::as_text(data, size));
  std::vector<double> vals;
  std::size_t dof = 0;
  const std::string err = parse_otg_row(line, dof, vals);
  if (!err.empty()) return 0;
  if (dof < 1 || dof > kOtgRowMaxDof || vals.size() != 1 + 9 * dof)
    trackpick::fuzz::finding("parse_otg_row accepted a row of the wrong shape");
  OtgInput<0> in(dof);
  otg_input_from_row(vals, in);
  for (int mode = 0; mode < 2; ++mode) {
    in.control_interface = mode == 0 ? Interface::Position : Interface::Velocity;
    Otg<0> otg(dof, 0.001);
    Trajectory<0> traj(dof);
    OtgError oe;
    const Result r = otg.calculate(in, traj, oe);
    if (!is_error(r) && !(std::isfinite(traj.duration()) && traj.duration() >= 0.0))
      trackpick::fuzz::finding("calculate succeeded with a bad duration");
  }
  return 0;
}
