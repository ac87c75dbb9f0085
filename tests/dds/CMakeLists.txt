# The DDS bridge against eProsima Fast DDS (Debian libfastrtps-dev): the other vendor's peer in
# its own process, loopback only (data/dds/loopback.xml).
find_package(fastrtps REQUIRED)
add_executable(fastdds_peer peers/fastdds_peer.cpp)
set_target_properties(fastdds_peer PROPERTIES CXX_STANDARD 17)
target_link_libraries(fastdds_peer PRIVATE fastrtps)
trackpick_test(dds_bridge_test SOURCES dds_bridge_test.cpp
  DEPS trackpick::dds trackpick_peer_process nlohmann_json::nlohmann_json TIMEOUT 300)
target_compile_definitions(dds_bridge_test PRIVATE
  TRACKPICK_FASTDDS_PEER="$<TARGET_FILE:fastdds_peer>" TRACKPICK_CLI="$<TARGET_FILE:trackpick>")
add_dependencies(dds_bridge_test fastdds_peer trackpick)
