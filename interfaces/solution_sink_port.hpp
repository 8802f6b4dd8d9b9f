// Output port: where published solutions go (solution.csv, the live console line, CAN frames).
#pragma once

#include "interfaces/messages.hpp"
#include "interfaces/node_status.hpp"

namespace strapdown {

class SolutionSinkPort {
 public:
  virtual ~SolutionSinkPort() = default;
  virtual void publish(const AttitudeSolution& solution, const NodeStatus& status) = 0;
};

}  // namespace strapdown
