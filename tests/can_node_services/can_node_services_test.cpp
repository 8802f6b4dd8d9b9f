// can_node_services: IDS answered for our node and broadcast only; TIS applied or rejected with a
// response; malformed and unknown requests counted and never a state change.
#include <gtest/gtest.h>

#include "components/can_node_services/can_node_services.hpp"
#include "components/can_publisher/can_publisher.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/memory_can_port.hpp"

using namespace strapdown;
using strapdown::testing::frame_of;
using strapdown::testing::MemoryCanPort;

namespace {
struct Bench {
  explicit Bench(can::Profile p = can::Profile::kCanaerospace)
      : publisher(p, 1, port, clock, 10 * kNsPerMs), services(port, publisher, NodeIdentity{3, 4}) {}
  std::vector<CanFrame> responses() const { return port.sent_with_id(129); }
  void run() { services.run(FrameContext{}); }
  SimClock clock;
  MemoryCanPort port;
  CanPublisher publisher;
  CanNodeServices services;
};
}  // namespace

TEST(CanNodeServices, AnswersAnIdsRequestForOurNodeWithTheIdentityInTheNextFrame) {
  Bench b;
  b.port.inbox.push_back(frame_of(128, {0x01, 0x00, 0x00, 0x00}));
  b.run();
  const auto r = b.responses();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].dlc, 8);
  EXPECT_EQ(r[0].data, (std::array<std::uint8_t, 8>{0x01, can::data_type::kUchar4, 0x00, 0x00, 3, 4, 0, 0}));
  EXPECT_EQ(b.services.counters().ids_answered, 1u);
}

TEST(CanNodeServices, AnswersABroadcastIdsRequestAndEchoesItsMessageCode) {
  Bench b;
  b.port.inbox.push_back(frame_of(128, {0x00, 0x00, 0x00, 0x2A}));
  b.run();
  ASSERT_EQ(b.responses().size(), 1u);
  EXPECT_EQ(b.responses()[0].data[0], 1);
  EXPECT_EQ(b.responses()[0].data[3], 0x2A);
}

TEST(CanNodeServices, IgnoresRequestsForAnotherNode) {
  Bench b;
  b.port.inbox.push_back(frame_of(128, {0x07, 0x00, 0x00, 0x00}));
  b.port.inbox.push_back(frame_of(128, {0x02, 0x0C, 0x05, 0x00, 0x01, 0x37, 0x00, 0x64}));
  b.run();
  EXPECT_TRUE(b.responses().empty());
  EXPECT_EQ(b.services.counters().other_node, 2u);
  EXPECT_EQ(b.publisher.interval_ms(311), 20u);
}

TEST(CanNodeServices, TisChangesTheIntervalAndSaysSo) {
  Bench b;
  b.port.inbox.push_back(frame_of(128, {0x01, 0x0C, 0x05, 0x09, 0x04, 0x6D, 0x00, 0xC8}));  // 1133 -> 200 ms
  b.run();
  EXPECT_EQ(b.publisher.interval_ms(1133), 200u);
  ASSERT_EQ(b.responses().size(), 1u);
  EXPECT_EQ(b.responses()[0].dlc, 4);
  EXPECT_EQ(b.responses()[0].data[2], 5);
  EXPECT_EQ(b.responses()[0].data[3], 0);
}

TEST(CanNodeServices, TisForAnUnknownIdOrABadIntervalIsRejectedAndChangesNothing) {
  Bench b;
  b.port.inbox.push_back(frame_of(128, {0x01, 0x0C, 0x05, 0x00, 0x03, 0xE7, 0x00, 0xC8}));  // ID 999
  b.port.inbox.push_back(frame_of(128, {0x01, 0x0C, 0x05, 0x00, 0x01, 0x37, 0xFF, 0xFF}));  // -1 ms
  b.port.inbox.push_back(frame_of(128, {0x01, 0x0C, 0x05, 0x00, 0xFF, 0xFF, 0x00, 0xC8}));  // ID -1
  b.run();
  EXPECT_EQ(b.services.counters().tis_rejected, 3u);
  for (const CanFrame& r : b.responses()) EXPECT_EQ(r.data[3], CanNodeServices::kTisRejected);
  for (std::size_t i = 0; i < b.publisher.message_count(); ++i) {
    const std::uint32_t id = b.publisher.message_id(i);
    EXPECT_EQ(b.publisher.interval_ms(id), can::find_message(can::Profile::kCanaerospace, id)->cycle_ms);
  }
}

TEST(CanNodeServices, MalformedRequestsAreCountedUnansweredAndChangeNothing) {
  Bench b;
  b.port.inbox.push_back(frame_of(128, {0x01, 0x00}));                                      // short
  b.port.inbox.push_back(frame_of(128, {}));                                                // empty
  b.port.inbox.push_back(frame_of(128, {0x01, 0x02, 0x00, 0x00, 0, 0, 0, 0}));              // IDS, FLOAT
  b.port.inbox.push_back(frame_of(128, {0x01, 0x0C, 0x05, 0x00, 0x01, 0x37}));              // TIS, DLC 6
  b.port.inbox.push_back(frame_of(128, {0x01, 0x02, 0x05, 0x00, 0x01, 0x37, 0x00, 0x64}));  // TIS, FLOAT
  b.port.inbox.push_back(frame_of(128, {0x01, 0x00, 0x63, 0x00}));                          // service 99
  b.run();
  EXPECT_EQ(b.services.counters().malformed, 6u);
  EXPECT_EQ(b.publisher.counters().rx_malformed_count, 6u);
  EXPECT_TRUE(b.responses().empty());
  EXPECT_EQ(b.publisher.interval_ms(311), 20u);
}

TEST(CanNodeServices, FramesOnOtherIdsAreIgnored) {
  Bench b;
  b.port.inbox.push_back(frame_of(311, {0x01, 0x00, 0x00, 0x00}));
  b.port.inbox.push_back(frame_of(128 | kCanExtendedFlag, {0x01, 0x00, 0x00, 0x00}));
  b.run();
  EXPECT_EQ(b.services.counters().ignored, 2u);
  EXPECT_TRUE(b.responses().empty());
}

TEST(CanNodeServices, HandlesABoundedNumberOfFramesPerMinorFrame) {
  Bench b;
  for (int i = 0; i < 200; ++i) b.port.inbox.push_back(frame_of(128, {0x01, 0x00, 0x00, 0x00}));
  b.run();
  EXPECT_EQ(b.services.counters().ids_answered, static_cast<std::uint32_t>(CanNodeServices::kMaxFramesPerRun));
  EXPECT_EQ(b.port.inbox.size(), 200u - CanNodeServices::kMaxFramesPerRun);
}

TEST(CanNodeServices, TheCanfixProfileOffersNoCanaerospaceServices) {
  Bench b(can::Profile::kCanfix);
  b.port.inbox.push_back(frame_of(128, {0x01, 0x00, 0x00, 0x00}));
  b.run();
  EXPECT_TRUE(b.responses().empty());
  EXPECT_EQ(b.services.counters().ignored, 1u);
}
