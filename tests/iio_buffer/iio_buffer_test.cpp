// The triggered buffer on a fake sysfs tree (tests/support/fake_iio_tree.hpp, a FIFO for
// /dev/iio:deviceN): the scan type strings, the kernel's packing, the set-up it writes, draining.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>

#include "platform/linux/iio_buffer/iio_buffer.hpp"
#include "tests/support/csv_table.hpp"
#include "tests/support/fake_iio_tree.hpp"

using namespace strapdown;
using strapdown::testing::FakeIioTree;
using strapdown::testing::TempDir;
using ::testing::HasSubstr;

namespace {

IioScanType type_of(const char* text) {
  IioScanType t;
  EXPECT_TRUE(parse_iio_scan_type(text, t)) << text;
  return t;
}

IioScanElement element(const char* name, int index, const char* type) {
  IioScanElement e;
  e.name = name;
  e.index = index;
  e.type = type_of(type);
  return e;
}

}  // namespace

TEST(IioBuffer, ScanTypeGivesByteOrderSignBitsStorageAndShift) {
  const IioScanType a = type_of("le:s12/16>>4\n");
  EXPECT_FALSE(a.big_endian);
  EXPECT_TRUE(a.is_signed);
  EXPECT_EQ(a.bits, 12u);
  EXPECT_EQ(a.storage_bits, 16u);
  EXPECT_EQ(a.shift, 4u);
  const IioScanType b = type_of("be:u24/32>>0");
  EXPECT_TRUE(b.big_endian);
  EXPECT_FALSE(b.is_signed);
  EXPECT_EQ(b.bits, 24u);
  EXPECT_EQ(b.storage_bytes(), 4u);
  EXPECT_EQ(type_of("le:s64/64>>0").storage_bytes(), 8u);
}

TEST(IioBuffer, GarbageScanTypesAreRefused) {
  IioScanType t;
  for (const char* bad : {"", "xe:s16/16>>0", "le:q16/16>>0", "le:s17/16>>0", "le:s16/24>>0", "le:s16/16",
                          "le:s16/16>>16", "le:s12/16>>8", "le:s16/16>>0 junk", "le:s/16>>0", "le:s16/16X2>>0",
                          "LE:s16/16>>0"}) {
    EXPECT_FALSE(parse_iio_scan_type(bad, t)) << "'" << bad << "'";
  }
}

TEST(IioBuffer, LayoutAlignsEachElementToItsSizeInIndexOrderAndPadsToTheLargest) {
  // Three s16 and the timestamp (hmc5883l): 0, 2, 4, the timestamp at 8; 16 bytes.
  std::vector<IioScanElement> hmc = {element("in_timestamp", 3, "le:s64/64>>0"), element("in_magn_x", 0, "be:s16/16>>0"),
                                     element("in_magn_y", 1, "be:s16/16>>0"), element("in_magn_z", 2, "be:s16/16>>0")};
  EXPECT_EQ(iio_scan_layout(hmc), 16u);
  EXPECT_EQ(hmc[1].offset_bytes, 0u);
  EXPECT_EQ(hmc[2].offset_bytes, 2u);
  EXPECT_EQ(hmc[3].offset_bytes, 4u);
  EXPECT_EQ(hmc[0].offset_bytes, 8u);
  // Without the timestamp: 6 bytes, no padding.
  std::vector<IioScanElement> plain = {element("in_magn_x", 0, "le:s16/16>>0"), element("in_magn_y", 1, "le:s16/16>>0"),
                                       element("in_magn_z", 2, "le:s16/16>>0")};
  EXPECT_EQ(iio_scan_layout(plain), 6u);
  // A byte, then a 32-bit element at 4, then a 16-bit one at 8: 12 bytes (a multiple of 4).
  std::vector<IioScanElement> mixed = {element("in_a", 0, "le:u8/8>>0"), element("in_b", 1, "le:s32/32>>0"),
                                       element("in_c", 2, "be:s16/16>>0")};
  EXPECT_EQ(iio_scan_layout(mixed), 12u);
  EXPECT_EQ(mixed[1].offset_bytes, 4u);
  EXPECT_EQ(mixed[2].offset_bytes, 8u);
}

TEST(IioBuffer, ValuesAreTakenInTheirByteOrderShiftedMaskedAndSignExtended) {
  std::vector<IioScanElement> e = {element("be16", 0, "be:s16/16>>0"), element("le12", 1, "le:s12/16>>4"),
                                   element("u16", 2, "le:u16/16>>0"), element("le32", 3, "le:s32/32>>0"),
                                   element("u12", 4, "be:u12/16>>0"), element("ts", 5, "le:s64/64>>0")};
  ASSERT_EQ(iio_scan_layout(e), 24u);
  std::uint8_t scan[24] = {};
  scan[0] = 0xfe;  // -436 big-endian: fe 4c
  scan[1] = 0x4c;
  scan[2] = 0xf0;  // 0xfff0 little-endian, 12 bits above bit 4: -1
  scan[3] = 0xff;
  scan[4] = 0xff;  // 65535 unsigned
  scan[5] = 0xff;
  const std::int32_t v32 = -70000;
  std::memcpy(scan + 8, &v32, 4);  // this host is little-endian
  scan[12] = 0xf8;  // 0xf801 big-endian, the low 12 bits: 0x801 = 2049, unsigned (the top bits are not the value)
  scan[13] = 0x01;
  const std::int64_t ts = 1234567890123LL;
  std::memcpy(scan + 16, &ts, 8);
  EXPECT_EQ(iio_scan_value(scan, e[0]), -436);
  EXPECT_EQ(iio_scan_value(scan, e[1]), -1);
  EXPECT_EQ(iio_scan_value(scan, e[2]), 65535);
  EXPECT_EQ(iio_scan_value(scan, e[3]), -70000);
  EXPECT_EQ(iio_scan_value(scan, e[4]), 2049);
  EXPECT_EQ(iio_scan_value(scan, e[5]), ts);
}

TEST(IioBuffer, OpenSetsTheTriggerEnablesOnlyItsElementsAndDisablesAtClose) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  tree.add_hmc5883l_buffer(0);
  tree.set(0, "scan_elements/in_temp_en", "1");  // left on by someone else: not in our scan
  tree.add_trigger(0, "strapdown-test-trig");
  std::string error;
  {
    IioBuffer buffer;
    ASSERT_TRUE(buffer.open(tree.root(), tree.link(0), "iio:device0", tree.dev_root(), "strapdown-test-trig",
                            {"in_magn_x", "in_magn_y", "in_magn_z"}, error))
        << error;
    EXPECT_EQ(tree.get(0, "trigger/current_trigger"), "strapdown-test-trig");
    EXPECT_EQ(tree.get(0, "scan_elements/in_magn_x_en"), "1");
    EXPECT_EQ(tree.get(0, "scan_elements/in_magn_z_en"), "1");
    EXPECT_EQ(tree.get(0, "scan_elements/in_timestamp_en"), "1");
    EXPECT_EQ(tree.get(0, "scan_elements/in_temp_en"), "0");
    EXPECT_EQ(tree.get(0, "current_timestamp_clock"), "monotonic");
    EXPECT_EQ(tree.get(0, "buffer/length"), std::to_string(IioBuffer::kLengthScans));
    EXPECT_EQ(tree.get(0, "buffer/enable"), "1");
    EXPECT_EQ(buffer.scan_bytes(), 16u);
    EXPECT_TRUE(buffer.has_timestamp());
  }
  EXPECT_EQ(tree.get(0, "buffer/enable"), "0");
}

TEST(IioBuffer, DrainKeepsTheNewestWholeScanAndSaysWhenThereIsNone) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_device(0, "testmag", "0-000c");
  tree.add_buffer(0, {{"in_magn_x", 0, "le:s16/16>>0"}, {"in_magn_y", 1, "le:s16/16>>0"}, {"in_magn_z", 2, "le:s16/16>>0"}});
  tree.add_trigger(1, "t");
  IioBuffer buffer;
  std::string error;
  ASSERT_TRUE(buffer.open(tree.root(), tree.link(0), "iio:device0", tree.dev_root(), "t",
                          {"in_magn_z", "in_magn_x", "in_magn_y"}, error))
      << error;
  EXPECT_FALSE(buffer.has_timestamp());
  int e = 0;
  EXPECT_EQ(buffer.drain(e), IioBuffer::Drain::kNoScan);
  // Two scans (x, y, z) = (1, 2, 3) then (-4, 5, -6): the newest is kept.
  tree.push_scan(0, {1, 0, 2, 0, 3, 0, 0xfc, 0xff, 5, 0, 0xfa, 0xff});
  EXPECT_EQ(buffer.drain(e), IioBuffer::Drain::kNewScan);
  // Slots in the order asked for: z, x, y.
  EXPECT_EQ(buffer.value(0), -6);
  EXPECT_EQ(buffer.value(1), -4);
  EXPECT_EQ(buffer.value(2), 5);
  EXPECT_EQ(buffer.drain(e), IioBuffer::Drain::kNoScan);
}

TEST(IioBuffer, StartUpFailuresNameTheFile) {
  TempDir dir;
  FakeIioTree tree(dir.file("sys"));
  tree.add_hmc5883l(0);
  std::string error;
  {
    IioBuffer buffer;
    EXPECT_FALSE(buffer.open(tree.root(), tree.link(0), "iio:device0", tree.dev_root(), "t", {"in_magn_x"}, error));
    EXPECT_THAT(error, HasSubstr("iio:device0 has no triggered buffer"));
  }
  tree.add_hmc5883l_buffer(0);
  tree.add_trigger(0, "mpu6050-dev1");
  {
    IioBuffer buffer;
    EXPECT_FALSE(buffer.open(tree.root(), tree.link(0), "iio:device0", tree.dev_root(), "t", {"in_magn_x"}, error));
    EXPECT_THAT(error, HasSubstr("no IIO trigger 't'"));
    EXPECT_THAT(error, HasSubstr("triggers present: mpu6050-dev1"));
  }
  tree.set(0, "scan_elements/in_magn_y_type", "le:s16/16");
  {
    IioBuffer buffer;
    EXPECT_FALSE(buffer.open(tree.root(), tree.link(0), "iio:device0", tree.dev_root(), "mpu6050-dev1",
                             {"in_magn_x", "in_magn_y", "in_magn_z"}, error));
    EXPECT_THAT(error, HasSubstr("in_magn_y_type is not a scan type"));
    EXPECT_THAT(error, HasSubstr("'le:s16/16'"));
  }
  {
    IioBuffer buffer;
    EXPECT_FALSE(buffer.open(tree.root(), tree.link(0), "iio:device0", tree.dev_root(), "mpu6050-dev1",
                             {"in_accel_x"}, error));
    EXPECT_THAT(error, HasSubstr("no scan element"));
    EXPECT_THAT(error, HasSubstr("in_accel_x_en"));
  }
}
