#include "components/calibration_store/calibration_store.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <zlib.h>

namespace strapdown {

const char* slot_status_text(SlotStatus s) {
  switch (s) {
    case SlotStatus::kValid: return "valid";
    case SlotStatus::kMissing: return "missing (never written)";
    case SlotStatus::kEmpty: return "empty (all zeros or erased)";
    case SlotStatus::kReadError: return "storage read failed";
    case SlotStatus::kTruncated: return "truncated (shorter than its header says)";
    case SlotStatus::kBadMagic: return "not a calibration slot (bad magic)";
    case SlotStatus::kBadVersion: return "format version not supported by this build";
    case SlotStatus::kBadLength: return "length field does not match the format version";
    case SlotStatus::kBadCrc: return "CRC-32 mismatch (corrupted)";
    case SlotStatus::kImplausible: return "content fails validation (non-finite or out-of-range values)";
    case SlotStatus::kWrongSensor: return "made for another sensor";
    case SlotStatus::kBadPadding: return "non-zero bytes after the CRC (the padding is written as zeros)";
  }
  return "?";
}

namespace calibration_image {
namespace {

constexpr double kMaxDeviationCoefficient_deg = 20.0;

// Explicit little-endian packing: the image is the same on every host and compiler.
class Writer {
 public:
  explicit Writer(std::span<std::uint8_t> out) : out_(out) {}
  void u8(std::uint8_t v) { out_[pos_++] = v; }
  void u16(std::uint16_t v) { for (int i = 0; i < 2; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); }
  void u32(std::uint32_t v) { for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); }
  void u64(std::uint64_t v) { for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void bytes(std::span<const char> b) { for (char c : b) u8(static_cast<std::uint8_t>(c)); }
  std::size_t pos() const { return pos_; }

 private:
  std::span<std::uint8_t> out_;
  std::size_t pos_ = 0;
};

class Reader {
 public:
  Reader(std::span<const std::uint8_t> in, std::size_t pos) : in_(in), pos_(pos) {}
  std::uint8_t u8() { return in_[pos_++]; }
  std::uint16_t u16() { std::uint16_t v = 0; for (int i = 0; i < 2; ++i) v |= static_cast<std::uint16_t>(u8() << (8 * i)); return v; }
  std::uint32_t u32() { std::uint32_t v = 0; for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(u8()) << (8 * i); return v; }
  std::uint64_t u64() { std::uint64_t v = 0; for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(u8()) << (8 * i); return v; }
  double f64() { return std::bit_cast<double>(u64()); }

 private:
  std::span<const std::uint8_t> in_;
  std::size_t pos_;
};

std::uint32_t crc_of(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}

template <typename M>
void put_matrix(Writer& w, const M& m) {
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) w.f64(m(r, c));
}
template <typename M>
void get_matrix(Reader& r, M& m) {
  for (int i = 0; i < m.rows(); ++i)
    for (int c = 0; c < m.cols(); ++c) m(i, c) = r.f64();
}

bool known_method(std::uint8_t m) { return m <= static_cast<std::uint8_t>(CalibrationMethod::kAlignment); }

}  // namespace

std::size_t encode(const CalibrationRecord& rec, std::uint32_t sequence, std::span<std::uint8_t> out) {
  Writer w(out);
  w.u32(kMagic);
  w.u16(kFormatVersion);
  w.u16(0);
  w.u32(sequence);
  w.u32(static_cast<std::uint32_t>(kPayloadBytes));
  w.bytes(rec.sensor_id);
  w.u8(static_cast<std::uint8_t>(rec.method));
  w.u8(static_cast<std::uint8_t>(rec.acc_method));
  w.u16(0);
  w.u32(0);
  w.u64(static_cast<std::uint64_t>(rec.made_unix_s));
  w.u32(rec.sample_count);
  w.u32(0);
  w.f64(rec.rms_residual_mG);
  w.f64(rec.coverage_pct);
  w.f64(rec.field_G);
  const Calibration& t = rec.table;
  put_matrix(w, t.hard_iron_G);
  put_matrix(w, t.soft_iron);
  put_matrix(w, t.mag_to_acc);
  put_matrix(w, t.acc_offset_g);
  put_matrix(w, t.acc_scale);
  w.f64(t.tilt_zero_pitch_deg);
  w.f64(t.tilt_zero_roll_deg);
  // Format 2: the compass swing.
  const DeviationCoefficients& dv = t.deviation;
  for (double c : {dv.a_deg, dv.b_deg, dv.c_deg, dv.d_deg, dv.e_deg}) w.f64(c);
  w.u64(static_cast<std::uint64_t>(rec.swing_made_unix_s));
  w.u32(rec.swing_points);
  w.u32(0);
  w.f64(rec.swing_rms_residual_deg);
  w.f64(rec.swing_max_residual_deg);
  const std::uint32_t crc = crc_of(out.first(w.pos()));
  w.u32(crc);
  return w.pos();
}

const char* validate(const Calibration& t) {
  const bool finite = t.hard_iron_G.allFinite() && t.soft_iron.allFinite() && t.mag_to_acc.allFinite() &&
                      t.acc_offset_g.allFinite() && t.acc_scale.allFinite() && std::isfinite(t.tilt_zero_pitch_deg) &&
                      std::isfinite(t.tilt_zero_roll_deg);
  if (!finite) return "a value is NaN or infinite";
  if (t.hard_iron_G.cwiseAbs().maxCoeff() > 2.0) return "hard iron beyond 2 G on an axis";
  if (t.soft_iron.determinant() <= 0.0 || t.soft_iron.cwiseAbs().maxCoeff() > 10.0) return "soft-iron matrix singular, reflecting or huge";
  if ((t.mag_to_acc.transpose() * t.mag_to_acc - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      t.mag_to_acc.determinant() <= 0.0)
    return "alignment is not a rotation";
  if (t.acc_offset_g.cwiseAbs().maxCoeff() > 0.5) return "accelerometer offset beyond 0.5 g";
  if (t.acc_scale.minCoeff() < 0.5 || t.acc_scale.maxCoeff() > 2.0) return "accelerometer scale outside 0.5..2";
  if (std::abs(t.tilt_zero_pitch_deg) > 45.0 || std::abs(t.tilt_zero_roll_deg) > 45.0) return "tilt zero beyond 45 deg";
  // A compass whose residual deviation needs more than this is mis-calibrated or mounted next to
  // iron: the swing is no cure for that (and a large correction would hide it).
  const DeviationCoefficients& d = t.deviation;
  if (!d.all_finite()) return "a deviation coefficient is NaN or infinite";
  if (std::abs(d.a_deg) > kMaxDeviationCoefficient_deg || std::abs(d.b_deg) > kMaxDeviationCoefficient_deg ||
      std::abs(d.c_deg) > kMaxDeviationCoefficient_deg || std::abs(d.d_deg) > kMaxDeviationCoefficient_deg ||
      std::abs(d.e_deg) > kMaxDeviationCoefficient_deg)
    return "a deviation coefficient beyond 20 deg";
  return nullptr;
}

Decoded decode(std::span<const std::uint8_t> bytes, std::string_view expected_sensor_id) {
  Decoded d;
  if (bytes.empty()) return d;  // kMissing
  const bool all_zero = std::all_of(bytes.begin(), bytes.end(), [](std::uint8_t b) { return b == 0x00; });
  const bool all_erased = std::all_of(bytes.begin(), bytes.end(), [](std::uint8_t b) { return b == 0xFF; });
  if (all_zero || all_erased) {
    d.status = SlotStatus::kEmpty;
    return d;
  }
  if (bytes.size() < kHeaderBytes) {
    d.status = bytes.size() >= 4 && Reader(bytes, 0).u32() != kMagic ? SlotStatus::kBadMagic : SlotStatus::kTruncated;
    return d;
  }
  Reader h(bytes, 0);
  if (h.u32() != kMagic) {
    d.status = SlotStatus::kBadMagic;
    return d;
  }
  d.version = h.u16();
  if (d.version != kFormatVersion && d.version != kFormatVersionV1) {
    d.status = SlotStatus::kBadVersion;
    return d;
  }
  const std::size_t payload_bytes = d.version == kFormatVersionV1 ? kPayloadBytesV1 : kPayloadBytes;
  const std::uint16_t reserved = h.u16();
  d.sequence = h.u32();
  const std::uint32_t length = h.u32();
  if (length != payload_bytes || reserved != 0) {
    d.status = SlotStatus::kBadLength;
    return d;
  }
  if (bytes.size() < kHeaderBytes + payload_bytes + kCrcBytes) {
    d.status = SlotStatus::kTruncated;
    return d;
  }
  const std::uint32_t stored_crc = Reader(bytes, kHeaderBytes + payload_bytes).u32();
  if (stored_crc != crc_of(bytes.first(kHeaderBytes + payload_bytes))) {
    d.status = SlotStatus::kBadCrc;
    return d;
  }
  // The rest of the slot is written as zeros and lies outside the CRC: it must still be zeros,
  // or a corruption there would go unseen (and the slot would not re-read as what was written).
  for (std::size_t i = kHeaderBytes + payload_bytes + kCrcBytes; i < bytes.size(); ++i) {
    if (bytes[i] != 0) {
      d.status = SlotStatus::kBadPadding;
      return d;
    }
  }
  Reader r(bytes, kHeaderBytes);
  CalibrationRecord& rec = d.record;
  for (char& c : rec.sensor_id) c = static_cast<char>(r.u8());
  const std::uint8_t method = r.u8(), acc_method = r.u8();
  // Reserved fields are written as zero; anything else is not an image this version wrote (and
  // would not re-serialise to the same bytes).
  std::uint32_t reserved_payload = r.u16();
  reserved_payload |= r.u32();
  rec.made_unix_s = static_cast<std::int64_t>(r.u64());
  rec.sample_count = r.u32();
  reserved_payload |= r.u32();
  rec.rms_residual_mG = r.f64();
  rec.coverage_pct = r.f64();
  rec.field_G = r.f64();
  Calibration& t = rec.table;
  get_matrix(r, t.hard_iron_G);
  get_matrix(r, t.soft_iron);
  get_matrix(r, t.mag_to_acc);
  get_matrix(r, t.acc_offset_g);
  get_matrix(r, t.acc_scale);
  t.tilt_zero_pitch_deg = r.f64();
  t.tilt_zero_roll_deg = r.f64();
  if (d.version != kFormatVersionV1) {
    DeviationCoefficients& dv = t.deviation;
    for (double* c : {&dv.a_deg, &dv.b_deg, &dv.c_deg, &dv.d_deg, &dv.e_deg}) *c = r.f64();
    rec.swing_made_unix_s = static_cast<std::int64_t>(r.u64());
    rec.swing_points = r.u32();
    reserved_payload |= r.u32();
    rec.swing_rms_residual_deg = r.f64();
    rec.swing_max_residual_deg = r.f64();
  }  // a format-1 slot predates the swing: no deviation (the record's defaults)
  t.calibrated = true;
  // A CRC only proves the bytes are what some writer wrote; the table must also make sense.
  if (reserved_payload != 0 || rec.sensor_id.back() != '\0' || !known_method(method) || !known_method(acc_method) || validate(t) != nullptr) {
    d.status = SlotStatus::kImplausible;
    return d;
  }
  rec.method = static_cast<CalibrationMethod>(method);
  rec.acc_method = static_cast<CalibrationMethod>(acc_method);
  d.status = rec.sensor() == expected_sensor_id ? SlotStatus::kValid : SlotStatus::kWrongSensor;
  return d;
}

}  // namespace calibration_image

namespace {
// Sequence numbers compare as serial numbers, so the pair keeps working past 2^32 commits.
bool newer(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) > 0; }
}  // namespace

CalibrationStore::CalibrationStore(StoragePort& storage, std::string_view sensor_id) : storage_(storage) {
  std::copy_n(sensor_id.begin(), std::min(sensor_id.size(), kSensorIdBytes - 1), sensor_id_.begin());
  records_[0].set_sensor(this->sensor_id());
  records_[1] = records_[0];
}

SlotInfo CalibrationStore::read_slot(StorageSlot s) {
  SlotInfo info;
  buffer_.fill(0);
  std::size_t n = 0;
  const std::size_t slot_bytes = std::min(buffer_.size(), storage_.slot_capacity_bytes());
  info.storage_error = storage_.read_slot(s, std::span<std::uint8_t>(buffer_).first(slot_bytes), n);
  if (info.storage_error == StorageError::kMissing) {
    info.status = SlotStatus::kMissing;
    return info;
  }
  if (info.storage_error != StorageError::kNone) {
    info.status = SlotStatus::kReadError;
    return info;
  }
  const calibration_image::Decoded d = calibration_image::decode(std::span<const std::uint8_t>(buffer_).first(n), sensor_id());
  info.status = d.status;
  info.sequence = d.sequence;
  info.record = d.record;
  return info;
}

bool CalibrationStore::load() {
  slots_[0] = read_slot(StorageSlot::kA);
  slots_[1] = read_slot(StorageSlot::kB);
  const bool a = slots_[0].status == SlotStatus::kValid, b = slots_[1].status == SlotStatus::kValid;
  CalibrationRecord identity;
  identity.set_sensor(sensor_id());
  pending_.store(false, std::memory_order_release);
  slot_unread_ = slots_[0].status == SlotStatus::kReadError || slots_[1].status == SlotStatus::kReadError;
  active_slot_valid_ = a || b;
  if (!active_slot_valid_) {
    records_[0] = identity;
    active_index_.store(0, std::memory_order_release);
    active_sequence_ = 0;
    return false;
  }
  active_slot_ = (a && b) ? (newer(slots_[1].sequence, slots_[0].sequence) ? StorageSlot::kB : StorageSlot::kA)
                          : (a ? StorageSlot::kA : StorageSlot::kB);
  const SlotInfo& winner = slots_[static_cast<std::size_t>(active_slot_)];
  records_[0] = winner.record;
  active_index_.store(0, std::memory_order_release);
  active_sequence_ = winner.sequence;
  return true;
}

CommitResult CalibrationStore::commit(const CalibrationRecord& record) {
  if (calibration_image::validate(record.table) != nullptr) return CommitResult::kInvalidTable;
  if (pending_.load(std::memory_order_acquire)) return CommitResult::kSwapPending;
  if (slot_unread_) return CommitResult::kSlotUnreadable;
  // The slot not holding the active table: the active one stays intact whatever happens next.
  StorageSlot target = StorageSlot::kA;
  if (active_slot_valid_) {
    target = other_slot(active_slot_);
  } else if (slots_[0].status == SlotStatus::kValid) {
    target = StorageSlot::kB;
  }
  const std::uint32_t sequence = active_slot_valid_ ? active_sequence_ + 1 : 1;
  CalibrationRecord rec = record;
  rec.set_sensor(sensor_id());
  rec.table.calibrated = true;
  const std::size_t size = calibration_image::encode(rec, sequence, buffer_);
  SlotInfo& slot_info = slots_[static_cast<std::size_t>(target)];
  auto fail = [&](CommitResult r, StorageError e) {
    slot_info = SlotInfo{};
    slot_info.status = SlotStatus::kReadError;
    slot_info.storage_error = e;
    return r;
  };
  if (const StorageError e = storage_.write_slot(target, std::span<const std::uint8_t>(buffer_).first(size)); e != StorageError::kNone) {
    return fail(CommitResult::kWriteFail, e);
  }
  if (const StorageError e = storage_.sync(target); e != StorageError::kNone) return fail(CommitResult::kSyncFail, e);
  const SlotInfo back = read_slot(target);
  if (back.status != SlotStatus::kValid || back.sequence != sequence) {
    return fail(CommitResult::kReadBackMismatch, back.storage_error);
  }
  slot_info = back;
  // Stage into the inactive half; the pipeline never reads it until run() flips the index.
  const int inactive = 1 - active_index_.load(std::memory_order_acquire);
  records_[static_cast<std::size_t>(inactive)] = back.record;
  pending_slot_ = target;
  pending_sequence_ = sequence;
  pending_.store(true, std::memory_order_release);
  return CommitResult::kOk;
}

void CalibrationStore::run(const FrameContext& /*frame*/) {
  if (!pending_.load(std::memory_order_acquire)) return;
  active_index_.store(1 - active_index_.load(std::memory_order_relaxed), std::memory_order_release);
  active_slot_ = pending_slot_;
  active_sequence_ = pending_sequence_;
  active_slot_valid_ = true;
  ++counters_.swap_count;
  pending_.store(false, std::memory_order_release);
}

}  // namespace strapdown
