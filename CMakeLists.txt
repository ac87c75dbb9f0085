cmake_minimum_required(VERSION 3.25)
project(trackpick VERSION 0.1.0 LANGUAGES C CXX)

option(TRACKPICK_WERROR "Treat warnings as errors" OFF)
option(TRACKPICK_BUILD_TESTS "Build the test suite" ON)
option(TRACKPICK_BUILD_BENCH "Build the benchmarks in bench/" ON)
set(TRACKPICK_SANITIZE "" CACHE STRING "Sanitizer build: address,undefined or thread (empty = off)")
option(TRACKPICK_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang only; pair with TRACKPICK_SANITIZE=address,undefined)" OFF)
set(TRACKPICK_ONLY_LAYERS "" CACHE STRING "Build only these layers (;-list, bottom ones first) and their tests; no CLI, no benchmarks (sanitizer jobs)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# warnings for our own targets only (third-party headers are SYSTEM)
add_library(trackpick_warnings INTERFACE)
target_compile_options(trackpick_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${TRACKPICK_WERROR}>:-Werror>)
if(TRACKPICK_SANITIZE)
  add_compile_options(-fsanitize=${TRACKPICK_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${TRACKPICK_SANITIZE})
endif()
if(TRACKPICK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TRACKPICK_FUZZ=ON needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++-15")
  endif()
  # coverage instrumentation everywhere; only the harness executables link libFuzzer's main
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# the build tree's share/trackpick: the data and the report scripts, found at run time above the
# executables' folders as in an install prefix (no source path is compiled in)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/trackpick)
foreach(link_pair "data;${CMAKE_CURRENT_SOURCE_DIR}/data" "report;${CMAKE_CURRENT_SOURCE_DIR}/libs/cell/report")
  list(GET link_pair 0 link_name)
  list(GET link_pair 1 link_target)
  file(REMOVE ${CMAKE_BINARY_DIR}/share/trackpick/${link_name})
  file(CREATE_LINK ${link_target} ${CMAKE_BINARY_DIR}/share/trackpick/${link_name} SYMBOLIC)
endforeach()

# Helper: trackpick_library(name SOURCES ... DEPS ...) -> target trackpick_<name>, alias trackpick::<name>
function(trackpick_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(trackpick_${name} ${ARG_SOURCES})
  add_library(trackpick::${name} ALIAS trackpick_${name})
  target_include_directories(trackpick_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(trackpick_${name} PUBLIC cxx_std_20)
  target_link_libraries(trackpick_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE trackpick_warnings ${ARG_PRIVATE_DEPS})
  set_target_properties(trackpick_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS trackpick_${name} EXPORT trackpickTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
# the static libraries name it in their link interface (it carries no usage requirement there)
set_target_properties(trackpick_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS trackpick_warnings EXPORT trackpickTargets)

# the layers, bottom up; a layer not yet written is simply absent
set(TRACKPICK_LAYERS common robot motion hal drivers control record dds model perception grasp parts tracking sim cell simcell devcell plant line)
if(TRACKPICK_ONLY_LAYERS)
  set(TRACKPICK_LAYERS ${TRACKPICK_ONLY_LAYERS})
endif()
foreach(layer IN LISTS TRACKPICK_LAYERS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/libs/${layer}/CMakeLists.txt)
    add_subdirectory(libs/${layer})
  endif()
endforeach()

if(NOT TRACKPICK_ONLY_LAYERS)
  add_subdirectory(apps/trackpick)
endif()

# cmake --install: libraries, headers, the CLI (apps/trackpick), data, report scripts, the
# exported CMake package (find_package(trackpick), targets trackpick::<layer>)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/trackpick/data)
install(PROGRAMS libs/cell/report/plots.py libs/cell/report/tracking_plot.py
        libs/cell/report/throughput_plot.py libs/cell/report/soak_plot.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/trackpick/report)
install(FILES libs/cell/report/eval_json.py DESTINATION ${CMAKE_INSTALL_DATADIR}/trackpick/report)
install(FILES README.md LICENSE CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(TRACKPICK_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/trackpick)
install(EXPORT trackpickTargets NAMESPACE trackpick:: DESTINATION ${TRACKPICK_CMAKE_DIR})
set(TRACKPICK_INSTALLED_LAYERS "")
foreach(layer IN LISTS TRACKPICK_LAYERS)
  if(TARGET trackpick_${layer})
    list(APPEND TRACKPICK_INSTALLED_LAYERS ${layer})
  endif()
endforeach()
set(TRACKPICK_DATA_REL ${CMAKE_INSTALL_DATADIR}/trackpick/data)
configure_package_config_file(cmake/trackpickConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/trackpickConfig.cmake INSTALL_DESTINATION ${TRACKPICK_CMAKE_DIR}
  PATH_VARS TRACKPICK_DATA_REL)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/trackpickConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/trackpickConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/trackpickConfigVersion.cmake DESTINATION ${TRACKPICK_CMAKE_DIR})

if(TRACKPICK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRACKPICK_BUILD_BENCH AND NOT TRACKPICK_ONLY_LAYERS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
