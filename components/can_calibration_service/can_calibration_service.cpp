#include "components/can_calibration_service/can_calibration_service.hpp"

#include <cmath>
#include <ctime>

#include "interfaces/units.hpp"

#include "libraries/can_frames/can_frames.hpp"

namespace strapdown {
namespace {
// The request and response layouts are the DBC's (generated tables): one place for the bits.
using Request = can::cas::NodeServiceRequest;
using Response = can::cas::NodeServiceResponse;
}  // namespace

namespace cal_service {

const char* state_name(State s) {
  switch (s) {
    case State::kIdle: return "idle";
    case State::kCollecting: return "collecting";
    case State::kCollected: return "collected";
    case State::kFitting: return "fitting";
    case State::kFitted: return "fitted";
    case State::kRejected: return "rejected";
    case State::kCommitting: return "committing";
    case State::kCommitted: return "committed";
    case State::kFailed: return "failed";
    case State::kSwing: return "swing";
    case State::kSwingMeasuring: return "swing measuring";
  }
  return "unknown";
}

const char* result_text(Result r) {
  switch (r) {
    case Result::kOk: return "ok";
    case Result::kNotAtRest: return "the node is not at rest (acceleration, turn or sensor fault): hold it still";
    case Result::kOutOfSequence: return "out of sequence for the node's calibration state";
    case Result::kBusy: return "busy: the node is fitting or committing";
    case Result::kMalformed: return "malformed request (length or data type)";
    case Result::kUnknownMethod: return "unknown calibration method";
    case Result::kTooFewSamples: return "fit rejected: too few samples (move the unit through more orientations)";
    case Result::kLowCoverage: return "fit rejected: too little coverage (tumble through more orientations)";
    case Result::kHighResidual: return "fit rejected: residual too high (magnetic disturbance nearby?)";
    case Result::kFitRejected: return "fit rejected (implausible field, soft iron or tilt: see the node's log)";
    case Result::kCommitFailed: return "commit failed: the calibration store could not be written";
    case Result::kNoStore: return "the node has no calibration store";
    case Result::kTooFewSwingPoints: return "too few swing points: at least 8 headings round the rose";
    case Result::kSwingFitRejected: return "swing fit rejected: a gap between neighbouring headings too wide (or degenerate)";
    case Result::kNotCalibrated: return "the node has no stored calibration: calibrate first, then swing";
  }
  return "unknown reason";
}

Result result_for(FitRejection rejection) {
  switch (rejection) {
    case FitRejection::kTooFewSamples: return Result::kTooFewSamples;
    case FitRejection::kLowCoverage: return Result::kLowCoverage;
    case FitRejection::kHighResidual: return Result::kHighResidual;
    case FitRejection::kNone:
    case FitRejection::kImplausible: break;
  }
  return Result::kFitRejected;
}

void encode_status(const Status& st, std::uint8_t* data) {
  can::encode_signal(Response::kCalState.layout, static_cast<double>(st.state), data, Response::kFrameDlc);
  can::encode_signal(Response::kCalCoverage.layout, st.coverage_pct, data, Response::kFrameDlc);
  can::encode_signal(Response::kCalSampleCount.layout, static_cast<double>(st.sample_count), data, Response::kFrameDlc);
  can::encode_signal(Response::kCalResidual.layout, st.residual_mG, data, Response::kFrameDlc);
}

Status decode_status(const std::uint8_t* data) {
  Status st;
  st.state = static_cast<State>(static_cast<int>(*can::decode_signal(Response::kCalState.layout, data, Response::kFrameDlc)));
  st.coverage_pct = *can::decode_signal(Response::kCalCoverage.layout, data, Response::kFrameDlc);
  st.sample_count = static_cast<std::uint32_t>(*can::decode_signal(Response::kCalSampleCount.layout, data, Response::kFrameDlc));
  st.residual_mG = *can::decode_signal(Response::kCalResidual.layout, data, Response::kFrameDlc);
  return st;
}

void encode_swing_status(const SwingStatus& st, std::uint8_t* data) {
  can::encode_signal(Response::kSwingState.layout, static_cast<double>(st.state), data, Response::kFrameDlc);
  can::encode_signal(Response::kSwingPointCount.layout, static_cast<double>(st.points), data, Response::kFrameDlc);
  can::encode_signal(Response::kSwingIndicated.layout, st.indicated_deg, data, Response::kFrameDlc);
  can::encode_signal(Response::kSwingSpread.layout, st.spread_deg, data, Response::kFrameDlc);
}

SwingStatus decode_swing_status(const std::uint8_t* data) {
  SwingStatus st;
  st.state = static_cast<State>(static_cast<int>(*can::decode_signal(Response::kSwingState.layout, data, Response::kFrameDlc)));
  st.points = static_cast<std::uint32_t>(*can::decode_signal(Response::kSwingPointCount.layout, data, Response::kFrameDlc));
  st.indicated_deg = *can::decode_signal(Response::kSwingIndicated.layout, data, Response::kFrameDlc);
  st.spread_deg = *can::decode_signal(Response::kSwingSpread.layout, data, Response::kFrameDlc);
  return st;
}
}  // namespace cal_service

using cal_service::Result;
using cal_service::State;

CanCalibrationService::CanCalibrationService(const MonitorConfig& monitor, const AttitudeConfig& attitude,
                                             std::uint8_t node_id, PublishedSolutionTapQueue& solutions,
                                             RawSampleTapQueue& samples, CompassHeadingTapQueue& headings,
                                             CalibrationCommitPort* store)
    : solutions_(solutions),
      samples_(samples),
      store_(store),
      node_id_(node_id),
      gates_(monitor),
      two_axis_tilt_(attitude.tilt_sensor == TiltSensorKind::kTwoAxis),
      calibrator_(std::make_unique<Calibrator>(CalibratorOptions{})),
      headings_(headings) {
  fit_.reason.reserve(256);
  swing_fit_.reason.reserve(256);
  worker_ = std::thread([this] { worker_main(); });
}

CanCalibrationService::~CanCalibrationService() {
  // A running fit or commit finishes first (a half-written slot is what the CRC is for, but
  // there is no reason to make one).
  job_.store(kStopJob, std::memory_order_release);
  job_.notify_one();
  if (worker_.joinable()) worker_.join();
}

// The non-real-time partition: waits for a job, runs it, reports done.
void CanCalibrationService::worker_main() {
  for (;;) {
    job_.wait(kNoJob, std::memory_order_acquire);
    const int job = job_.load(std::memory_order_acquire);
    if (job == kStopJob) return;
    if (job == kFitJob && swinging_) {
      swing_fit_ = swing_.fit();
    } else if (job == kFitJob) {
      CalibrationRecord base{};
      if (store_ != nullptr) store_->base_record(base);
      fit_ = calibrator_->fit(base);
    } else if (job == kCommitJob && swinging_) {
      // The stored calibration as it is now, its deviation replaced (a re-swing replaces the
      // coefficients: the points were measured without them).
      CalibrationRecord record{};
      if (!store_->base_record(record)) {
        commit_ = CommitResult::kInvalidTable;
      } else {
        record.table.deviation = swing_fit_.coefficients;
        record.swing_made_unix_s = static_cast<std::int64_t>(std::time(nullptr));
        record.swing_points = static_cast<std::uint32_t>(swing_fit_.points);
        record.swing_rms_residual_deg = swing_fit_.rms_residual_deg;
        record.swing_max_residual_deg = swing_fit_.max_residual_deg;
        commit_ = store_->commit(record);
      }
    } else if (job == kCommitJob) {
      CalibrationRecord record = fit_.record;
      record.made_unix_s = static_cast<std::int64_t>(std::time(nullptr));
      commit_ = store_->commit(record);
    }
    int expected = job;
    job_.compare_exchange_strong(expected, kNoJob, std::memory_order_acq_rel);
    done_.store(true, std::memory_order_release);
  }
}

void CanCalibrationService::post(Job job) {
  done_.store(false, std::memory_order_relaxed);
  job_.store(job, std::memory_order_release);
  job_.notify_one();
}

void CanCalibrationService::refresh_solution() { solutions_.pop_latest(solution_); }

bool CanCalibrationService::at_rest() const { return gates_.at_rest(solution_, !two_axis_tilt_); }

cal_service::Status CanCalibrationService::status() const {
  cal_service::Status st;
  st.state = state_;
  if (swinging_) {  // a swing: the points held; no coverage or field residual
    st.sample_count = static_cast<std::uint32_t>(swing_.size());
    return st;
  }
  st.coverage_pct = calibrator_->coverage_pct();
  st.sample_count = static_cast<std::uint32_t>(calibrator_->sample_count());
  if (state_ == State::kFitted || state_ == State::kRejected || state_ == State::kCommitting ||
      state_ == State::kCommitted || state_ == State::kFailed) {
    st.residual_mG = fit_.quality.rms_residual_mG;
    if (fit_.quality.coverage_pct > 0) st.coverage_pct = fit_.quality.coverage_pct;
  }
  if (!std::isfinite(st.residual_mG)) st.residual_mG = 204.7;
  return st;
}

Result CanCalibrationService::start(std::uint8_t method) {
  CalibrationMethod m = CalibrationMethod::kNone;
  switch (method) {
    case static_cast<std::uint8_t>(CalibrationMethod::kPlanar): m = CalibrationMethod::kPlanar; break;
    case static_cast<std::uint8_t>(CalibrationMethod::kEllipsoid): m = CalibrationMethod::kEllipsoid; break;
    case static_cast<std::uint8_t>(CalibrationMethod::kLevel): m = CalibrationMethod::kLevel; break;
    case static_cast<std::uint8_t>(CalibrationMethod::kAlignment): m = CalibrationMethod::kAlignment; break;
    default: return Result::kUnknownMethod;
  }
  if (state_ == State::kCollecting || state_ == State::kCollected || state_ == State::kSwing ||
      state_ == State::kSwingMeasuring) {
    return Result::kOutOfSequence;
  }
  if (state_ == State::kFitting || state_ == State::kCommitting) return Result::kBusy;
  refresh_solution();  // this frame's published solution (the publisher ran before the services)
  if (!at_rest()) return Result::kNotAtRest;
  swinging_ = false;
  CalibratorOptions options;
  options.method = m;
  options.two_axis_tilt = two_axis_tilt_;
  // The model's field strength here, when the geomagnetic monitor has a reference (else 0:
  // unknown, the fit finds the radius itself).
  if (solution_.model_field_G > 0.0) options.expected_field_G = solution_.model_field_G;
  options_ = options;
  calibrator_->restart(options_);
  last_sample_ns_ = -1;
  failure_ = Result::kOk;
  state_ = State::kCollecting;
  return Result::kOk;
}

cal_service::SwingStatus CanCalibrationService::swing_status() const {
  cal_service::SwingStatus st;
  st.state = state_;
  st.points = static_cast<std::uint32_t>(swing_.size());
  if (swing_.size() > 0) {
    st.indicated_deg = swing_.point(swing_.size() - 1).indicated_deg;
    st.spread_deg = std::min(last_spread_deg_, 3.15);
  }
  return st;
}

Result CanCalibrationService::start_swing() {
  if (state_ == State::kCollecting || state_ == State::kCollected || state_ == State::kSwing ||
      state_ == State::kSwingMeasuring) {
    return Result::kOutOfSequence;
  }
  if (state_ == State::kFitting || state_ == State::kCommitting) return Result::kBusy;
  if (store_ == nullptr) return Result::kNoStore;
  // A swing corrects what the iron calibration left: without one there is nothing to correct.
  CalibrationRecord base{};
  if (!store_->base_record(base)) return Result::kNotCalibrated;
  refresh_solution();
  if (!at_rest()) return Result::kNotAtRest;
  swinging_ = true;
  swing_.clear();
  last_spread_deg_ = 0.0;
  failure_ = Result::kOk;
  state_ = State::kSwing;
  return Result::kOk;
}

Result CanCalibrationService::swing_point(const CanFrame& f) {
  if (state_ == State::kFitting || state_ == State::kCommitting) return Result::kBusy;
  if (state_ != State::kSwing || swing_.size() >= CompassSwing::kMaxPoints) return Result::kOutOfSequence;
  const double heading_deg = can::decode_signal(Request::kSwingHeading.layout, f.data.data(), f.dlc).value_or(-1.0);
  const double average_s = can::decode_signal(Request::kSwingAverageTime.layout, f.data.data(), f.dlc).value_or(-1.0);
  if (!(heading_deg >= 0.0 && heading_deg < 360.0) || !(average_s >= 0.1 && average_s <= 600.0)) return Result::kMalformed;
  refresh_solution();
  if (!at_rest()) return Result::kNotAtRest;  // moving or in flight: refused at once
  point_heading_deg_ = heading_deg;
  point_average_s_ = average_s;
  point_start_ns_ = -1;
  rest_count_ = 0;
  failure_ = Result::kOk;
  state_ = State::kSwingMeasuring;
  return Result::kOk;
}

// While the node is at rest with a valid heading, the compass heading (without the stored
// deviation) is averaged over the point's time; any movement starts the window again. The mean
// is taken about the window's first heading (changes across 0/360 unwrapped): at rest the
// heading moves by far less than 180 deg, so this is the circular mean without the sines.
void CanCalibrationService::measure_swing_point() {
  CompassHeading h;
  if (!headings_.pop_latest(h) || h.time_ns == last_heading_ns_) return;
  last_heading_ns_ = h.time_ns;
  if (point_start_ns_ < 0) point_start_ns_ = h.time_ns;
  const bool timed_out = to_seconds(h.time_ns - point_start_ns_) >= cal_service::kSwingRestTimeout_s;
  const bool rest = h.computable && solution_.heading_valid && at_rest();
  if (!rest) {
    rest_count_ = 0;
  } else {
    if (rest_count_ == 0) {
      rest_start_ns_ = h.time_ns;
      rest_reference_deg_ = h.heading_deg;
      rest_sum_deg_ = rest_sum_sq_deg2_ = 0.0;
    }
    const double change_deg = wrap_180(h.heading_deg - rest_reference_deg_);
    rest_sum_deg_ += change_deg;
    rest_sum_sq_deg2_ += change_deg * change_deg;
    ++rest_count_;
    // The averaged time: from the first to the last heading plus one heading's spacing.
    const double n = static_cast<double>(rest_count_);
    const double span_s = rest_count_ >= 2 ? to_seconds(h.time_ns - rest_start_ns_) * n / (n - 1.0) : 0.0;
    if (span_s >= point_average_s_) {
      const double mean_change_deg = rest_sum_deg_ / n;
      // Stored at the 0.01 deg the response reports, so the client's fit of the reported points
      // is the node's fit, bit for bit.
      double indicated_deg = std::round(wrap_360(rest_reference_deg_ + mean_change_deg) * 100.0) / 100.0;
      if (indicated_deg >= 360.0) indicated_deg -= 360.0;
      last_spread_deg_ = std::sqrt(std::max(0.0, rest_sum_sq_deg2_ / n - mean_change_deg * mean_change_deg));
      swing_.add({point_heading_deg_, indicated_deg});
      state_ = State::kSwing;
      return;
    }
  }
  if (timed_out) {
    failure_ = Result::kNotAtRest;  // reported by the next swing status
    state_ = State::kSwing;
  }
}

bool CanCalibrationService::handle_service(const CanFrame& f, CanFrame& response, bool& malformed) {
  // The node services have checked the 4-byte header is there.
  auto get = [&f](const can::SignalSpec& s) {
    return static_cast<int>(can::decode_signal(s.layout, f.data.data(), f.dlc).value_or(-1));
  };
  const int service = get(Request::kServiceCode);
  if (service < cal_service::kStart || service > cal_service::kSwingDropLast) return false;
  ++counters_.requests;
  malformed = false;
  response.dlc = 0;
  if (get(Request::kNodeId) != node_id_) {  // broadcast: never answered, never acted on
    malformed = true;
    return true;
  }
  Result result = Result::kOk;
  const int type = get(Request::kDataType);
  const bool nodata_ok = f.dlc == 4 && type == can::data_type::kNoData;
  switch (service) {
    case cal_service::kStart:
      if (f.dlc != 5 || type != can::data_type::kUchar) {
        result = Result::kMalformed;
      } else {
        const auto method = static_cast<std::uint8_t>(get(Request::kCalMethod));
        result = method == cal_service::kMethodSwing ? start_swing() : start(method);
      }
      break;
    case cal_service::kStatus:
      if (!nodata_ok) {
        result = Result::kMalformed;
      } else if (state_ == State::kRejected || state_ == State::kFailed) {
        result = failure_;  // why the fit / commit failed
      }
      break;
    case cal_service::kFinish:
      if (!nodata_ok) {
        result = Result::kMalformed;
      } else if (state_ == State::kFitting || state_ == State::kCommitting) {
        result = Result::kBusy;
      } else if (state_ == State::kSwing && swing_.size() < cal_service::kMinSwingPoints) {
        result = Result::kTooFewSwingPoints;
      } else if (state_ != State::kCollecting && state_ != State::kCollected && state_ != State::kSwing) {
        result = Result::kOutOfSequence;
      } else {
        state_ = State::kFitting;
        post(kFitJob);
      }
      break;
    case cal_service::kCommit:
      if (!nodata_ok) {
        result = Result::kMalformed;
      } else if (state_ == State::kFitting || state_ == State::kCommitting) {
        result = Result::kBusy;
      } else if (state_ != State::kFitted) {
        result = Result::kOutOfSequence;
      } else if (store_ == nullptr) {
        result = Result::kNoStore;
      } else {
        state_ = State::kCommitting;
        post(kCommitJob);
      }
      break;
    case cal_service::kAbort:
      if (!nodata_ok) {
        result = Result::kMalformed;
      } else if (state_ == State::kFitting || state_ == State::kCommitting) {
        result = Result::kBusy;
      } else if (state_ == State::kIdle || state_ == State::kCommitted) {
        result = Result::kOutOfSequence;
      } else {
        state_ = State::kIdle;
        calibrator_->restart(options_);  // forget the samples
        swinging_ = false;
        swing_.clear();
        failure_ = Result::kOk;
      }
      break;
    case cal_service::kSwingPoint:
      if (f.dlc == 4 && type == can::data_type::kNoData) {
        // The swing status: why the last point was refused, while the session waits for the next.
        if (state_ == State::kSwing) result = failure_;
      } else if (f.dlc != 8 || type != can::data_type::kUshort2) {
        result = Result::kMalformed;
      } else {
        result = swing_point(f);
      }
      break;
    case cal_service::kSwingDropLast:
      if (!nodata_ok) {
        result = Result::kMalformed;
      } else if (state_ == State::kFitting || state_ == State::kCommitting) {
        result = Result::kBusy;
      } else if (state_ != State::kSwing || swing_.size() == 0) {
        result = Result::kOutOfSequence;
      } else {
        swing_.drop_last();
        last_spread_deg_ = 0.0;
        failure_ = Result::kOk;
      }
      break;
    default:
      return false;
  }
  const bool status_query = service == cal_service::kStatus || (service == cal_service::kSwingPoint && f.dlc == 4);
  const bool failed_status = status_query && result != Result::kMalformed;
  if (result != Result::kOk && !failed_status) ++counters_.refused;
  malformed = result == Result::kMalformed;
  response.dlc = Response::kFrameDlc;
  auto put = [&response](const can::SignalSpec& s, double value) {
    can::encode_signal(s.layout, value, response.data.data(), response.dlc);
  };
  put(Response::kNodeId, node_id_);
  const bool swing_word = service == cal_service::kSwingPoint || service == cal_service::kSwingDropLast;
  put(Response::kDataType, swing_word ? cal_service::kDataTypeSwingStatus : cal_service::kDataTypeCalStatus);
  put(Response::kServiceCode, service);
  put(Response::kMessageCode, static_cast<double>(result));
  if (swing_word) {
    cal_service::encode_swing_status(swing_status(), &response.data[0]);
  } else {
    cal_service::encode_status(status(), &response.data[0]);
  }
  return true;
}

void CanCalibrationService::poll_worker() {
  if ((state_ != State::kFitting && state_ != State::kCommitting) || !done_.load(std::memory_order_acquire)) return;
  done_.store(false, std::memory_order_relaxed);
  if (state_ == State::kFitting && swinging_) {
    state_ = swing_fit_.ok ? State::kFitted : State::kRejected;
    if (!swing_fit_.ok) failure_ = Result::kSwingFitRejected;
    return;
  }
  if (state_ == State::kFitting) {
    if (fit_.accepted) {
      state_ = State::kFitted;
      return;
    }
    // The calibrator's own reason, forwarded (the text stays on the worker's side).
    failure_ = cal_service::result_for(fit_.rejection);
    state_ = State::kRejected;
    return;
  }
  if (commit_ == CommitResult::kOk) {
    state_ = State::kCommitted;
  } else {
    failure_ = Result::kCommitFailed;
    state_ = State::kFailed;
  }
}

void CanCalibrationService::run(const FrameContext& /*frame*/) {
  poll_worker();
  // All three taps are drained every frame, collecting or not, so neither ever overflows.
  refresh_solution();
  if (state_ == State::kSwingMeasuring) {
    measure_swing_point();
  } else {
    CompassHeading drained;
    headings_.pop_latest(drained);
  }
  SensorSample s;
  const bool fresh = samples_.pop_latest(s);
  if (state_ != State::kCollecting || !fresh) return;
  if ((s.flags & flag::kNoSample) != 0 || s.time_ns == last_sample_ns_) return;  // nothing new
  last_sample_ns_ = s.time_ns;
  if (calibrator_->add(s) != CollectionState::kCollecting) state_ = State::kCollected;
}

}  // namespace strapdown
