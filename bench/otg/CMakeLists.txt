add_executable(otg_bench otg_bench.cpp)
target_include_directories(otg_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(otg_bench PRIVATE trackpick_warnings trackpick::motion benchmark::benchmark)

add_executable(otg_plans otg_plans.cpp)
target_include_directories(otg_plans PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(otg_plans PRIVATE trackpick_warnings trackpick::motion)
