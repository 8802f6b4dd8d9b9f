// `strapdown calibrate --can IFACE --node N [--method M] [--duration S]`: the calibration
// client over CAN (components/can_calibration_service is the node's side). Sends start, polls
// status with a progress display (a bar on a terminal, lines otherwise) for S seconds or until
// the node's buffer is full, sends finish, waits for the fit, shows it, sends commit and waits
// for the store write. Exit 0 committed; 1 refused or rejected (the node's reason as text);
// 2 bad input or no answer from the node.
#pragma once

#include <string>

#include "components/calibration_store/calibration_store.hpp"

namespace strapdown::cli {

struct CanCalibrateRequest {
  std::string interface;
  int node_id = 1;
  CalibrationMethod method = CalibrationMethod::kEllipsoid;
  double duration_s = 60.0;         // collection time before finish
  double answer_timeout_s = 1.0;    // per request (the node answers within a frame)
  double work_timeout_s = 60.0;     // for the fit and the commit on the node's worker
};

int calibrate_over_can(const CanCalibrateRequest& request);

}  // namespace strapdown::cli
