#include "metrobot/execution/device.hpp"
#include "metrobot/execution/driver.hpp"

namespace metrobot::exec {

const char* to_string(MoveStatus s) {
  switch (s) {
    case MoveStatus::Reached:
      return "reached";
    case MoveStatus::ProtectiveStop:
      return "protective stop";
    case MoveStatus::Timeout:
      return "timeout";
    case MoveStatus::Stopped:
      return "stopped";
    case MoveStatus::Error:
      return "error";
  }
  return "unknown";
}

const char* to_string(MeasureStatus s) {
  switch (s) {
    case MeasureStatus::Ok:
      return "ok";
    case MeasureStatus::Failed:
      return "failed";
    case MeasureStatus::Timeout:
      return "timeout";
  }
  return "unknown";
}

}  // namespace metrobot::exec
