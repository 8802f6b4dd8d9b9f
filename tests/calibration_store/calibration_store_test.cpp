// calibration_store: A/B slots, CRC, sequence numbers, torn writes, the between-frames swap.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "components/attitude_heading/attitude_heading.hpp"
#include "components/calibration_store/calibration_store.hpp"
#include "topology/node_topology/node_topology.hpp"
#include "platform/linux/file_storage.hpp"
#include "platform/linux/sensors_csv.hpp"
#include "platform/sim/sim_clock.hpp"
#include "tests/support/csv_table.hpp"
#include "tests/support/ram_storage.hpp"

using namespace strapdown;
using strapdown::testing::RamStorage;
namespace image = strapdown::calibration_image;

namespace {

constexpr const char* kSensor = "unit-42";

CalibrationRecord record_with_hard_iron(double x_G) {
  CalibrationRecord r;
  r.table.hard_iron_G = Eigen::Vector3d(x_G, -0.1, 0.05);
  r.table.soft_iron << 1.02, 0.01, 0.0, 0.01, 0.98, 0.02, 0.0, 0.02, 1.0;
  r.table.acc_offset_g = Eigen::Vector3d(0.01, -0.02, 0.003);
  r.method = CalibrationMethod::kEllipsoid;
  r.sample_count = 300;
  r.rms_residual_mG = 0.4;
  r.coverage_pct = 80;
  r.field_G = 0.5;
  r.made_unix_s = 1700000000;
  return r;
}

// A store with calibration 1 in slot A (sequence 1) and calibration 2 in slot B (sequence 2).
void two_commits(RamStorage& ram) {
  CalibrationStore store(ram, kSensor);
  store.load();
  ASSERT_EQ(store.commit(record_with_hard_iron(0.1)), CommitResult::kOk);
  store.run({});
  ASSERT_EQ(store.commit(record_with_hard_iron(0.2)), CommitResult::kOk);
  store.run({});
}

struct Reloaded {
  bool valid;
  double hard_iron_x_G;
  std::uint32_t sequence;
  StorageSlot slot;
};
Reloaded reload(RamStorage& ram, const char* sensor = kSensor) {
  CalibrationStore store(ram, sensor);
  const bool valid = store.load();
  return {valid, store.active().hard_iron_G.x(), store.active_sequence(), store.active_slot()};
}

}  // namespace

TEST(CalibrationStore, NoValidSlotGivesTheIdentityTableMarkedUncalibrated) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  EXPECT_FALSE(store.load());
  EXPECT_FALSE(store.active().calibrated);
  EXPECT_TRUE(store.active().hard_iron_G.isZero());
  EXPECT_TRUE(store.active().soft_iron.isIdentity());
  EXPECT_EQ(store.slot(StorageSlot::kA).status, SlotStatus::kMissing);
}

TEST(CalibrationStore, ImageRoundTripPreservesEveryField) {
  CalibrationRecord r = record_with_hard_iron(0.123456789);
  r.set_sensor(kSensor);
  r.acc_method = CalibrationMethod::kLevel;
  r.table.tilt_zero_pitch_deg = 0.25;
  r.table.tilt_zero_roll_deg = -0.5;
  r.table.acc_scale = Eigen::Vector3d(1.01, 0.99, 1.0);
  std::array<std::uint8_t, image::kImageBytes> bytes{};
  ASSERT_EQ(image::encode(r, 7, bytes), image::kImageBytes);
  const image::Decoded d = image::decode(bytes, kSensor);
  ASSERT_EQ(d.status, SlotStatus::kValid);
  EXPECT_EQ(d.sequence, 7u);
  EXPECT_EQ(d.record.table.hard_iron_G, r.table.hard_iron_G);
  EXPECT_EQ(d.record.table.soft_iron, r.table.soft_iron);
  EXPECT_EQ(d.record.table.acc_offset_g, r.table.acc_offset_g);
  EXPECT_EQ(d.record.table.acc_scale, r.table.acc_scale);
  EXPECT_EQ(d.record.table.tilt_zero_pitch_deg, 0.25);
  EXPECT_EQ(d.record.table.tilt_zero_roll_deg, -0.5);
  EXPECT_EQ(d.record.method, CalibrationMethod::kEllipsoid);
  EXPECT_EQ(d.record.acc_method, CalibrationMethod::kLevel);
  EXPECT_EQ(d.record.sample_count, 300u);
  EXPECT_EQ(d.record.made_unix_s, 1700000000);
  EXPECT_EQ(d.record.sensor(), kSensor);
  EXPECT_TRUE(d.record.table.calibrated);
}

TEST(CalibrationStore, ACommitTakesEffectOnlyAtTheNextSwapBetweenFrames) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  ASSERT_EQ(store.commit(record_with_hard_iron(0.1)), CommitResult::kOk);
  EXPECT_TRUE(store.swap_pending());
  EXPECT_FALSE(store.active().calibrated);  // the frame in progress keeps its table
  store.run({});
  EXPECT_TRUE(store.active().calibrated);
  EXPECT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.1);
  EXPECT_EQ(store.counters().swap_count, 1u);
}

TEST(CalibrationStore, ASecondCommitWaitsUntilTheFirstIsSwappedIn) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  ASSERT_EQ(store.commit(record_with_hard_iron(0.1)), CommitResult::kOk);
  EXPECT_EQ(store.commit(record_with_hard_iron(0.2)), CommitResult::kSwapPending);
}

TEST(CalibrationStore, TwoCommitsInARowAlternateSlotsWithRisingSequence) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  std::vector<char> slots;
  for (int i = 1; i <= 3; ++i) {
    ASSERT_EQ(store.commit(record_with_hard_iron(0.1 * i)), CommitResult::kOk);
    store.run({});
    slots.push_back(slot_letter(store.active_slot()));
    EXPECT_EQ(store.active_sequence(), static_cast<std::uint32_t>(i));
  }
  EXPECT_THAT(slots, ::testing::ElementsAre('A', 'B', 'A'));
  const Reloaded r = reload(ram);
  EXPECT_EQ(r.sequence, 3u);
  EXPECT_DOUBLE_EQ(r.hard_iron_x_G, 0.3);
}

TEST(CalibrationStore, AtStartUpTheValidSlotWithTheHighestSequenceWins) {
  RamStorage ram;
  two_commits(ram);
  const Reloaded r = reload(ram);
  EXPECT_TRUE(r.valid);
  EXPECT_EQ(r.slot, StorageSlot::kB);
  EXPECT_EQ(r.sequence, 2u);
  EXPECT_DOUBLE_EQ(r.hard_iron_x_G, 0.2);
}

TEST(CalibrationStore, EverySingleBitFlipAnywhereInASlotIsDetected) {
  RamStorage ram;
  two_commits(ram);
  std::span<std::uint8_t> b = ram.bytes(StorageSlot::kB);
  ASSERT_EQ(b.size(), image::kImageBytes);
  int undetected = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      b[i] ^= static_cast<std::uint8_t>(1u << bit);
      CalibrationStore store(ram, kSensor);
      store.load();
      if (store.slot(StorageSlot::kB).status == SlotStatus::kValid || store.active_sequence() != 1u ||
          store.active().hard_iron_G.x() != 0.1) {
        ++undetected;
      }
      b[i] ^= static_cast<std::uint8_t>(1u << bit);
    }
  }
  EXPECT_EQ(undetected, 0);
  EXPECT_EQ(reload(ram).sequence, 2u);  // restored: the test really flipped and unflipped
}

TEST(CalibrationStore, ATruncatedSlotOfAnyLengthIsRejectedAndThePreviousStaysActive) {
  RamStorage ram;
  two_commits(ram);
  for (std::size_t n = 1; n < image::kImageBytes; ++n) {
    ram.set_size(StorageSlot::kB, n);
    CalibrationStore store(ram, kSensor);
    store.load();
    ASSERT_NE(store.slot(StorageSlot::kB).status, SlotStatus::kValid) << n;
    ASSERT_EQ(store.active_sequence(), 1u) << n;
  }
}

TEST(CalibrationStore, ASlotOfZerosIsEmptyAndBothZeroGiveUncalibrated) {
  RamStorage ram;
  two_commits(ram);
  for (StorageSlot s : {StorageSlot::kA, StorageSlot::kB}) std::fill(ram.bytes(s).begin(), ram.bytes(s).end(), 0);
  CalibrationStore store(ram, kSensor);
  EXPECT_FALSE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kA).status, SlotStatus::kEmpty);
  EXPECT_EQ(store.slot(StorageSlot::kB).status, SlotStatus::kEmpty);
  EXPECT_FALSE(store.active().calibrated);
}

TEST(CalibrationStore, AWriteInterruptedAtEveryByteOffsetLeavesThePreviousCalibrationActive) {
  for (bool truncate : {false, true}) {
    for (std::size_t k = 0; k < image::kImageBytes; ++k) {
      RamStorage ram;
      two_commits(ram);
      CalibrationStore store(ram, kSensor);
      ASSERT_TRUE(store.load());
      ram.faults.fail_write_at_byte = k;
      ram.faults.truncate_on_failed_write = truncate;
      ASSERT_EQ(store.commit(record_with_hard_iron(0.3)), CommitResult::kWriteFail) << k;
      store.run({});
      ASSERT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.2) << k;  // in memory
      ram.power_loss();
      ram.faults = {};
      const Reloaded r = reload(ram);  // and after a restart
      ASSERT_TRUE(r.valid) << k;
      ASSERT_EQ(r.sequence, 2u) << k;
      ASSERT_DOUBLE_EQ(r.hard_iron_x_G, 0.2) << k;
    }
  }
}

TEST(CalibrationStore, ATornWriteIsRetriedIntoTheSameSlotNotOverTheActiveOne) {
  RamStorage ram;
  two_commits(ram);  // active: B
  CalibrationStore store(ram, kSensor);
  store.load();
  ram.faults.fail_write_at_byte = 40;
  ASSERT_EQ(store.commit(record_with_hard_iron(0.3)), CommitResult::kWriteFail);
  ram.faults = {};
  ASSERT_EQ(store.commit(record_with_hard_iron(0.3)), CommitResult::kOk);
  store.run({});
  EXPECT_EQ(store.active_slot(), StorageSlot::kA);
  EXPECT_EQ(store.active_sequence(), 3u);
}

TEST(CalibrationStore, AFailedSyncKeepsThePreviousCalibrationActive) {
  RamStorage ram;
  two_commits(ram);
  CalibrationStore store(ram, kSensor);
  store.load();
  ram.faults.fail_sync = true;
  EXPECT_EQ(store.commit(record_with_hard_iron(0.3)), CommitResult::kSyncFail);
  store.run({});
  EXPECT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.2);
  ram.power_loss();
  ram.faults = {};
  EXPECT_EQ(reload(ram).sequence, 2u);
}

TEST(CalibrationStore, AFullDiskKeepsThePreviousCalibrationActive) {
  RamStorage ram;
  two_commits(ram);
  CalibrationStore store(ram, kSensor);
  store.load();
  ram.faults.disk_full_at_byte = 0;
  EXPECT_EQ(store.commit(record_with_hard_iron(0.3)), CommitResult::kWriteFail);
  store.run({});
  EXPECT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.2);
}

TEST(CalibrationStore, ASlotMadeForAnotherSensorIsRejectedWithAReason) {
  RamStorage ram;
  two_commits(ram);
  CalibrationStore store(ram, "unit-43");
  EXPECT_FALSE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kB).status, SlotStatus::kWrongSensor);
  EXPECT_EQ(store.slot(StorageSlot::kB).record.sensor(), kSensor);
  EXPECT_STREQ(slot_status_text(SlotStatus::kWrongSensor), "made for another sensor");
  EXPECT_FALSE(store.active().calibrated);
}

TEST(CalibrationStore, AnImplausibleTableIsNeverWritten) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  CalibrationRecord r = record_with_hard_iron(0.1);
  r.table.soft_iron(1, 1) = std::nan("");
  EXPECT_EQ(store.commit(r), CommitResult::kInvalidTable);
  EXPECT_EQ(ram.write_count(), 0);
}

TEST(CalibrationStore, TheHeadingComputerFlagsUncalibratedUntilTheSwap) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  SampleQueue in;
  SolutionQueue out;
  AttitudeHeading attitude(AttitudeConfig{}, store, in, out);
  SensorSample s;
  s.mag_G = Eigen::Vector3d(0.25, 0.0, 0.43);
  EXPECT_NE(attitude.solve(s).flags & flag::kUncalibrated, 0u);
  ASSERT_EQ(store.commit(record_with_hard_iron(0.0)), CommitResult::kOk);
  EXPECT_NE(attitude.solve(s).flags & flag::kUncalibrated, 0u);
  store.run({});
  EXPECT_EQ(attitude.solve(s).flags & flag::kUncalibrated, 0u);
}

TEST(CalibrationStore, InTheNodeTheSwapRunsBeforeTheHeadingInTheSameFrame) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  std::vector<SensorSample> samples(3);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].time_ns = static_cast<TimeNs>(i) * 10'000'000;
    samples[i].mag_G = Eigen::Vector3d(0.25, 0.0, 0.43);
  }
  RecordedSamplePort recording(samples);
  SimClock schedule, timer;
  TopologyPorts ports;
  ports.recording = &recording;
  ports.schedule = &schedule;
  ports.timer = &timer;
  ports.calibration_store = &store;
  NodeConfig config;
  config.frame.output_divisor = 1;
  NodeTopology node(config, ports);
  node.executive().run_frame(samples[0].time_ns);
  EXPECT_NE(node.latest().flags & flag::kUncalibrated, 0u);
  ASSERT_EQ(store.commit(record_with_hard_iron(0.0)), CommitResult::kOk);
  schedule.set_ns(samples[1].time_ns);
  node.executive().run_frame(samples[1].time_ns);
  EXPECT_EQ(node.latest().flags & flag::kUncalibrated, 0u);
}

TEST(FileStorage, CommitsSurviveInTheFileAndAlternateSlots) {
  strapdown::testing::TempDir dir;
  const std::string path = dir.file("cal.bin");
  {
    FileStorage file(path);
    CalibrationStore store(file, kSensor);
    EXPECT_FALSE(store.load());
    ASSERT_EQ(store.commit(record_with_hard_iron(0.1)), CommitResult::kOk);
    store.run({});
    ASSERT_EQ(store.commit(record_with_hard_iron(0.2)), CommitResult::kOk);
    store.run({});
  }
  EXPECT_EQ(std::filesystem::file_size(path), 2 * FileStorage::kSlotBytes);
  FileStorage file(path);
  CalibrationStore store(file, kSensor);
  ASSERT_TRUE(store.load());
  EXPECT_EQ(store.active_slot(), StorageSlot::kB);
  EXPECT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.2);
  EXPECT_EQ(store.slot(StorageSlot::kA).status, SlotStatus::kValid);
}

TEST(FileStorage, ATruncatedFileFallsBackToTheIntactSlot) {
  strapdown::testing::TempDir dir;
  const std::string path = dir.file("cal.bin");
  {
    FileStorage file(path);
    CalibrationStore store(file, kSensor);
    store.load();
    ASSERT_EQ(store.commit(record_with_hard_iron(0.1)), CommitResult::kOk);
    store.run({});
    ASSERT_EQ(store.commit(record_with_hard_iron(0.2)), CommitResult::kOk);
  }
  std::filesystem::resize_file(path, FileStorage::kSlotBytes + 100);  // slot B cut inside its image
  FileStorage file(path);
  CalibrationStore store(file, kSensor);
  ASSERT_TRUE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kB).status, SlotStatus::kTruncated);
  EXPECT_EQ(store.active_slot(), StorageSlot::kA);
  EXPECT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.1);
}

TEST(FileStorage, AFileOfZerosOrNoFileGivesUncalibrated) {
  strapdown::testing::TempDir dir;
  const std::string zeros = dir.file("zeros.bin");
  std::ofstream(zeros, std::ios::binary) << std::string(1024, '\0');
  FileStorage file(zeros);
  CalibrationStore store(file, kSensor);
  EXPECT_FALSE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kA).status, SlotStatus::kEmpty);
  FileStorage none(dir.file("absent.bin"));
  CalibrationStore store2(none, kSensor);
  EXPECT_FALSE(store2.load());
  EXPECT_EQ(store2.slot(StorageSlot::kB).status, SlotStatus::kMissing);
  EXPECT_FALSE(store2.active().calibrated);
}
