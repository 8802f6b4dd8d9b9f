// The live line on a terminal: heading, pitch, roll and the flags by name, rewritten in place.
#pragma once

#include <cstdio>

#include "interfaces/solution_sink_port.hpp"

namespace strapdown {

class ConsoleSink final : public SolutionSinkPort {
 public:
  ConsoleSink(std::FILE* out, bool tty);
  void publish(const AttitudeSolution& solution, const NodeStatus& status) override;

 private:
  std::FILE* out_;
  bool tty_;
};

}  // namespace strapdown
