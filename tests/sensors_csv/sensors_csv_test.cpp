#include "platform/linux/sensors_csv.hpp"

#include <cmath>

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

// Issue 14 item 9: what spreadsheets write is accepted, the ambiguous is refused, every error says
// where and what.
TEST(SensorsCsv, ByteOrderMarkQuotedHeaderAndCrlfAreAccepted) {
  const SensorsCsv r = parse("\xEF\xBB\xBF\"time_s\",\"mag_x_G\",\"mag_y_G\",\"mag_z_G\",\"acc_x_g\",\"acc_y_g\","
                             "\"acc_z_g\",\"temp_C\"\r\n0,0.2,0,\"0.4\",0,0,-1,20\r\n0.01,0.2,0,0.4,0,0,-1,20\r\n");
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_EQ(r.samples[0].mag_G, Eigen::Vector3d(0.2, 0, 0.4));
  EXPECT_EQ(r.samples[1].time_ns, 10 * kNsPerMs);
}

TEST(SensorsCsv, DuplicatedColumnIsRefusedNamingBothPlaces) {
  const SensorsCsv r = parse("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,mag_x_G\n0,0.2,0,0.4,0,0,-1,20,0.3\n");
  EXPECT_THAT(r.error, HasSubstr("line 1, column 9: duplicated column 'mag_x_G' (also column 2)"));
  EXPECT_TRUE(r.samples.empty());
}

TEST(SensorsCsv, RowLongerThanTheHeaderIsRefused) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,0.2,0,0.4,0,0,-1,20\n0.01,0.2,0,0.4,0,0,-1,20,7,8\n");
  EXPECT_THAT(r.error, HasSubstr("line 3: long row: 10 cells, the header (line 1) has 8"));
}

TEST(SensorsCsv, HeaderWithoutRowsIsAnErrorNotAnEmptyRecording) {
  EXPECT_THAT(parse(kHeader).error, HasSubstr("line 1: a header and no data rows"));
  EXPECT_THAT(parse(std::string(kHeader) + "\n\n").error, HasSubstr("line 1: a header and no data rows"));
}

TEST(SensorsCsv, UnderflowReadsAsZeroOfItsSignAndSubnormalsAsThemselves) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,1e-400,-1e-400,1e-310,0,0,-1,20\n");
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.samples[0].mag_G.x(), 0.0);
  EXPECT_FALSE(std::signbit(r.samples[0].mag_G.x()));
  EXPECT_EQ(r.samples[0].mag_G.y(), 0.0);
  EXPECT_TRUE(std::signbit(r.samples[0].mag_G.y()));
  EXPECT_EQ(r.samples[0].mag_G.z(), 1e-310);
}

TEST(SensorsCsv, OverflowIsAnErrorThatSaysSo) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,1e400,0,0.4,0,0,-1,20\n");
  EXPECT_THAT(r.error, HasSubstr("line 2, column 'mag_x_G': number beyond the largest double"));
}

TEST(SensorsCsv, NulBytesAreBinaryDataAtTheFirstLine) {
  EXPECT_THAT(parse(std::string(1000, '\0')).error, HasSubstr("line 1, column 1: a NUL byte"));
  EXPECT_THAT(parse(std::string(kHeader) + "0,0.2,0," + std::string(3, '\0') + "\n").error,
              HasSubstr("line 2, column 'mag_z_G': a NUL byte"));
}

TEST(SensorsCsv, ALineLongerThanTheBufferIsAnErrorAtThatLine) {
  SensorsCsvReader reader(TiltSensorKind::kAccelerometer, 64);
  const std::string text = std::string(kHeader) + "0," + std::string(100, '7') + "\n";
  reader.open_text(text);
  SensorSample s;
  EXPECT_EQ(reader.next(s), SensorsCsvReader::Status::kError);
  EXPECT_THAT(reader.error(), HasSubstr("line 2: no end of line within 64 bytes"));
}

TEST(SensorsCsv, AStreamOfGarbageIsAnErrorAtItsFirstLine) {
  std::string garbage;
  for (int i = 0; i < 100000; ++i) garbage += static_cast<char>('A' + (i * 7919) % 50);
  EXPECT_THAT(parse(garbage).error, HasSubstr("line 1"));
  EXPECT_THAT(parse("hello,world\n1,2\n").error, HasSubstr("line 1: missing required column 'time_s'"));
}

TEST(SensorsCsv, PlusMinusIsNotANumber) {
  EXPECT_THAT(parse(std::string(kHeader) + "0,+-0.2,0,0.4,0,0,-1,20\n").error,
              HasSubstr("line 2, column 'mag_x_G': not a number: '+-0.2'"));
}

TEST(SensorsCsv, ATinyBufferReadsTheSameSamplesAsALargeOne) {
  std::string text = std::string(kHeader);
  for (int i = 0; i < 500; ++i) {
    text += std::to_string(i * 0.01) + "," + std::to_string(0.2 + i * 1e-4) + ",0.01,0.4,0,0,-1,20\n";
  }
  const SensorsCsv large = parse(text);
  ASSERT_TRUE(large.error.empty()) << large.error;
  SensorsCsvReader reader(TiltSensorKind::kAccelerometer, 70);  // just longer than a row: refills everywhere
  reader.open_text(text);
  SensorSample s;
  std::size_t n = 0;
  while (reader.next(s) == SensorsCsvReader::Status::kSample) {
    ASSERT_LT(n, large.samples.size());
    EXPECT_EQ(s.time_ns, large.samples[n].time_ns);
    EXPECT_EQ(s.mag_G, large.samples[n].mag_G);
    ++n;
  }
  EXPECT_TRUE(reader.error().empty()) << reader.error();
  EXPECT_EQ(n, 500u);
}

TEST(SensorsCsv, WriterUsesTheShortestDigitsThatReadBackAndExactNanoseconds) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buffer, &size);
  SensorsCsvWriter w(f);
  SensorSample s;
  s.time_ns = 8'000'000'000'000'000'123;  // beyond what a double holds to the nanosecond
  s.mag_G = {0.25, -0.1, 0.45};
  w.write(s);
  std::fclose(f);
  const std::string text(buffer, size);
  std::free(buffer);
  EXPECT_THAT(text, HasSubstr("\n8000000000.000000123,0.25,-0.1,0.45,0,0,-1,20,0,0,0\n"));
}

TEST(SensorsCsv, TheReaderSaysWhichKnownColumnsTheHeaderHas) {
  SensorsCsvReader reader(TiltSensorKind::kAccelerometer);
  const std::string text = std::string(kHeader) + "0,0.2,0,0.4,0,0,-1,20\n";
  reader.open_text(text);
  SensorSample s;
  ASSERT_EQ(reader.next(s), SensorsCsvReader::Status::kSample);
  EXPECT_TRUE(reader.has_column("mag_x_G"));
  EXPECT_FALSE(reader.has_column("tilt_pitch_deg"));
  EXPECT_FALSE(reader.has_column("no_such_column"));
}

// Issue 10 deliverable 1: the rate gyro in the recording, gyro_x_dps, gyro_y_dps, gyro_z_dps.
namespace {
const std::string kGyroHeader = "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,gyro_x_dps,gyro_y_dps,gyro_z_dps\n";
}  // namespace

TEST(SensorsCsv, TheThreeGyroColumnsAreReadAsBodyRatesAndMarkTheSampleAsCarryingAGyro) {
  SensorsCsvReader reader(TiltSensorKind::kAccelerometer);
  const std::string text = "gyro_z_dps,time_s,mag_x_G,mag_y_G,mag_z_G,gyro_x_dps,acc_x_g,acc_y_g,acc_z_g,temp_C,gyro_y_dps\n"
                           "3.25,0,0.2,0,0.4,-1.5,0,0,-1,20,0.125\n";
  reader.open_text(text);
  SensorSample s;
  ASSERT_EQ(reader.next(s), SensorsCsvReader::Status::kSample) << reader.error();
  EXPECT_TRUE(s.gyro_present);
  EXPECT_EQ(s.gyro_dps, Eigen::Vector3d(-1.5, 0.125, 3.25));
  EXPECT_TRUE(reader.has_column("gyro_x_dps"));
  EXPECT_TRUE(reader.has_column("gyro_z_dps"));
}

TEST(SensorsCsv, AFileWithoutGyroColumnsHasNoGyro) {
  const SensorsCsv r = parse(std::string(kHeader) + "0,0.2,0,0.4,0,0,-1,20\n");
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_FALSE(r.samples[0].gyro_present);
  EXPECT_EQ(r.samples[0].gyro_dps, Eigen::Vector3d::Zero());
}

TEST(SensorsCsv, SomeButNotAllGyroColumnsIsAnErrorNamingTheMissingOnes) {
  const SensorsCsv one = parse("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,gyro_x_dps\n0,0.2,0,0.4,0,0,-1,20,1\n");
  EXPECT_THAT(one.error, HasSubstr("line 1: missing gyro columns 'gyro_y_dps', 'gyro_z_dps'"));
  EXPECT_TRUE(one.samples.empty());
  const SensorsCsv two = parse("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,gyro_z_dps,gyro_x_dps\n"
                               "0,0.2,0,0.4,0,0,-1,20,1,2\n");
  EXPECT_THAT(two.error, HasSubstr("line 1: missing gyro column 'gyro_y_dps':"));
  EXPECT_THAT(two.error, HasSubstr("none of them: no gyro"));
}

TEST(SensorsCsv, AMalformedGyroCellNamesLineAndColumn) {
  EXPECT_THAT(parse(kGyroHeader + "0,0.2,0,0.4,0,0,-1,20,0,0,0\n0.01,0.2,0,0.4,0,0,-1,20,0,1..5,0\n").error,
              HasSubstr("line 3, column 'gyro_y_dps': not a number: '1..5'"));
  EXPECT_THAT(parse(kGyroHeader + "0,0.2,0,0.4,0,0,-1,20,0,0,\n").error, HasSubstr("line 2, column 'gyro_z_dps': not a number"));
  EXPECT_THAT(parse(kGyroHeader + "0,0.2,0,0.4,0,0,-1,20,1e400,0,0\n").error,
              HasSubstr("line 2, column 'gyro_x_dps': number beyond the largest double"));
}

// Like every other channel: a non-finite rate is data for acquisition to flag (gyro_not_finite),
// so one bad sample costs the AHRS that sample, not the whole replay.
TEST(SensorsCsv, NanGyroCellIsReadAsNanForAcquisitionToFlag) {
  const SensorsCsv r = parse(kGyroHeader + "0,0.2,0,0.4,0,0,-1,20,nan,0,-inf\n");
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.samples[0].gyro_present);
  EXPECT_TRUE(std::isnan(r.samples[0].gyro_dps.x()));
  EXPECT_TRUE(std::isinf(r.samples[0].gyro_dps.z()));
}

TEST(SensorsCsv, WriterWithoutAGyroWritesTheColumnsItAlwaysWrote) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buffer, &size);
  {
    SensorsCsvWriter w(f);
    SensorSample s;
    s.gyro_dps = {1, 2, 3};  // not fitted: never written
    w.write(s);
  }
  std::fclose(f);
  const std::string text(buffer, size);
  std::free(buffer);
  EXPECT_EQ(text, "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,tilt_pitch_deg,tilt_roll_deg,flags\n"
                  "0.000000000,0,0,0,0,0,-1,20,0,0,0\n");
}

TEST(SensorsCsv, WriterWithAGyroAppendsTheThreeRatesThatReadBackBitExact) {
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buffer, &size);
  SensorSample s;
  s.time_ns = 10 * kNsPerMs;
  s.mag_G = {0.2, 0.0, 0.4};
  s.gyro_present = true;
  s.gyro_dps = {0.1 / 3, -3.0 / 7, 1e-7 / 3};
  {
    SensorsCsvWriter w(f, true);
    w.write(s);
  }
  std::fclose(f);
  const std::string text(buffer, size);
  std::free(buffer);
  EXPECT_THAT(text, ::testing::StartsWith("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,tilt_pitch_deg,"
                                          "tilt_roll_deg,flags,gyro_x_dps,gyro_y_dps,gyro_z_dps\n"));
  const SensorsCsv r = parse(text);
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.samples.size(), 1u);
  EXPECT_TRUE(r.samples[0].gyro_present);
  EXPECT_EQ(r.samples[0].gyro_dps, s.gyro_dps);
  EXPECT_EQ(r.samples[0].mag_G, s.mag_G);
}

TEST(SensorsCsv, RecordedFlagsAreReadOnlyWhenAskedFor) {
  const std::string text = "time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,flags\n0,0.2,0,0.4,0,0,-1,20,2049\n";
  SensorSample s;
  SensorsCsvReader plain(TiltSensorKind::kAccelerometer);
  plain.open_text(text);
  ASSERT_EQ(plain.next(s), SensorsCsvReader::Status::kSample);
  EXPECT_EQ(s.flags, 0u);  // replay validates the samples itself
  EXPECT_FALSE(plain.has_recorded_flags());
  SensorsCsvReader with_flags(TiltSensorKind::kAccelerometer);
  with_flags.read_recorded_flags(true);
  with_flags.open_text(text);
  ASSERT_EQ(with_flags.next(s), SensorsCsvReader::Status::kSample);
  EXPECT_EQ(s.flags, 2049u);
  EXPECT_TRUE(with_flags.has_recorded_flags());
}

TEST(SensorsCsv, ARecordedFlagWordThatIsNotAWholeNumberNamesTheLine) {
  SensorsCsvReader reader(TiltSensorKind::kAccelerometer);
  reader.read_recorded_flags(true);
  reader.open_text("time_s,mag_x_G,mag_y_G,mag_z_G,acc_x_g,acc_y_g,acc_z_g,temp_C,flags\n0,0.2,0,0.4,0,0,-1,20,1.5\n");
  SensorSample s;
  EXPECT_EQ(reader.next(s), SensorsCsvReader::Status::kError);
  EXPECT_THAT(reader.error(), HasSubstr("line 2, column 9: not a flag word"));
}
