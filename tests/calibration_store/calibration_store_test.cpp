// calibration_store: A/B slots, CRC, sequence numbers, torn writes, the between-frames swap.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <csignal>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>
#include <zlib.h>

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

// Issue 14 item 11: the slot's padding lies outside the CRC, so it must be zeros to count.
TEST(FileStorage, ANonZeroByteInTheSlotPaddingMakesTheSlotInvalid) {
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
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(FileStorage::kSlotBytes + FileStorage::kSlotBytes - 1));  // slot B's last byte
    f.put('\x01');
  }
  FileStorage file(path);
  CalibrationStore store(file, kSensor);
  ASSERT_TRUE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kB).status, SlotStatus::kBadPadding);
  EXPECT_STREQ(slot_status_text(SlotStatus::kBadPadding), "non-zero bytes after the CRC (the padding is written as zeros)");
  EXPECT_EQ(store.active_slot(), StorageSlot::kA) << "the intact slot";
  EXPECT_DOUBLE_EQ(store.active().hard_iron_G.x(), 0.1);
}

// Issue 14 item 11: a calibration that fails on a full disk left a 0-byte store behind. The
// "full disk" is a file-size limit of 0 (EFBIG on the first write), in a child process.
TEST(FileStorage, AFailedFirstCommitLeavesNoStoreFileBehind) {
  strapdown::testing::TempDir dir;
  const std::string path = dir.file("cal.bin");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit none{0, 0};
    setrlimit(RLIMIT_FSIZE, &none);
    FileStorage file(path);
    CalibrationStore store(file, kSensor);
    store.load();
    const CommitResult r = store.commit(record_with_hard_iron(0.1));
    _exit(r == CommitResult::kOk ? 10 : (std::filesystem::exists(path) ? 11 : 0));
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: the commit succeeded past the limit; 11: the failed store file was left";
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(FileStorage, AFailedCommitToAnExistingStoreKeepsItsValidSlot) {
  strapdown::testing::TempDir dir;
  const std::string path = dir.file("cal.bin");
  {
    FileStorage file(path);
    CalibrationStore store(file, kSensor);
    store.load();
    ASSERT_EQ(store.commit(record_with_hard_iron(0.1)), CommitResult::kOk);
  }
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit small{FileStorage::kSlotBytes, FileStorage::kSlotBytes};  // slot B cannot be written
    setrlimit(RLIMIT_FSIZE, &small);
    FileStorage file(path);
    CalibrationStore store(file, kSensor);
    store.load();
    _exit(store.commit(record_with_hard_iron(0.2)) == CommitResult::kOk ? 10 : 0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  ASSERT_TRUE(std::filesystem::exists(path)) << "an existing store is never removed";
  FileStorage file(path);
  CalibrationStore store(file, kSensor);
  ASSERT_TRUE(store.load());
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

// ---- format 2: the compass swing's deviation coefficients (issue 12) ----
namespace {

// A format-1 slot as the builds before the compass swing wrote it, laid out here from the
// documented format (not by the encoder under test): header, 312-byte payload, CRC-32.
std::vector<std::uint8_t> format1_image(const CalibrationRecord& r, std::uint32_t sequence) {
  std::vector<std::uint8_t> out;
  auto u8 = [&](std::uint8_t v) { out.push_back(v); };
  auto u16 = [&](std::uint16_t v) { for (int i = 0; i < 2; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); };
  auto u32 = [&](std::uint32_t v) { for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); };
  auto u64 = [&](std::uint64_t v) { for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); };
  auto f64 = [&](double v) { u64(std::bit_cast<std::uint64_t>(v)); };
  u32(0x4C434453u);  // 'SDCL'
  u16(1);
  u16(0);
  u32(sequence);
  u32(312);
  for (char c : r.sensor_id) u8(static_cast<std::uint8_t>(c));
  u8(static_cast<std::uint8_t>(r.method));
  u8(static_cast<std::uint8_t>(r.acc_method));
  u16(0);
  u32(0);
  u64(static_cast<std::uint64_t>(r.made_unix_s));
  u32(r.sample_count);
  u32(0);
  f64(r.rms_residual_mG);
  f64(r.coverage_pct);
  f64(r.field_G);
  const Calibration& t = r.table;
  for (int i = 0; i < 3; ++i) f64(t.hard_iron_G(i));
  for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) f64(t.soft_iron(i, j));
  for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) f64(t.mag_to_acc(i, j));
  for (int i = 0; i < 3; ++i) f64(t.acc_offset_g(i));
  for (int i = 0; i < 3; ++i) f64(t.acc_scale(i));
  f64(t.tilt_zero_pitch_deg);
  f64(t.tilt_zero_roll_deg);
  const auto crc = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), out.data(), static_cast<uInt>(out.size())));
  u32(crc);
  return out;
}

CalibrationRecord swung_record() {
  CalibrationRecord r = record_with_hard_iron(0.1);
  r.table.deviation = {0.8, -1.25, 0.5, 0.3, -0.2};
  r.swing_made_unix_s = 1800000000;
  r.swing_points = 12;
  r.swing_rms_residual_deg = 0.07;
  r.swing_max_residual_deg = 0.12;
  return r;
}

}  // namespace

TEST(CalibrationStore, AFormat1StoreWrittenBeforeTheSwingStillLoadsWithNoDeviation) {
  RamStorage ram;
  CalibrationRecord old = record_with_hard_iron(0.15);
  old.set_sensor(kSensor);
  const std::vector<std::uint8_t> v1 = format1_image(old, 5);
  ASSERT_EQ(v1.size(), image::kImageBytesV1);
  ASSERT_EQ(v1.size(), 332u);  // the size the format-1 README documented
  ASSERT_EQ(ram.write_slot(StorageSlot::kA, v1), StorageError::kNone);
  CalibrationStore store(ram, kSensor);
  ASSERT_TRUE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kA).status, SlotStatus::kValid);
  EXPECT_EQ(store.active_sequence(), 5u);
  EXPECT_EQ(store.active().hard_iron_G.x(), 0.15);
  EXPECT_EQ(store.active().soft_iron(1, 2), 0.02);
  EXPECT_EQ(store.active_record().sample_count, 300u);
  EXPECT_FALSE(store.active().deviation.any());
  EXPECT_EQ(store.active_record().swing_points, 0u);
}

TEST(CalibrationStore, ASwingCommittedOverAFormat1StoreIsWrittenAsFormat2AndKeepsTheOldSlot) {
  RamStorage ram;
  CalibrationRecord old = record_with_hard_iron(0.15);
  old.set_sensor(kSensor);
  ASSERT_EQ(ram.write_slot(StorageSlot::kA, format1_image(old, 5)), StorageError::kNone);
  CalibrationStore store(ram, kSensor);
  ASSERT_TRUE(store.load());
  CalibrationRecord upgraded = store.active_record();
  upgraded.table.deviation = {0.8, -1.25, 0.5, 0.3, -0.2};
  upgraded.swing_points = 8;
  ASSERT_EQ(store.commit(upgraded), CommitResult::kOk);
  store.run({});
  const std::span<std::uint8_t> b = ram.bytes(StorageSlot::kB);
  ASSERT_EQ(b.size(), image::kImageBytes);
  EXPECT_EQ(b[4], 2);  // format version 2
  EXPECT_EQ(ram.bytes(StorageSlot::kA).size(), image::kImageBytesV1);  // the old one untouched
  CalibrationStore again(ram, kSensor);
  ASSERT_TRUE(again.load());
  EXPECT_EQ(again.active_slot(), StorageSlot::kB);
  EXPECT_EQ(again.active_sequence(), 6u);
  EXPECT_EQ(again.active().hard_iron_G.x(), 0.15);
  EXPECT_EQ(again.active().deviation.b_deg, -1.25);
  EXPECT_EQ(again.active_record().swing_points, 8u);
}

TEST(CalibrationStore, Format2RoundTripPreservesTheDeviationAndTheSwingRecord) {
  CalibrationRecord r = swung_record();
  r.set_sensor(kSensor);
  std::array<std::uint8_t, image::kImageBytes> bytes{};
  ASSERT_EQ(image::encode(r, 3, bytes), image::kImageBytes);
  EXPECT_LE(image::kImageBytes, 512u);  // still fits the 512-byte slot of the file backend
  const image::Decoded d = image::decode(bytes, kSensor);
  ASSERT_EQ(d.status, SlotStatus::kValid);
  EXPECT_EQ(d.version, 2);
  const DeviationCoefficients& c = d.record.table.deviation;
  EXPECT_EQ(c.a_deg, 0.8);
  EXPECT_EQ(c.b_deg, -1.25);
  EXPECT_EQ(c.c_deg, 0.5);
  EXPECT_EQ(c.d_deg, 0.3);
  EXPECT_EQ(c.e_deg, -0.2);
  EXPECT_EQ(d.record.swing_made_unix_s, 1800000000);
  EXPECT_EQ(d.record.swing_points, 12u);
  EXPECT_EQ(d.record.swing_rms_residual_deg, 0.07);
  EXPECT_EQ(d.record.swing_max_residual_deg, 0.12);
}

TEST(CalibrationStore, ACorruptCrcOnASwungSlotGivesUncalibratedWithNoDeviation) {
  RamStorage ram;
  {
    CalibrationStore store(ram, kSensor);
    store.load();
    ASSERT_EQ(store.commit(swung_record()), CommitResult::kOk);
  }
  std::span<std::uint8_t> a = ram.bytes(StorageSlot::kA);
  a[image::kHeaderBytes + image::kPayloadBytesV1 + 8] ^= 0x10;  // inside the deviation's B
  CalibrationStore store(ram, kSensor);
  EXPECT_FALSE(store.load());
  EXPECT_EQ(store.slot(StorageSlot::kA).status, SlotStatus::kBadCrc);
  EXPECT_FALSE(store.active().calibrated);
  EXPECT_FALSE(store.active().deviation.any());
}

TEST(CalibrationStore, AFormat1LengthInAFormat2HeaderIsRejected) {
  CalibrationRecord r = swung_record();
  r.set_sensor(kSensor);
  std::array<std::uint8_t, image::kImageBytes> bytes{};
  image::encode(r, 3, bytes);
  bytes[12] = 312 & 0xFF;
  bytes[13] = 312 >> 8;
  EXPECT_EQ(image::decode(bytes, kSensor).status, SlotStatus::kBadLength);
}

TEST(CalibrationStore, AnImplausibleDeviationIsNeverWritten) {
  RamStorage ram;
  CalibrationStore store(ram, kSensor);
  store.load();
  CalibrationRecord r = swung_record();
  r.table.deviation.c_deg = 25.0;  // beyond 20 deg: not a residual deviation
  EXPECT_EQ(store.commit(r), CommitResult::kInvalidTable);
  r.table.deviation.c_deg = std::nan("");
  EXPECT_EQ(store.commit(r), CommitResult::kInvalidTable);
  EXPECT_FALSE(ram.bytes(StorageSlot::kA).size() > 0 || ram.bytes(StorageSlot::kB).size() > 0);
}
