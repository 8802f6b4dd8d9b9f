// service_heartbeat: READY once, keep-alives at the port's interval on the frame clock.
#include <gtest/gtest.h>

#include <vector>

#include "components/service_heartbeat/service_heartbeat.hpp"

using namespace strapdown;

namespace {
class RecordingService final : public ServicePort {
 public:
  explicit RecordingService(TimeNs interval_ns) : interval_ns_(interval_ns) {}
  void ready() override { events.push_back('R'); }
  void keep_alive() override { events.push_back('W'); }
  TimeNs keep_alive_interval_ns() const override { return interval_ns_; }
  std::vector<char> events;

 private:
  TimeNs interval_ns_;
};

FrameContext frame_at(double t_s) {
  FrameContext f;
  f.frame_time_ns = from_seconds(t_s);
  return f;
}
}  // namespace

TEST(ServiceHeartbeat, SendsReadyOnceInTheFirstFrameWithAFirstKeepAlive) {
  RecordingService service(kNsPerSecond);
  ServiceHeartbeat heartbeat(service);
  heartbeat.run(frame_at(0.0));
  heartbeat.run(frame_at(0.01));
  heartbeat.run(frame_at(0.02));
  EXPECT_EQ(service.events, (std::vector<char>{'R', 'W'}));
  EXPECT_EQ(heartbeat.counters().ready_sent, 1u);
}

TEST(ServiceHeartbeat, SendsAKeepAliveEachTimeTheIntervalHasPassedOnTheFrameClock) {
  RecordingService service(kNsPerSecond);
  ServiceHeartbeat heartbeat(service);
  for (int i = 0; i <= 300; ++i) heartbeat.run(frame_at(0.01 * i));  // 3 s at 100 Hz
  // READY + the first keep-alive at 0 s, then at 1, 2 and 3 s.
  EXPECT_EQ(heartbeat.counters().keep_alives_sent, 4u);
}

TEST(ServiceHeartbeat, SendsNothingWhileTheLoopDoesNotRun) {
  RecordingService service(kNsPerSecond);
  ServiceHeartbeat heartbeat(service);
  heartbeat.run(frame_at(0.0));
  const std::size_t before = service.events.size();
  // The loop stalls for 5 s: no frames, so no calls; the next frame sends one keep-alive, not five.
  heartbeat.run(frame_at(5.0));
  EXPECT_EQ(service.events.size(), before + 1);
}

TEST(ServiceHeartbeat, WithoutAWatchdogSendsReadyOnly) {
  RecordingService service(0);
  ServiceHeartbeat heartbeat(service);
  for (int i = 0; i < 500; ++i) heartbeat.run(frame_at(0.01 * i));
  EXPECT_EQ(service.events, (std::vector<char>{'R'}));
}

TEST(ServiceHeartbeat, ABackwardClockStepDoesNotSilenceTheKeepAlives) {
  RecordingService service(kNsPerSecond);
  ServiceHeartbeat heartbeat(service);
  heartbeat.run(frame_at(100.0));
  heartbeat.run(frame_at(10.0));  // the clock stepped back 90 s
  const std::uint32_t after_step = heartbeat.counters().keep_alives_sent;
  heartbeat.run(frame_at(11.0));
  EXPECT_EQ(heartbeat.counters().keep_alives_sent, after_step + 1);
}
