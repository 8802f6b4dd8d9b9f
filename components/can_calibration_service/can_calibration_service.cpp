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
}  // namespace cal_service

using cal_service::Result;
using cal_service::State;

CanCalibrationService::CanCalibrationService(const MonitorConfig& monitor, const AttitudeConfig& attitude,
                                             std::uint8_t node_id, PublishedSolutionTapQueue& solutions,
                                             RawSampleTapQueue& samples, CalibrationCommitPort* store)
    : solutions_(solutions),
      samples_(samples),
      store_(store),
      node_id_(node_id),
      gates_(monitor),
      two_axis_tilt_(attitude.tilt_sensor == TiltSensorKind::kTwoAxis),
      calibrator_(std::make_unique<Calibrator>(CalibratorOptions{})) {
  fit_.reason.reserve(256);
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
    if (job == kFitJob) {
      CalibrationRecord base{};
      if (store_ != nullptr) store_->base_record(base);
      fit_ = calibrator_->fit(base);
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
  if (state_ == State::kCollecting || state_ == State::kCollected) return Result::kOutOfSequence;
  if (state_ == State::kFitting || state_ == State::kCommitting) return Result::kBusy;
  refresh_solution();  // this frame's published solution (the publisher ran before the services)
  if (!at_rest()) return Result::kNotAtRest;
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

bool CanCalibrationService::handle_service(const CanFrame& f, CanFrame& response, bool& malformed) {
  // The node services have checked the 4-byte header is there.
  auto get = [&f](const can::SignalSpec& s) {
    return static_cast<int>(can::decode_signal(s.layout, f.data.data(), f.dlc).value_or(-1));
  };
  const int service = get(Request::kServiceCode);
  if (service < cal_service::kStart || service > cal_service::kAbort) return false;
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
        result = start(static_cast<std::uint8_t>(get(Request::kCalMethod)));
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
      } else if (state_ != State::kCollecting && state_ != State::kCollected) {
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
        failure_ = Result::kOk;
      }
      break;
    default:
      return false;
  }
  const bool failed_status = service == cal_service::kStatus && result != Result::kMalformed;
  if (result != Result::kOk && !failed_status) ++counters_.refused;
  malformed = result == Result::kMalformed;
  response.dlc = Response::kFrameDlc;
  auto put = [&response](const can::SignalSpec& s, double value) {
    can::encode_signal(s.layout, value, response.data.data(), response.dlc);
  };
  put(Response::kNodeId, node_id_);
  put(Response::kDataType, cal_service::kDataTypeCalStatus);
  put(Response::kServiceCode, service);
  put(Response::kMessageCode, static_cast<double>(result));
  cal_service::encode_status(status(), &response.data[0]);
  return true;
}

void CanCalibrationService::poll_worker() {
  if ((state_ != State::kFitting && state_ != State::kCommitting) || !done_.load(std::memory_order_acquire)) return;
  done_.store(false, std::memory_order_relaxed);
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
  // Both taps are drained every frame, collecting or not, so neither ever overflows.
  refresh_solution();
  SensorSample s;
  const bool fresh = samples_.pop_latest(s);
  if (state_ != State::kCollecting || !fresh) return;
  if ((s.flags & flag::kNoSample) != 0 || s.time_ns == last_sample_ns_) return;  // nothing new
  last_sample_ns_ = s.time_ns;
  if (calibrator_->add(s) != CollectionState::kCollecting) state_ = State::kCollected;
}

}  // namespace strapdown
