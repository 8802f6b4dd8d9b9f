#include "platform/linux/cli/calibrate_can_client.hpp"

#include <array>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <optional>
#include <unistd.h>

#include "components/can_calibration_service/can_calibration_service.hpp"
#include "libraries/can_frames/can_frames.hpp"
#include "platform/linux/cli/commands.hpp"
#include "platform/linux/socketcan_port.hpp"

namespace strapdown::cli {
namespace {

using cal_service::Result;
using cal_service::State;

std::atomic<bool> g_interrupted{false};
void on_interrupt(int) { g_interrupted.store(true); }

double now_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void sleep_s(double s) {
  timespec ts{static_cast<time_t>(s), static_cast<long>((s - static_cast<double>(static_cast<time_t>(s))) * 1e9)};
  nanosleep(&ts, nullptr);
}

struct Answer {
  Result result = Result::kOk;
  cal_service::Status status{};
};

class Client {
 public:
  Client(SocketCanPort& port, const CanCalibrateRequest& r) : port_(port), r_(r) {}

  // One request, its answer (nullopt: none in time).
  std::optional<Answer> ask(std::uint8_t service, std::optional<std::uint8_t> method = std::nullopt) {
    CanFrame f = request(service, method ? can::data_type::kUchar : can::data_type::kNoData);
    if (method) {
      f.data[4] = *method;
      f.dlc = 5;
    }
    const std::optional<CanFrame> in = exchange(f, cal_service::kDataTypeCalStatus);
    if (!in) return std::nullopt;
    Answer a;
    a.result = static_cast<Result>(in->data[3]);
    a.status = cal_service::decode_status(in->data.data());
    return a;
  }

  // A request's header (DLC 4); the caller adds the data.
  CanFrame request(std::uint8_t service, std::uint8_t data_type) {
    CanFrame f;
    f.id = can::kServiceRequestId;
    f.data[0] = static_cast<std::uint8_t>(r_.node_id);
    f.data[1] = data_type;
    f.data[2] = service;
    f.data[3] = message_code_++;
    f.dlc = 4;
    return f;
  }

  // Sends f, returns our node's response of that service and data type (nullopt: none in time).
  std::optional<CanFrame> exchange(const CanFrame& f, std::uint8_t response_type) {
    const std::uint8_t service = f.data[2];
    CanFrame stale;
    while (port_.receive(stale)) {
    }
    if (port_.send(f) != CanSendResult::kOk) return std::nullopt;
    const double deadline = now_s() + r_.answer_timeout_s;
    while (now_s() < deadline) {
      CanFrame in;
      if (!port_.receive(in)) {
        sleep_s(0.002);
        continue;
      }
      if (in.id != can::kServiceResponseId || in.dlc != 8 || in.data[0] != r_.node_id || in.data[2] != service ||
          in.data[1] != response_type) {
        continue;  // another node's answer, an IDS response, ...
      }
      return in;
    }
    return std::nullopt;
  }

 private:
  SocketCanPort& port_;
  const CanCalibrateRequest& r_;
  std::uint8_t message_code_ = 0;
};

void show_progress(const cal_service::Status& st, double elapsed_s, double total_s, bool tty) {
  if (tty) {
    const int width = 30;
    const int filled = static_cast<int>(width * std::min(1.0, st.coverage_pct / 100.0));
    std::printf("\r[%.*s%*s] coverage %3.0f %%, %4u samples, %3.0f / %.0f s, %-10s", filled,
                "##############################", width - filled, "", st.coverage_pct, st.sample_count, elapsed_s,
                total_s, cal_service::state_name(st.state));
  } else {
    std::printf("collecting: coverage %.0f %%, %u samples, %.0f / %.0f s, %s\n", st.coverage_pct, st.sample_count,
                elapsed_s, total_s, cal_service::state_name(st.state));
  }
  std::fflush(stdout);
}

int no_answer(const CanCalibrateRequest& r, const char* what) {
  std::fprintf(stderr,
               "strapdown calibrate: no answer from node %d on %s to %s within %.1f s (is the node running, on "
               "this bus, with this node ID and the CANaerospace profile?)\n",
               r.node_id, r.interface.c_str(), what, r.answer_timeout_s);
  return kExitBadInput;
}

int refused(const char* what, Result result) {
  std::printf("REJECTED: %s: %s (reason %u)\n", what, cal_service::result_text(result), static_cast<unsigned>(result));
  std::fprintf(stderr, "strapdown calibrate: %s refused: %s\n", what, cal_service::result_text(result));
  return kExitRejected;
}

// Polls status until the state leaves `busy`; nullopt on no answer or timeout.
std::optional<Answer> wait_while(Client& c, State busy, double timeout_s) {
  const double deadline = now_s() + timeout_s;
  int misses = 0;
  while (now_s() < deadline) {
    const std::optional<Answer> a = c.ask(cal_service::kStatus);
    if (!a) {
      if (++misses >= 3) return std::nullopt;
      continue;
    }
    misses = 0;
    if (a->status.state != busy) return a;
    sleep_s(0.1);
  }
  return std::nullopt;
}

}  // namespace

int calibrate_over_can(const CanCalibrateRequest& r) {
  SocketCanPort port;
  std::string error;
  static constexpr std::array<std::uint32_t, 1> kResponses{can::kServiceResponseId};
  if (!port.open(r.interface, kResponses, false, error)) {
    std::fprintf(stderr, "strapdown calibrate: %s\n", error.c_str());
    return kExitBadInput;
  }
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  Client c(port, r);
  const bool tty = isatty(STDOUT_FILENO) != 0;

  const std::optional<Answer> started = c.ask(cal_service::kStart, static_cast<std::uint8_t>(r.method));
  if (!started) return no_answer(r, "start");
  if (started->result != Result::kOk) return refused("start", started->result);
  std::printf("node %d: calibration started (%s), collecting for up to %.0f s\n", r.node_id,
              calibration_method_name(r.method), r.duration_s);
  std::fflush(stdout);

  const double t0 = now_s();
  double last_line = -1e9;
  int misses = 0;
  cal_service::Status st = started->status;
  while (now_s() - t0 < r.duration_s && st.state == State::kCollecting) {
    if (g_interrupted.load()) {
      c.ask(cal_service::kAbort);
      std::printf("%sinterrupted: calibration aborted\n", tty ? "\n" : "");
      return kExitRejected;
    }
    sleep_s(0.25);
    const std::optional<Answer> a = c.ask(cal_service::kStatus);
    if (!a) {
      if (++misses >= 3) return no_answer(r, "status");
      continue;
    }
    misses = 0;
    st = a->status;
    const double elapsed = now_s() - t0;
    if (tty || elapsed - last_line >= 2.0) {
      show_progress(st, elapsed, r.duration_s, tty);
      last_line = elapsed;
    }
  }
  if (tty) std::printf("\n");
  if (st.state != State::kCollecting && st.state != State::kCollected) {
    std::fprintf(stderr, "strapdown calibrate: the node left the calibration (state %s)\n",
                 cal_service::state_name(st.state));
    return kExitRejected;
  }

  const std::optional<Answer> finished = c.ask(cal_service::kFinish);
  if (!finished) return no_answer(r, "finish");
  if (finished->result != Result::kOk) return refused("finish", finished->result);
  std::printf("fitting %u samples...\n", finished->status.sample_count);
  std::fflush(stdout);
  const std::optional<Answer> fitted = wait_while(c, State::kFitting, r.work_timeout_s);
  if (!fitted) return no_answer(r, "status while fitting");
  const cal_service::Status& q = fitted->status;
  std::printf("fit: %s, %u samples, coverage %.0f %%, rms residual %.1f mG\n", cal_service::state_name(q.state),
              q.sample_count, q.coverage_pct, q.residual_mG);
  if (q.state != State::kFitted) {
    c.ask(cal_service::kAbort);  // back to idle; the node's calibration is unchanged
    return refused("fit", fitted->result);
  }

  const std::optional<Answer> commit = c.ask(cal_service::kCommit);
  if (!commit) return no_answer(r, "commit");
  if (commit->result != Result::kOk) return refused("commit", commit->result);
  const std::optional<Answer> done = wait_while(c, State::kCommitting, r.work_timeout_s);
  if (!done) return no_answer(r, "status while committing");
  if (done->status.state != State::kCommitted) return refused("commit", done->result);
  std::printf("ACCEPTED: committed to node %d's calibration store; in use from the next frame\n", r.node_id);
  return kExitOk;
}

// The compass swing over CAN: the node's services 100 (method 6), 105, 106, 102-104.
struct CanSwingClient::Impl {
  explicit Impl(const CanSwingRequest& request) : r(request) {
    link.interface = r.interface;
    link.node_id = r.node_id;
    link.answer_timeout_s = r.answer_timeout_s;
    link.work_timeout_s = r.work_timeout_s;
  }
  CanSwingRequest r;
  CanCalibrateRequest link;  // what the request/answer client needs
  SocketCanPort port;
  std::optional<Client> client;
  bool session = false;  // started and neither stored nor aborted

  // The swing word of a 105/106 request (nullopt: no answer in time).
  std::optional<std::pair<Result, cal_service::SwingStatus>> ask_swing(const CanFrame& f) {
    const std::optional<CanFrame> in = client->exchange(f, cal_service::kDataTypeSwingStatus);
    if (!in) return std::nullopt;
    return std::make_pair(static_cast<Result>(in->data[3]), cal_service::decode_swing_status(in->data.data()));
  }
  std::optional<std::pair<Result, cal_service::SwingStatus>> swing_status() {
    return ask_swing(client->request(cal_service::kSwingPoint, can::data_type::kNoData));
  }
};

CanSwingClient::CanSwingClient(const CanSwingRequest& request) : impl_(std::make_unique<Impl>(request)) {}

CanSwingClient::~CanSwingClient() { abort(); }

bool CanSwingClient::open(std::string& error) {
  static constexpr std::array<std::uint32_t, 1> kResponses{can::kServiceResponseId};
  if (!impl_->port.open(impl_->r.interface, kResponses, false, error)) return false;
  impl_->client.emplace(impl_->port, impl_->link);
  return true;
}

int CanSwingClient::start() {
  const std::optional<Answer> a = impl_->client->ask(cal_service::kStart, cal_service::kMethodSwing);
  if (!a) return no_answer(impl_->link, "swing start");
  if (a->result != Result::kOk) return refused("swing start", a->result);
  impl_->session = true;
  return kExitOk;
}

CanSwingPoint CanSwingClient::point(double magnetic_deg, const std::function<bool()>& stop) {
  Impl& m = *impl_;
  CanSwingPoint out;
  const std::optional<std::pair<Result, cal_service::SwingStatus>> before = m.swing_status();
  if (!before) {
    out.why = "no answer from the node to the swing status";
    return out;
  }
  CanFrame f = m.client->request(cal_service::kSwingPoint, can::data_type::kUshort2);
  f.dlc = 8;
  using Request = can::cas::NodeServiceRequest;
  can::encode_signal(Request::kSwingHeading.layout, magnetic_deg, f.data.data(), f.dlc);
  can::encode_signal(Request::kSwingAverageTime.layout, m.r.average_s, f.data.data(), f.dlc);
  const auto asked = m.ask_swing(f);
  if (!asked) {
    out.why = "no answer from the node to the swing point";
    return out;
  }
  if (asked->first != Result::kOk) {
    out.outcome = CanSwingPoint::Outcome::kRefused;
    out.why = cal_service::result_text(asked->first);
    return out;
  }
  // The node averages at rest (and gives up by itself after its rest timeout): wait for it.
  const double deadline = now_s() + cal_service::kSwingRestTimeout_s + m.r.average_s + 10.0;
  int misses = 0;
  while (now_s() < deadline) {
    if (stop()) {
      out.why = "stopped";
      return out;
    }
    sleep_s(0.2);
    const auto st = m.swing_status();
    if (!st) {
      if (++misses >= 3) break;
      continue;
    }
    misses = 0;
    if (st->second.state == State::kSwingMeasuring) continue;
    if (st->second.state == State::kSwing && st->second.points == before->second.points + 1) {
      out.outcome = CanSwingPoint::Outcome::kOk;
      out.indicated_deg = st->second.indicated_deg;
      out.spread_deg = st->second.spread_deg;
      return out;
    }
    out.outcome = CanSwingPoint::Outcome::kRefused;
    char why[300];
    std::snprintf(why, sizeof why, "not at rest for %.1f s within the node's %.0f s (moving or in flight): %s", m.r.average_s,
                  cal_service::kSwingRestTimeout_s, cal_service::result_text(st->first));
    out.why = st->second.state == State::kSwing ? why : std::string("the node left the swing (state ") +
                                                            cal_service::state_name(st->second.state) + ")";
    return out;
  }
  out.why = "no answer from the node while it averaged the point";
  return out;
}

bool CanSwingClient::drop_last() {
  const auto a = impl_->ask_swing(impl_->client->request(cal_service::kSwingDropLast, can::data_type::kNoData));
  return a && a->first == Result::kOk;
}

int CanSwingClient::store() {
  Impl& m = *impl_;
  const std::optional<Answer> finished = m.client->ask(cal_service::kFinish);
  if (!finished) return no_answer(m.link, "swing finish");
  if (finished->result != Result::kOk) return refused("swing finish", finished->result);
  const std::optional<Answer> fitted = wait_while(*m.client, State::kFitting, m.r.work_timeout_s);
  if (!fitted) return no_answer(m.link, "status while fitting the swing");
  if (fitted->status.state != State::kFitted) return refused("swing fit", fitted->result);
  const std::optional<Answer> commit = m.client->ask(cal_service::kCommit);
  if (!commit) return no_answer(m.link, "swing commit");
  if (commit->result != Result::kOk) return refused("swing commit", commit->result);
  const std::optional<Answer> done = wait_while(*m.client, State::kCommitting, m.r.work_timeout_s);
  if (!done) return no_answer(m.link, "status while committing the swing");
  if (done->status.state != State::kCommitted) return refused("swing commit", done->result);
  m.session = false;
  std::printf("ACCEPTED: deviation coefficients committed to node %d's calibration store; in use from the next frame\n",
              m.r.node_id);
  return kExitOk;
}

void CanSwingClient::abort() {
  if (!impl_ || !impl_->session || !impl_->client) return;
  impl_->session = false;
  impl_->client->ask(cal_service::kAbort);  // the node's calibration is unchanged
}

}  // namespace strapdown::cli
