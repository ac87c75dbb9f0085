#pragma once
/// @file One OTG problem as a text row (`trackpick otg solve` input, the OTG fuzz harness):
/// "dof, then per DoF p0,v0,a0,pt,vt,at,vmax,amax,jmax", comma separated. Not real-time.
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "trackpick/motion/otg.hpp"

namespace trackpick::motion {

inline constexpr std::size_t kOtgRowMaxDof = 64;

/// Parses `line` into `vals` (the DoF count first, then 9 numbers per DoF) and `dof`; returns ""
/// or an error text naming the field ("empty field 3", "not a number: 'x'", ...). The numbers
/// are not range-checked here: Otg::calculate reports an invalid input by DoF and field.
inline std::string parse_otg_row(const std::string& line, std::size_t& dof,
                                 std::vector<double>& vals) {
  vals.clear();
  std::stringstream ss(line);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    const auto b = tok.find_first_not_of(" \t\r");
    const auto e = tok.find_last_not_of(" \t\r");
    if (b == std::string::npos) return "empty field " + std::to_string(vals.size() + 1);
    tok = tok.substr(b, e - b + 1);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') return "not a number: '" + tok + "'";
    vals.push_back(v);
    if (vals.size() > 1 + 9 * kOtgRowMaxDof) return "more fields than 64 DoF take";
  }
  if (vals.empty()) return "no fields";
  if (!(vals[0] >= 1 && vals[0] <= static_cast<double>(kOtgRowMaxDof)) ||
      vals[0] != std::floor(vals[0]))
    return "dof must be an integer in 1..64, got " + std::to_string(vals[0]);
  dof = static_cast<std::size_t>(vals[0]);
  if (vals.size() != 1 + 9 * dof) {
    return "expected " + std::to_string(1 + 9 * dof) + " fields for " + std::to_string(dof) +
           " DoF, got " + std::to_string(vals.size());
  }
  return "";
}

/// Copies the numbers of a parsed row into `in` (which must have `vals[0]` DoF).
template <std::size_t N>
void otg_input_from_row(const std::vector<double>& vals, OtgInput<N>& in) {
  for (std::size_t i = 0; i < in.dofs(); ++i) {
    const double* v = &vals[1 + 9 * i];
    in.current_position[i] = v[0];
    in.current_velocity[i] = v[1];
    in.current_acceleration[i] = v[2];
    in.target_position[i] = v[3];
    in.target_velocity[i] = v[4];
    in.target_acceleration[i] = v[5];
    in.max_velocity[i] = v[6];
    in.max_acceleration[i] = v[7];
    in.max_jerk[i] = v[8];
  }
}

}  // namespace trackpick::motion
