#include "trackpick/cell/backend.hpp"

#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

double CellBackend::tool_speed_limit() const {
  return capped_tool_speed(model().max_tool_speed, run_control_);
}

}  // namespace trackpick::cell
