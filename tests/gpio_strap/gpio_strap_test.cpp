// The GPIO strap: the STRAP text, and libgpiod itself where the host has no GPIO chip (the
// pulses on a real chip are counted in the guest: tests/iio_vm/, the test chip module in
// tests/iio_vm/strapdown_test_gpio/).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <dirent.h>
#include <string>

#include "platform/linux/gpio_strap/gpio_strap.hpp"

using namespace strapdown;
using ::testing::HasSubstr;

namespace {
bool host_has_a_gpio_chip() {
  bool found = false;
  if (DIR* dir = opendir("/dev")) {
    while (const dirent* e = readdir(dir)) found = found || std::string(e->d_name).rfind("gpiochip", 0) == 0;
    closedir(dir);
  }
  return found;
}
}  // namespace

TEST(GpioStrapText, OneLineOrASetAndAResetLineOnAChip) {
  GpioStrapSpec spec;
  spec.set_level = 0;
  spec.reset_level = 1;
  std::string error;
  ASSERT_TRUE(parse_strap_text("gpiochip1:5", spec, error)) << error;
  EXPECT_EQ(spec.chip, "gpiochip1");
  EXPECT_EQ(spec.set_line, 5);
  EXPECT_EQ(spec.reset_line, -1);
  EXPECT_EQ(spec.set_level, 0);  // the levels are the config's
  ASSERT_TRUE(parse_strap_text("/dev/gpiochip0:2/6", spec, error)) << error;
  EXPECT_EQ(spec.chip, "/dev/gpiochip0");
  EXPECT_EQ(spec.set_line, 2);
  EXPECT_EQ(spec.reset_line, 6);
}

TEST(GpioStrapText, BadTextLeavesTheSpecAndSaysTheForm) {
  for (const char* bad : {"gpiochip0", ":3", "gpiochip0:", "gpiochip0:a", "gpiochip0:-1", "gpiochip0:3/3",
                          "gpiochip0:3/", "gpiochip0:123456"}) {
    GpioStrapSpec spec;
    std::string error;
    EXPECT_FALSE(parse_strap_text(bad, spec, error)) << bad;
    EXPECT_THAT(error, HasSubstr("CHIP:LINE")) << bad;
    EXPECT_EQ(spec.chip, "gpiochip0") << bad;
    EXPECT_EQ(spec.set_line, 0) << bad;
  }
}

TEST(GpioStrapText, OneLineNeedsDifferentSetAndResetLevels) {
  GpioStrapSpec spec;
  spec.set_level = spec.reset_level = 1;
  std::string error;
  EXPECT_FALSE(parse_strap_text("gpiochip0:3", spec, error));
  EXPECT_THAT(error, HasSubstr("different SET and RESET levels"));
  EXPECT_TRUE(parse_strap_text("gpiochip0:3/4", spec, error)) << "two lines: each has its active level";
}

TEST(GpioStrap, AChipThatIsNotThereIsAnErrorNamingItAndTheChipsPresent) {
  GpioStrap strap;
  GpioStrapSpec spec;
  spec.chip = "gpiochip-strapdown-none";
  spec.set_line = 3;
  EXPECT_FALSE(strap.open(spec));
  EXPECT_THAT(strap.error(), HasSubstr("no GPIO chip 'gpiochip-strapdown-none' for the strap's line 3"));
  EXPECT_THAT(strap.error(), HasSubstr("chips present: "));
  EXPECT_FALSE(strap.pulse(StrapPulse::kSet)) << "an unopened strap is a strap fault, not a crash";
  if (!host_has_a_gpio_chip()) {
    EXPECT_THAT(strap.error(), HasSubstr("none (no /dev/gpiochipN"));
  }
}
