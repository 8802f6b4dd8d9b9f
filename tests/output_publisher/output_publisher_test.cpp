#include "components/output_publisher/output_publisher.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace strapdown;

namespace {
class RecordingSink final : public SolutionSinkPort {
 public:
  void publish(const AttitudeSolution& solution, const NodeStatus& status) override {
    solutions.push_back(solution);
    status_flags.push_back(status.flags);
  }
  std::vector<AttitudeSolution> solutions;
  std::vector<FlagWord> status_flags;
};

AttitudeSolution valid_at(TimeNs t_ns) {
  AttitudeSolution s;
  s.time_ns = t_ns;
  s.heading_valid = s.heading_true_valid = s.attitude_valid = true;
  return s;
}

struct Rig {
  SolutionQueue in;
  NodeStatus status;
  OutputPublisher publisher{in, status};
  RecordingSink sink;
  std::uint64_t frame = 0;
  Rig() { publisher.add_sink(sink, 1); }
  void run() { publisher.run(FrameContext{frame++, 0, 0.01}); }
};
}  // namespace

TEST(OutputPublisher, NothingIsSentBeforeTheFirstSolution) {
  Rig r;
  r.run();
  r.run();
  EXPECT_TRUE(r.sink.solutions.empty());
  EXPECT_EQ(r.publisher.counters().before_first, 2u);
  EXPECT_EQ(r.publisher.counters().published, 0u);
}

TEST(OutputPublisher, AFrameWithoutANewSolutionRepeatsItFlaggedNoSampleAndInvalid) {
  Rig r;
  r.in.push(valid_at(0));
  r.run();
  r.run();  // nothing new reached the publisher
  ASSERT_EQ(r.sink.solutions.size(), 2u);
  EXPECT_TRUE(r.sink.solutions[0].heading_valid);
  EXPECT_FALSE(r.sink.solutions[1].heading_valid);
  EXPECT_FALSE(r.sink.solutions[1].attitude_valid);
  EXPECT_FALSE(r.sink.solutions[1].heading_true_valid);
  EXPECT_TRUE(r.sink.solutions[1].flags & flag::kNoSample);
  // The status describes the frame it is sent in.
  EXPECT_EQ(r.sink.status_flags[1], r.sink.solutions[1].flags);
  EXPECT_EQ(r.publisher.counters().published, 2u);
  EXPECT_EQ(r.publisher.counters().stale, 1u);
}

TEST(OutputPublisher, ANewSolutionAfterAGapIsSentAsItCame) {
  Rig r;
  r.in.push(valid_at(0));
  r.run();
  r.run();
  r.in.push(valid_at(20'000'000));
  r.run();
  ASSERT_EQ(r.sink.solutions.size(), 3u);
  EXPECT_TRUE(r.sink.solutions[2].heading_valid);
  EXPECT_FALSE(r.sink.solutions[2].flags & flag::kNoSample);
  EXPECT_EQ(r.publisher.counters().stale, 1u);
  EXPECT_EQ(r.publisher.counters().published, 3u);
}
