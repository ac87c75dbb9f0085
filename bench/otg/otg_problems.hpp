#pragma once
// The benchmark's fixed problem sets (7 DoF): arbitrary target states, targets at rest, velocity
// interface; shared by otg_bench and otg_plans (the callgrind driver).
#include <random>
#include <vector>

#include "motion/otg_check.hpp"

namespace trackpick::motion::bench {

enum class Kind { Arbitrary, Rest, Velocity };

inline std::vector<OtgInput<7>> problems(Kind kind, std::size_t n) {
  std::mt19937_64 rng(2024);  // fixed seed: the same problem set on every run
  std::vector<OtgInput<7>> v;
  for (std::size_t k = 0; k < n; ++k) {
    OtgInput<7> in;
    for (std::size_t i = 0; i < 7; ++i) {
      detail::DofInput d = test::random_dof(rng, test::Category::Normal);
      if (kind == Kind::Rest) d.vt = d.at = 0.0;
      test::set_dof(in, i, d);
    }
    if (kind == Kind::Velocity) in.control_interface = Interface::Velocity;
    v.push_back(in);
  }
  return v;
}

}  // namespace trackpick::motion::bench
