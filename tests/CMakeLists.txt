find_package(GTest REQUIRED)
include(GoogleTest)

# seeds: TRACKPICK_SEED overrides every randomized suite's default seed (see support/seed.hpp)
add_library(trackpick_test_support STATIC support/alloc_guard.cpp support/scratch.cpp
            support/seed.cpp)
target_include_directories(trackpick_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trackpick_test_support PUBLIC GTest::gtest PRIVATE trackpick_warnings)
if(TRACKPICK_SANITIZE)
  # sanitizers own malloc: the guard is then unavailable and its tests skip
  target_compile_definitions(trackpick_test_support PRIVATE TRACKPICK_GUARD_NO_MALLOC_HOOK)
endif()

# trackpick_test(name SOURCES a.cpp ... DEPS trackpick::x ...)
function(trackpick_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE trackpick_warnings trackpick_test_support GTest::gtest_main ${ARG_DEPS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set(props TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "TRACKPICK_DATA=${CMAKE_SOURCE_DIR}/data")
  if(ARG_LABELS)
    list(APPEND props LABELS "${ARG_LABELS}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} PROPERTIES ${props})
endfunction()

# TRACKPICK_TEST_LAYERS: the layers whose unit tests are built (default: every layer built); the
# sanitizer job builds more libraries than it tests (the loaders' layers, for the fuzz harnesses)
set(TRACKPICK_TEST_LAYERS "" CACHE STRING "Build the unit tests of only these layers (;-list; empty = all)")
set(test_layers ${TRACKPICK_LAYERS})
if(TRACKPICK_TEST_LAYERS)
  set(test_layers ${TRACKPICK_TEST_LAYERS})
endif()
add_subdirectory(support)
foreach(layer IN LISTS test_layers)
  if(TARGET trackpick_${layer} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
add_subdirectory(fuzz)
if(NOT TRACKPICK_ONLY_LAYERS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

# every tracked C++ file is clang-format clean (.clang-format); `scripts/format-check --fix` mends
add_test(NAME format_check COMMAND ${CMAKE_SOURCE_DIR}/scripts/format-check)
# every library includes only the layers it links; the cell layer never the simulator
add_test(NAME layering_check COMMAND python3 ${CMAKE_SOURCE_DIR}/scripts/check-layers)

# the CLI's conventions on the command tree trackpick builds (docs/cli.md)
if(TARGET trackpick_cli)
  trackpick_test(app_cli_conventions_test SOURCES app/cli_conventions_test.cpp DEPS trackpick_cli)
  trackpick_test(app_parts_cli_test SOURCES app/parts_cli_test.cpp DEPS trackpick_cli TIMEOUT 120)
  # `trackpick eval soak --parts 1` (about 15 s): the tool's counts against the run and its files
  trackpick_test(app_eval_soak_test SOURCES app/eval_soak_test.cpp DEPS trackpick_cli TIMEOUT 300)
endif()

# every Markdown link resolves inside the repository; no build history in the docs; README short
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs_check COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/check-docs ${CMAKE_SOURCE_DIR})

# cmake --install into a temporary prefix, a consumer built with find_package(trackpick), the
# installed CLI run from another folder (about a minute)
if(NOT TRACKPICK_ONLY_LAYERS AND NOT TRACKPICK_SANITIZE)
  add_test(NAME install_consumer COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DWORK_DIR=${CMAKE_BINARY_DIR}/install_test
    -P ${CMAKE_SOURCE_DIR}/tests/install/install_test.cmake)
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
endif()
