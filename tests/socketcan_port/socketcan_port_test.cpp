// socketcan_port: the paths that need no CAN kernel. A missing or non-CAN interface is a clear
// error (from the port and from `strapdown run`), write errors map to drop/error, error frames are
// counted by class. The vcan behaviour itself is tested by tests/can_bus under tools/vcan-vm.sh.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <linux/can.h>
#include <linux/can/error.h>

#include "platform/linux/socketcan_port.hpp"
#include "tests/support/csv_table.hpp"

using namespace strapdown;
using ::testing::HasSubstr;

TEST(SocketCanPort, AMissingInterfaceIsAClearErrorNamingIt) {
  SocketCanPort port;
  std::string error;
  EXPECT_FALSE(port.open("nosuchcan9", {}, false, error));
  EXPECT_THAT(error, HasSubstr("CAN interface 'nosuchcan9' does not exist"));
  EXPECT_FALSE(port.is_open());
}

TEST(SocketCanPort, AnInterfaceThatIsNotCanIsAClearError) {
  SocketCanPort port;
  std::string error;
  EXPECT_FALSE(port.open("lo", {}, false, error));
  EXPECT_THAT(error, HasSubstr("'lo' is not a CAN interface"));
}

TEST(SocketCanPort, ABadNameIsAClearError) {
  std::string error;
  SocketCanPort port;
  EXPECT_FALSE(port.open("a-name-far-too-long-for-linux", {}, false, error));
  EXPECT_THAT(error, HasSubstr("not a valid interface name"));
}

TEST(SocketCanPort, AClosedPortCountsSendsAsErrorsAndReceivesNothing) {
  SocketCanPort port;
  EXPECT_EQ(port.send(CanFrame{}), CanSendResult::kError);
  CanFrame f;
  EXPECT_FALSE(port.receive(f));
  EXPECT_EQ(port.counters().tx_error, 1u);
}

TEST(SocketCanPort, AFullTxQueueIsADropAndOtherWriteErrorsAreErrors) {
  EXPECT_EQ(SocketCanPort::classify_send_errno(ENOBUFS), CanSendResult::kDroppedFull);
  EXPECT_EQ(SocketCanPort::classify_send_errno(EAGAIN), CanSendResult::kDroppedFull);
  EXPECT_EQ(SocketCanPort::classify_send_errno(ENETDOWN), CanSendResult::kError);
  EXPECT_EQ(SocketCanPort::classify_send_errno(ENXIO), CanSendResult::kError);
}

TEST(SocketCanPort, ErrorFramesAreCountedByClass) {
  CanPortCounters c;
  std::uint8_t data[8] = {};
  EXPECT_TRUE(SocketCanPort::count_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, data, c));
  EXPECT_FALSE(SocketCanPort::count_error_frame(CAN_ERR_FLAG | CAN_ERR_ACK, data, c));
  data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  EXPECT_FALSE(SocketCanPort::count_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, data, c));
  data[1] = CAN_ERR_CRTL_RX_WARNING;
  EXPECT_FALSE(SocketCanPort::count_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, data, c));
  EXPECT_EQ(c.rx_error_frames, 4u);
  EXPECT_EQ(c.bus_off, 1u);
  EXPECT_EQ(c.no_ack, 1u);
  EXPECT_EQ(c.error_passive, 1u);
}

TEST(SocketCanPort, RunWithAMissingInterfaceExitsTwoWithTheReason) {
  std::string out;
  EXPECT_EQ(strapdown::testing::run_strapdown("run --duration 1 --can nosuchcan9", &out), 2);
  EXPECT_THAT(out, HasSubstr("CAN interface 'nosuchcan9' does not exist"));
  EXPECT_EQ(strapdown::testing::run_strapdown("run --duration 1 --can lo", &out), 2);
  EXPECT_THAT(out, HasSubstr("not a CAN interface"));
  EXPECT_EQ(strapdown::testing::run_strapdown("monitor --can nosuchcan9", &out), 2);
  EXPECT_THAT(out, HasSubstr("does not exist"));
}
