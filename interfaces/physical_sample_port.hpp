// A source of samples already in physical units (a recorded sensors.csv). Such samples skip the
// set/reset stage: the recording holds the field after offset cancellation.
#pragma once

#include "interfaces/messages.hpp"

namespace strapdown {

class PhysicalSamplePort {
 public:
  virtual ~PhysicalSamplePort() = default;
  // The sample for the current frame; false when there is none (a gap is then flagged).
  virtual bool read(SensorSample& out) = 0;
};

}  // namespace strapdown
