# ctest install_consumer: cmake --install the build into a temporary prefix, build a consumer
# with find_package(trackpick) against it, run the consumer, then run the installed CLI from
# another folder with no TRACKPICK_DATA (it must find its data beside itself).
# -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=...
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT ${v})
    message(FATAL_ERROR "install test: ${v} not set")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/elsewhere)
set(prefix ${WORK_DIR}/prefix)
unset(ENV{TRACKPICK_DATA})
unset(ENV{TRACKPICK_REPORT_SCRIPT})

function(step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  WORKING_DIRECTORY ${WORK_DIR}/elsewhere)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "install test: ${name} failed (${rc})\n${out}\n${err}")
  endif()
  message(STATUS "install test: ${name}: ok")
  set(step_out "${out}" PARENT_SCOPE)
endfunction()

step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f bin/trackpick lib/cmake/trackpick/trackpickConfig.cmake
          include/trackpick/robot/model.hpp share/trackpick/data/cell.yaml
          share/trackpick/report/plots.py)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install test: ${prefix}/${f} not installed")
  endif()
endforeach()

set(gen)
find_program(NINJA ninja)
if(NINJA)
  set(gen -G Ninja)
endif()
step("consumer configure" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/install/consumer
     -B ${WORK_DIR}/consumer ${gen} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
step("consumer build" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
step("consumer run" ${WORK_DIR}/consumer/consumer
     ${prefix}/share/trackpick/data/robot/iceira_arm_one.yaml)
message(STATUS "${step_out}")

step("installed trackpick run" ${prefix}/bin/trackpick run --scenario static --parts 1 --seed 1
     --no-report --out run1)
if(NOT EXISTS ${WORK_DIR}/elsewhere/run1/summary.json)
  message(FATAL_ERROR "install test: the installed run wrote no run1/summary.json")
endif()
file(READ ${WORK_DIR}/elsewhere/run1/summary.json summary)
string(JSON fed GET "${summary}" parts_fed)
if(fed LESS 1)
  message(FATAL_ERROR "install test: the installed run fed no part:\n${summary}")
endif()
message(STATUS "install test: the installed CLI ran one part (${fed} fed)")
