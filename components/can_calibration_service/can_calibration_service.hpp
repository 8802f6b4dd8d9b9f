// can_calibration_service: calibration over CAN, as user-defined CANaerospace node services on
// channel 0 (request 128, response 129), addressed to our node ID (broadcast requests are
// counted as malformed and never answered: one stray frame must not start every compass).
//
//   100 start  [node, UCHAR, 100, mc, method]  DLC 5   method 1 planar, 2 ellipsoid, 3 level, 5 alignment
//   101 status [node, NODATA, 101, mc]          DLC 4
//   102 finish [node, NODATA, 102, mc]          DLC 4   runs the fit (worker thread)
//   103 commit [node, NODATA, 103, mc]          DLC 4   writes the store file (worker thread)
//   104 abort  [node, NODATA, 104, mc]          DLC 4
// The compass swing (after start with method 6; libraries/compass_swing):
//   105 swing point [node, USHORT2, 105, mc, heading x0.01 deg, average x0.1 s]  DLC 8
//       the aircraft stands on this rose line: average the compass heading at rest, store the point
//   105 swing status [node, NODATA, 105, mc]    DLC 4   the swing word only (the last point)
//   106 drop last    [node, NODATA, 106, mc]    DLC 4   forget the last point (a "redo")
//   then 102 finish fits the A-E coefficients (>= 8 points), 103 commit stores them.
// Responses to 105/106: [node, SWINGSTATUS (101), service, result, swing word], DLC 8: state 4
// bits, points 6 bits, the last point's indicated heading 16 bits x 0.01 deg and its spread 6
// bits x 0.05 deg. The heading averaged is attitude_heading's BEFORE the stored deviation (a tap):
// a re-swing measures the compass itself, not the residual of the last swing.
// Every other response: [node, CALSTATUS (100), service, result, status word], DLC 8. result 0 = done,
// else the reason (CalResult); the status word is the state after the request (so a rejected
// request visibly changed nothing): state 4 bits, coverage % 7 bits, sample count 10 bits,
// rms residual 11 bits x 0.1 mG (the layout is the DBC's, dbc/strapdown-canaerospace.dbc).
// The status response's result is 0, or -- in state rejected/failed -- why the fit or the
// commit failed.
//
// State machine (anything else: result out-of-sequence or busy, no state change):
//   idle|fitted|rejected|committed|failed --start (at rest)--> collecting
//   collecting --buffer full / no new orientation for timeout--> collected
//   collecting|collected --finish--> fitting --worker--> fitted | rejected
//   fitted --commit--> committing --worker--> committed | failed
//   collecting|collected|fitted|rejected|failed --abort--> idle
//   idle|fitted|rejected|committed|failed --start 6 (at rest, a stored calibration)--> swing
//   swing --point (at rest)--> swing measuring --averaged at rest--> swing (one more point)
//                                               --no rest for 60 s--> swing (refused: not at rest)
//   swing --drop last--> swing;  swing --finish (>= 8 points)--> fitting --worker--> fitted | rejected
//   swing|swing measuring --abort--> idle
// Start is accepted only at rest: attitude valid, no accel/turn gate or hold-off, no sensor
// fault, | |a| - 1 g | within the accel gate's threshold and |heading rate| below the turn
// gate's (so a calibration never starts in flight from a stray frame).
//
// Inputs, all through interfaces/: the published solution (rest check, the model's field
// strength) and every raw sample arrive on tap queues the topology wires (output_publisher and
// sensor_acquisition push them; this service drains both every frame), and the calibration store
// is reached through CalibrationCommitPort.
//
// Real time: run() (a task of the cyclic executive) offers the newest raw sample to the
// Calibrator (bounded, no allocation) and polls the worker; the fit and the store commit (file
// write + fsync) run on a worker thread started in the constructor (start-up), never in the loop.
// The committed table reaches the pipeline through the store's swap between frames.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "interfaces/calibration_record.hpp"
#include "interfaces/can_consumers.hpp"
#include "interfaces/messages.hpp"
#include "interfaces/queues.hpp"
#include "interfaces/runnable.hpp"
#include "libraries/calibrator/calibrator.hpp"
#include "libraries/compass_swing/compass_swing.hpp"
#include "libraries/motion_gates/motion_gates.hpp"
#include "libraries/node_config/node_config.hpp"
#include "libraries/can_frames/can_frames.hpp"

namespace strapdown {

namespace cal_service {
// Service codes and the user-defined data type of the responses, as the DBC names them.
using ServiceCodes = can::cas::NodeServiceRequest::ServiceCodeValues;
inline constexpr std::uint8_t kStart = ServiceCodes::kCalStart, kStatus = ServiceCodes::kCalStatus,
                              kFinish = ServiceCodes::kCalFinish, kCommit = ServiceCodes::kCalCommit,
                              kAbort = ServiceCodes::kCalAbort, kSwingPoint = ServiceCodes::kSwingPoint,
                              kSwingDropLast = ServiceCodes::kSwingDropLast;
inline constexpr std::uint8_t kDataTypeCalStatus = can::cas::NodeServiceResponse::DataTypeValues::kCalstatus;
inline constexpr std::uint8_t kDataTypeSwingStatus = can::cas::NodeServiceResponse::DataTypeValues::kSwingstatus;
// The start method of a compass swing (the calibration methods are 1-5).
inline constexpr std::uint8_t kMethodSwing = can::cas::NodeServiceRequest::CalMethodValues::kSwing;
// The fewest points a swing over CAN fits: the smaller rose of `strapdown swing` (every 45 deg).
inline constexpr std::size_t kMinSwingPoints = 8;
// A swing point not at rest for this long (from its request) is refused: the aircraft is moving.
inline constexpr double kSwingRestTimeout_s = 60.0;

enum class State : std::uint8_t {
  kIdle = 0, kCollecting = 1, kCollected = 2, kFitting = 3, kFitted = 4, kRejected = 5,
  kCommitting = 6, kCommitted = 7, kFailed = 8, kSwing = 9, kSwingMeasuring = 10,
};
enum class Result : std::uint8_t {
  kOk = 0, kNotAtRest = 1, kOutOfSequence = 2, kBusy = 3, kMalformed = 4, kUnknownMethod = 5,
  kTooFewSamples = 6, kLowCoverage = 7, kHighResidual = 8, kFitRejected = 9, kCommitFailed = 10,
  kNoStore = 11, kTooFewSwingPoints = 12, kSwingFitRejected = 13, kNotCalibrated = 14,
};
const char* state_name(State s);
const char* result_text(Result r);
// The result code for a rejected fit: the calibrator's reason, one to one.
Result result_for(FitRejection rejection);

struct Status {
  State state = State::kIdle;
  double coverage_pct = 0.0;     // 0-100
  std::uint32_t sample_count = 0;  // 0-1023
  double residual_mG = 0.0;      // 0-204.7, rms of the last fit
};
// The status word in a frame's data (bytes 4-7; the layouts are frame-relative, the DBC's).
void encode_status(const Status& status, std::uint8_t* frame_data);
Status decode_status(const std::uint8_t* frame_data);

// The swing word of a 105/106 response (bytes 4-7; the DBC's SwingState ... SwingSpread).
struct SwingStatus {
  State state = State::kIdle;
  std::uint32_t points = 0;     // 0-36
  double indicated_deg = 0.0;   // the last stored point's averaged heading, 0.01 deg (as stored)
  double spread_deg = 0.0;      // its rms about the mean, saturating at 3.15
};
void encode_swing_status(const SwingStatus& status, std::uint8_t* frame_data);
SwingStatus decode_swing_status(const std::uint8_t* frame_data);
}  // namespace cal_service

class CanCalibrationService final : public NodeServiceExtension, public Runnable {
 public:
  // solutions, samples, headings: the taps (owned by the topology, live as long as the node).
  // store: null -> commit answers kNoStore.
  // Its config: [monitor]'s gate thresholds (the rest check) and [attitude]'s tilt sensor kind.
  CanCalibrationService(const MonitorConfig& monitor, const AttitudeConfig& attitude, std::uint8_t node_id,
                        PublishedSolutionTapQueue& solutions, RawSampleTapQueue& samples,
                        CompassHeadingTapQueue& headings, CalibrationCommitPort* store);
  ~CanCalibrationService() override;
  CanCalibrationService(const CanCalibrationService&) = delete;
  CanCalibrationService& operator=(const CanCalibrationService&) = delete;

  bool handle_service(const CanFrame& request, CanFrame& response, bool& malformed) override;
  void run(const FrameContext& frame) override;

  cal_service::State state() const { return state_; }
  cal_service::Status status() const;
  cal_service::Result last_failure() const { return failure_; }
  const FitResult& fit_result() const { return fit_; }  // meaningful in fitted/rejected and after
  cal_service::SwingStatus swing_status() const;
  const CompassSwing& swing_points() const { return swing_; }
  const SwingFit& swing_fit() const { return swing_fit_; }  // a swing's, in fitted/rejected and after
  bool at_rest() const;
  struct Counters {
    std::uint32_t requests = 0;  // calibration service requests (100-106) handled
    std::uint32_t refused = 0;   // answered with a non-zero result
  };
  const Counters& counters() const { return counters_; }

 private:
  enum Job : int { kNoJob = 0, kFitJob = 1, kCommitJob = 2, kStopJob = 3 };
  void worker_main();
  void post(Job job);
  cal_service::Result start(std::uint8_t method);
  cal_service::Result start_swing();
  cal_service::Result swing_point(const CanFrame& request);
  // One frame of a swing point's averaging (state swing measuring).
  void measure_swing_point();
  void poll_worker();
  // Drains the solution tap into solution_ (the newest published solution).
  void refresh_solution();

  PublishedSolutionTapQueue& solutions_;
  RawSampleTapQueue& samples_;
  CalibrationCommitPort* store_;
  AttitudeSolution solution_{};  // the newest published solution (default: not valid, not at rest)
  std::uint8_t node_id_;
  MotionGates gates_;
  bool two_axis_tilt_;
  CalibratorOptions options_{};
  std::unique_ptr<Calibrator> calibrator_;  // ~60 kB, made once at start-up
  TimeNs last_sample_ns_ = -1;
  cal_service::State state_ = cal_service::State::kIdle;
  cal_service::Result failure_ = cal_service::Result::kOk;
  Counters counters_{};

  // The compass swing: the session, its points, and the point being averaged (loop side only).
  CompassHeadingTapQueue& headings_;
  bool swinging_ = false;          // the session (start method 6) until the next start or abort
  CompassSwing swing_;
  double point_heading_deg_ = 0.0;  // the rose line of the point being averaged
  double point_average_s_ = 0.0;
  TimeNs point_start_ns_ = -1;      // first heading seen since the request
  TimeNs rest_start_ns_ = 0;
  TimeNs last_heading_ns_ = -1;
  std::uint32_t rest_count_ = 0;    // headings in the current rest window
  double rest_reference_deg_ = 0.0; // the window's first heading; sums are of the change from it
  double rest_sum_deg_ = 0.0;
  double rest_sum_sq_deg2_ = 0.0;
  double last_spread_deg_ = 0.0;

  // Shared with the worker: the loop posts a job only when none is running (states fitting /
  // committing), and reads fit_/commit_ only after done_ (acquire).
  std::atomic<int> job_{kNoJob};
  std::atomic<bool> done_{false};
  FitResult fit_{};
  CommitResult commit_ = CommitResult::kOk;
  SwingFit swing_fit_{};
  std::thread worker_;
};

}  // namespace strapdown
