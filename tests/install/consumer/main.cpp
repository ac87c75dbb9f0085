// Loads the installed arm description and prints its joints and tool position at home: the
// installed headers compile, the installed libraries link, the installed data loads.
#include <cstdio>
#include <exception>

#include "trackpick/robot/model.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer ROBOT.yaml\n");
    return 2;
  }
  try {
    const trackpick::robot::RobotModel model = trackpick::robot::load_robot(argv[1]);
    std::printf("%s: %d joints, max tool speed %.2f m/s\n", model.name.c_str(), model.dof(),
                model.max_tool_speed);
    return model.dof() == 7 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
