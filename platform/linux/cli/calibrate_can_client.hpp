// `strapdown calibrate --can IFACE --node N [--method M] [--duration S]`: the calibration
// client over CAN (components/can_calibration_service is the node's side). Sends start, polls
// status with a progress display (a bar on a terminal, lines otherwise) for S seconds or until
// the node's buffer is full, sends finish, waits for the fit, shows it, sends commit and waits
// for the store write. Exit 0 committed; 1 refused or rejected (the node's reason as text);
// 2 bad input or no answer from the node.
#pragma once

#include <functional>
#include <memory>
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

// The compass swing over CAN (`strapdown swing --can IFACE --node N`): the node averages its own
// compass heading (without its stored deviation) at each rose line and fits and stores the
// coefficients itself; this side guides the installer and prints the card (swing_command.cpp).
struct CanSwingRequest {
  std::string interface;
  int node_id = 1;
  double average_s = 5.0;         // heading averaged at rest at each point (sent with the point)
  double answer_timeout_s = 1.0;  // per request
  double work_timeout_s = 60.0;   // for the fit and the commit on the node's worker
};

struct CanSwingPoint {
  enum class Outcome { kOk, kRefused, kNoAnswer } outcome = Outcome::kNoAnswer;
  double indicated_deg = 0.0;  // as the node stored it (0.01 deg)
  double spread_deg = 0.0;
  std::string why;             // refused / no answer
};

class CanSwingClient {
 public:
  explicit CanSwingClient(const CanSwingRequest& request);
  ~CanSwingClient();  // an unfinished session is aborted (the node's calibration unchanged)
  bool open(std::string& error);
  int start();  // kExitOk, or the exit code after printing why not
  // The aircraft stands on this rose line: the node's averaged heading there. stop(): give up.
  CanSwingPoint point(double magnetic_deg, const std::function<bool()>& stop);
  bool drop_last();
  int store();  // finish (the node's fit) and commit: kExitOk, or the exit code after printing why
  void abort();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace strapdown::cli
