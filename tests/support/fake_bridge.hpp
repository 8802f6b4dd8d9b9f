// Test support: the note's circuit on a fake sysfs tree. An `ads1015` ADC whose voltage channels
// are files, and a strap that behaves as the MR bridge does: after a SET pulse each bridge reads
// Vref + Vos + S*H, after a RESET pulse Vref + Vos - S*H (the note's eqs. 5-6), written into the
// ADC's raw files at the driver's scale. So a sequencer driving this pair sees what it would see
// on the real circuit, and the tests can check it recovers H and Vos.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "interfaces/strap_port.hpp"
#include "libraries/node_config/node_config.hpp"
#include "tests/support/fake_iio_tree.hpp"

namespace strapdown::testing {

// An ads1015 as the 6.1 driver shows it: in_voltageN_raw (single-ended 0-3),
// in_voltageA-voltageB_raw (differential), per-channel in_*_scale in mV (2.048 V full scale on
// 12 bits: 1 mV per LSB), no offset attribute.
inline void add_ads1015(FakeIioTree& tree, int n, const std::string& address = "0-0048") {
  tree.add_device(n, "ads1015", address);
  for (const char* ch : {"voltage0", "voltage1", "voltage2", "voltage3", "voltage0-voltage1", "voltage0-voltage3",
                         "voltage1-voltage3", "voltage2-voltage3"}) {
    tree.set(n, std::string("in_") + ch + "_raw", "0");
    tree.set(n, std::string("in_") + ch + "_scale", "1.000000000");
  }
}

class FakeBridgeStrap final : public StrapPort {
 public:
  FakeBridgeStrap(const FakeIioTree& tree, int adc, const BridgeConfig& bridge, double scale_mV = 1.0)
      : tree_(tree), adc_(adc), bridge_(bridge), scale_mV_(scale_mV) {}

  Eigen::Vector3d field_G{0.2, -0.05, 0.4};        // H along body x, y, z
  Eigen::Vector3d bridge_offset_V{0.03, -0.02, 0.05};  // Vos of each bridge and amplifier
  bool fail = false;
  int set_pulses = 0, reset_pulses = 0;

  // The ADC came back as iio:deviceN: the bridges now drive that device's files.
  void drive_adc(int adc) { adc_ = adc; }

  bool pulse(StrapPulse pulse) override {
    if (fail) return false;
    const double sign = pulse == StrapPulse::kSet ? 1.0 : -1.0;
    ++(pulse == StrapPulse::kSet ? set_pulses : reset_pulses);
    const std::array<std::string, 3> channels{bridge_.x_channel, bridge_.y_channel, bridge_.z_channel};
    for (int axis = 0; axis < 3; ++axis) {
      const double volts = bridge_.offset_V[axis] + bridge_offset_V[axis] +
                           sign * bridge_.sensitivity_V_per_G[axis] * field_G[axis];
      tree_.set(adc_, "in_" + channels[axis] + "_raw", std::to_string(std::lround(volts * 1e3 / scale_mV_)));
    }
    return true;
  }

 private:
  const FakeIioTree& tree_;
  int adc_;
  BridgeConfig bridge_;
  double scale_mV_;
};

}  // namespace strapdown::testing
