# Loader and parser harnesses (see docs/reliability.md).
#
# One line per harness: trackpick_fuzz(<name> DEPS <libraries>) builds tests/fuzz/<name>_fuzz.cpp
#  - always as <name>_replay (replay_main.cpp) with the ctest test fuzz_replay_<name>, which runs
#    every seed in corpus/<name>/ and every saved finding in regression/<name>/;
#  - with TRACKPICK_FUZZ=ON (clang) also as the libFuzzer binary <name>_fuzz (scripts/fuzz).
# A harness whose libraries are not in this build (TRACKPICK_ONLY_LAYERS) is skipped.
add_library(trackpick_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(trackpick_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trackpick_fuzz_support PUBLIC trackpick::common PRIVATE trackpick_warnings)

# the replay main, compiled once for all harnesses
add_library(trackpick_fuzz_replay_main OBJECT replay_main.cpp)
target_link_libraries(trackpick_fuzz_replay_main PRIVATE trackpick_warnings)

set(TRACKPICK_FUZZ_HARNESSES "" CACHE INTERNAL "")
function(trackpick_fuzz name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  foreach(dep IN LISTS ARG_DEPS)
    if(NOT TARGET ${dep})
      return()
    endif()
  endforeach()
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  set(defs TRACKPICK_FUZZ_DATA="${CMAKE_SOURCE_DIR}/data")
  add_executable(${name}_replay ${src})
  target_link_libraries(${name}_replay PRIVATE trackpick_warnings trackpick_fuzz_support
                        trackpick_fuzz_replay_main ${ARG_DEPS})
  target_compile_definitions(${name}_replay PRIVATE ${defs})
  add_test(NAME fuzz_replay_${name}
    COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
            --optional ${CMAKE_CURRENT_SOURCE_DIR}/regression/${name})
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  if(TRACKPICK_FUZZ)
    add_executable(${name}_fuzz ${src})
    target_link_libraries(${name}_fuzz PRIVATE trackpick_warnings trackpick_fuzz_support ${ARG_DEPS})
    target_compile_definitions(${name}_fuzz PRIVATE ${defs})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endif()
  set(TRACKPICK_FUZZ_HARNESSES ${TRACKPICK_FUZZ_HARNESSES} ${name} CACHE INTERNAL "")
endfunction()

trackpick_fuzz(config_yaml DEPS trackpick::common)
trackpick_fuzz(robot_yaml DEPS trackpick::robot)
trackpick_fuzz(robot_urdf DEPS trackpick::robot)
trackpick_fuzz(otg_row DEPS trackpick::motion)
trackpick_fuzz(safety_yaml DEPS trackpick::control)
trackpick_fuzz(control_log DEPS trackpick::control)
trackpick_fuzz(mesh DEPS trackpick::perception)
trackpick_fuzz(model_db DEPS trackpick::perception)
trackpick_fuzz(camera_file DEPS trackpick::perception)
trackpick_fuzz(calibration DEPS trackpick::perception)
trackpick_fuzz(revision_db DEPS trackpick::tracking)
trackpick_fuzz(operation_db DEPS trackpick::grasp)
trackpick_fuzz(verifier_model DEPS trackpick::grasp)
trackpick_fuzz(stl DEPS trackpick::model)
trackpick_fuzz(parts DEPS trackpick::model)
trackpick_fuzz(cell_file DEPS trackpick::model)
trackpick_fuzz(fault_spec DEPS trackpick::model)
trackpick_fuzz(cell_tuning DEPS trackpick::cell)
trackpick_fuzz(arm_stream DEPS trackpick::drivers)
if(TARGET trackpick::drivers)
  # the harness drives libmodbus itself, as ModbusLink's poll thread does
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(FUZZ_MODBUS REQUIRED IMPORTED_TARGET libmodbus)
  trackpick_fuzz(modbus_reply DEPS trackpick::drivers PkgConfig::FUZZ_MODBUS)
endif()
trackpick_fuzz(mcap DEPS trackpick::record)
trackpick_fuzz(teach_script DEPS trackpick::cell)
trackpick_fuzz(sequence_config DEPS trackpick::cell)
trackpick_fuzz(camera_extrinsics DEPS trackpick::cell)

# the harnesses of this configuration, for scripts/fuzz
if(TRACKPICK_FUZZ)
  list(JOIN TRACKPICK_FUZZ_HARNESSES "\n" harness_lines)
  file(WRITE ${CMAKE_BINARY_DIR}/fuzz/harnesses.txt "${harness_lines}\n")
endif()
