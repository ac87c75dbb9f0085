# A program outside the trackpick tree, built against an installed trackpick only
cmake_minimum_required(VERSION 3.25)
project(trackpick_consumer CXX)
find_package(trackpick 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE trackpick::robot)
