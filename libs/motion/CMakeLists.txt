trackpick_library(motion
  SOURCES src/profile.cpp src/roots.cpp src/position.cpp src/otg_core.cpp src/cartesian_otg.cpp
  PUBLIC_DEPS trackpick::common)
# square roots without the errno branch (an inlined sqrtsd, the same bits; nothing here reads
# errno): the per-DoF solver takes a few dozen per plan
target_compile_options(trackpick_motion PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)
