#include "platform/linux/sensors_csv.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace strapdown;
using ::testing::HasSubstr;

namespace {
const char* kHeader = "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n";
SensorsCsv parse(const std::string& text) { return parse_sensors_csv(text, TiltSensorKind::kAccelerometer); }
}  // namespace

TEST(SensorsCsv, ReadsColumnsInAnyOrderAndIgnoresExtras) {
  const SensorsCsv r = parse("temp_C,extra,acc_z_g,acc_y_g,acc_x_g,mag_z_G,mag_y_G,mag_x_G,time_s\n"
                             "21.5,zzz,-1,0.01,0.02,0.4,0.1,0.2,0.01\n");
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.samples.size(), 1u);
  EXPECT_EQ(r.samples[0].mag_G, Eigen::Vector3d(0.2, 0.1, 0.4));
  EXPECT_EQ(r.samples[0].acc_g, Eigen::Vector3d(0.02, 0.01, -1));
  EXPECT_EQ(r.samples[0].temp_C, 21.5);
  EXPECT_EQ(r.samples[0].time_ns, 10 * kNsPerMs);
}

TEST(SensorsCsv, MissingRequiredColumnIsNamed) {
  const SensorsCsv r = parse("time_s,mag_x_G,mag_y_G,acc_x_g,acc_y_g,acc_z_g,temp_C\n0,0,0,0,0,-1,20\n");
  EXPECT_THAT(r.error, HasSubstr("line 1: missing required column 'mag_z_G'"));
}

TEST(SensorsCsv, NonNumericCellNamesLineAndColumn) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,0.2,0,0.4,0,0,-1,20\n0.01,0.2,abc,0.4,0,0,-1,20\n");
  EXPECT_THAT(r.error, HasSubstr("line 3, column 'mag_y_G': not a number: 'abc'"));
}

TEST(SensorsCsv, ShortRowNamesTheLine) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,0.2,0,0.4,0,0,-1\n");
  EXPECT_THAT(r.error, HasSubstr("line 2: short row"));
}

TEST(SensorsCsv, TimeStampThatDoesNotIncreaseIsAnError) {
  const SensorsCsv r = parse(std::string(kHeader) + "0.02,0.2,0,0.4,0,0,-1,20\n0.02,0.2,0,0.4,0,0,-1,20\n");
  EXPECT_THAT(r.error, HasSubstr("line 3, column 'time_s'"));
  EXPECT_THAT(r.error, HasSubstr("does not increase"));
}

TEST(SensorsCsv, EmptyCellIsNotANumber) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,0.2,,0.4,0,0,-1,20\n");
  EXPECT_THAT(r.error, HasSubstr("line 2, column 'mag_y_G'"));
}

TEST(SensorsCsv, NanIsReadAsNanForAcquisitionToFlag) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,nan,0,0.4,0,0,-1,20\n");
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(std::isnan(r.samples[0].mag_G.x()));
}

TEST(SensorsCsv, EmptyFileIsAnError) { EXPECT_THAT(parse("").error, HasSubstr("empty file")); }

TEST(SensorsCsv, TwoAxisTiltNeedsTheAngleColumns) {
  const SensorsCsv r = parse_sensors_csv(std::string(kHeader) + "0,0.2,0,0.4,0,0,-1,20\n", TiltSensorKind::kTwoAxis);
  EXPECT_THAT(r.error, HasSubstr("missing required column 'tilt_pitch_deg'"));
}

TEST(SensorsCsv, WriterOutputReadsBackBitExact) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buffer, &size);
  SensorsCsvWriter w(f);
  SensorSample s;
  s.time_ns = 123456789;
  s.mag_G = {0.1 / 3, -0.2 / 7, 0.45};
  s.acc_g = {1e-5 / 3, -0.5, -0.86602540378};
  s.temp_C = 20.0 / 3;
  w.write(s);
  std::fclose(f);
  const SensorsCsv r = parse(std::string(buffer, size));
  std::free(buffer);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.samples[0].time_ns, s.time_ns);
  EXPECT_EQ(r.samples[0].mag_G, s.mag_G);
  EXPECT_EQ(r.samples[0].acc_g, s.acc_g);
  EXPECT_EQ(r.samples[0].temp_C, s.temp_C);
}
