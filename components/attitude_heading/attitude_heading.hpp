// attitude_heading: pitch and roll from the tilt sensor, tilt compensation (the note's eq. 2 in
// body FRD), magnetic heading with atan2 (eq. 3), heading rate, measured field strength and dip.
#pragma once

#include <array>

#include "libraries/node_config/node_config.hpp"
#include "interfaces/calibration.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/runnable.hpp"
#include "interfaces/queues.hpp"

namespace strapdown {

// Heading rate as the change of the unwrapped heading over a fixed time window: a plain
// difference of two samples 0.5 s apart is far quieter than a per-sample derivative and still
// follows a roll-in within the window.
class HeadingRateEstimator {
 public:
  static constexpr std::size_t kCapacity = 1024;
  explicit HeadingRateEstimator(double window_s) : window_ns_(from_seconds(window_s)) {}
  // Returns the rate in deg/s, or 0 until half a window of history exists.
  double update(TimeNs time_ns, double heading_deg);
  void reset() {
    count_ = 0;
    ready_ = false;
  }
  bool ready() const { return ready_; }

 private:
  struct Entry {
    TimeNs time_ns;
    double unwrapped_deg;
  };
  TimeNs window_ns_;
  std::array<Entry, kCapacity> ring_{};
  std::size_t head_ = 0;   // next write
  std::size_t count_ = 0;
  bool ready_ = false;
};

class AttitudeHeading final : public Runnable {
 public:
  AttitudeHeading(const AttitudeConfig& config, const CalibrationSource& calibration, SampleQueue& in,
                  SolutionQueue& out);
  void run(const FrameContext& frame) override;

  // One sample to one solution, without the queues (used by run, tests and tools).
  AttitudeSolution solve(const SensorSample& sample);

 private:
  const CalibrationSource& calibration_;
  SampleQueue& in_;
  SolutionQueue& out_;
  TiltSensorKind tilt_sensor_;
  double pitch_limit_deg_;
  HeadingRateEstimator rate_;
};

}  // namespace strapdown
