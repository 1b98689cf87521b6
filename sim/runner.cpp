/**
 * @file runner.cpp
 * @brief The simulation loop (see runner.hpp), the virtual-time and the
 * SocketCAN bus links, the outcome and its summary.
 */
#include "sim/runner.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "can_protocol/bus_log.hpp"
#include "can_protocol/icd.hpp"
#include "firmware/engine/virtual_plc.hpp"
#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"
#include "sim/admittance.hpp"
#include "sim/brake.hpp"
#include "sim/drive.hpp"
#include "sim/plant_checks.hpp"
#include "sim/plant_kinematics.hpp"

namespace sim {
namespace {

constexpr std::uint64_t kVirtualStartUs = 1000000U;  ///< virtual time of cycle 0
constexpr std::uint64_t kRealtimeLeadUs = 20000U;    ///< first release after start-up
constexpr double kTailMax_s = 1.0;                   ///< after the last phase, at most this long
constexpr double kMaxRun_s = 4000.0;            ///< no scenario runs longer (1 h: availability)
constexpr double kWaitForTorque_s = 1.0;        ///< a motion phase waits this long for torque
constexpr double kHoldDecelShare = 0.5;         ///< hold: brake the arm at this share of eq. (2)
constexpr std::uint32_t kRing = 256U;           ///< cycles remembered (the counter's period)
constexpr std::uint32_t kFrameSpacingUs = 10U;  ///< between the frames a cycle sends
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Candidates for a trip's cause, in the voter's order (firmware/voter/voter.cpp).
enum Cause : std::size_t {
  kCauseEstop = 0U,
  kCauseInputs,
  kCauseTcp,
  kCauseJvel,
  kCauseJacc,
  kCauseDist,
  kCauseRelVel,
  kCauseCount
};
constexpr std::array<const char*, kCauseCount> kCauseNames{
    "estop",        "inputs",           "tcp_speed", "joint_velocity", "joint_acceleration",
    "min_distance", "approach_velocity"};

// ------------------------------------------------------------------ bus links

/// The field bus as the simulator uses it, in virtual or in real time.
class BusLink {
 public:
  BusLink() = default;
  BusLink(const BusLink&) = delete;
  BusLink& operator=(const BusLink&) = delete;
  BusLink(BusLink&&) = delete;
  BusLink& operator=(BusLink&&) = delete;
  virtual ~BusLink() = default;
  /// Set up; @return false with @p error.
  virtual bool open(std::string& error) = 0;
  /// Time of cycle 0.
  [[nodiscard]] virtual std::uint64_t start_us() const = 0;
  /// Get to the release of the next cycle, planned at @p planned_us; its actual time in @p t_us.
  virtual bool wait_cycle(std::uint64_t planned_us, std::uint64_t& t_us) = 0;
  /// One frame received so far; false when none is left.
  virtual bool receive(hal::RxFrame& out) = 0;
  /// Send @p f (at @p at_us in virtual time; now in real time).
  virtual bool send(const hal::CanFrame& f, std::uint64_t at_us) = 0;
  /// Timestamp for the bus log of a frame sent at @p at_us.
  [[nodiscard]] virtual std::uint64_t log_sent_us(std::uint64_t at_us) const = 0;
  /// Timestamp for the bus log of a received frame.
  [[nodiscard]] virtual std::uint64_t log_received_us(const hal::RxFrame& rx) const = 0;
  /// Cycles the timer could not release on time (real time only).
  [[nodiscard]] virtual std::uint32_t missed() const { return 0U; }
};

const hal::CanFilter kStoFilters[] = {{canp::kStoCobId, 0x7FFU},
                                      {canp::inverted_cob_id(canp::kStoCobId), 0x7FFU}};

/// Both channels in-process on a virtual bus (plc::VirtualPlc), virtual time.
class FastLink final : public BusLink {
 public:
  FastLink(const plc::CellConfig& cell, std::uint32_t latency_us)
      : cell_{cell}, latency_us_{latency_us} {}
  bool open(std::string& error) override {
    plc_ = std::make_unique<plc::VirtualPlc>();
    const hal::Expected<void, plc::StartRefusal> up =
        plc_->init(cell_, nullptr, nullptr, latency_us_, kVirtualStartUs);
    if (!up) {
      std::array<char, plc::kRefusalTextCapacity> why{};
      plc::describe(up.error(), why);
      error = std::string{"the PLC refuses the cell: "} + why.data();
      return false;
    }
    port_ = plc_->field_bus().attach();
    if (port_ == nullptr || port_->set_filters(kStoFilters, 2U) != hal::CanStatus::kOk) {
      error = "cannot attach the drives to the virtual field bus";
      return false;
    }
    return true;
  }
  [[nodiscard]] std::uint64_t start_us() const override { return kVirtualStartUs; }
  bool wait_cycle(std::uint64_t planned_us, std::uint64_t& t_us) override {
    plc_->run_until(planned_us);
    t_us = planned_us;
    return true;
  }
  bool receive(hal::RxFrame& out) override {
    return port_->receive(out, 0U) == hal::CanStatus::kOk;
  }
  bool send(const hal::CanFrame& f, std::uint64_t at_us) override { return plc_->inject(f, at_us); }
  [[nodiscard]] std::uint64_t log_sent_us(std::uint64_t at_us) const override { return at_us; }
  [[nodiscard]] std::uint64_t log_received_us(const hal::RxFrame& rx) const override {
    return rx.rx_time_us;
  }

 private:
  const plc::CellConfig& cell_;
  std::uint32_t latency_us_;
  std::unique_ptr<plc::VirtualPlc> plc_;
  hal::VirtualPort* port_{nullptr};
};

/// SocketCAN and CLOCK_MONOTONIC: against the PLC processes.
class RealLink final : public BusLink {
 public:
  RealLink(std::string iface, std::uint32_t period_us)
      : iface_{std::move(iface)}, period_us_{period_us} {}
  bool open(std::string& error) override {
    const hal::CanStatus s = port_.open(iface_.c_str());
    if (s != hal::CanStatus::kOk) {
      error = "cannot open the field-bus interface " + iface_ + ": " + hal::can_status_name(s);
      return false;
    }
    if (port_.set_filters(kStoFilters, 2U) != hal::CanStatus::kOk) {
      error = "cannot set the STO filters on " + iface_;
      return false;
    }
    start_us_ = clock_.now_us() + kRealtimeLeadUs;
    timer_.start(start_us_, period_us_);
    return true;
  }
  [[nodiscard]] std::uint64_t start_us() const override { return start_us_; }
  bool wait_cycle(std::uint64_t /*planned_us*/, std::uint64_t& t_us) override {
    // A release the timer had to skip is not lost: its cycle runs at once,
    // late, with its own sample time (the drives' data stay consistent).
    if (backlog_ == 0U) {
      const hal::TimerTick tick = timer_.wait_next();
      if (!tick.ok) {
        return false;
      }
      missed_ += tick.missed;
      backlog_ = tick.missed + 1U;
      last_deadline_us_ = tick.deadline_us;
    }
    --backlog_;
    t_us = last_deadline_us_ - static_cast<std::uint64_t>(backlog_) * period_us_;
    return true;
  }
  bool receive(hal::RxFrame& out) override { return port_.receive(out, 0U) == hal::CanStatus::kOk; }
  bool send(const hal::CanFrame& f, std::uint64_t /*at_us*/) override {
    return port_.send(f) == hal::CanStatus::kOk;
  }
  [[nodiscard]] std::uint64_t log_sent_us(std::uint64_t /*at_us*/) const override {
    return hal::epoch_now_us();
  }
  [[nodiscard]] std::uint64_t log_received_us(const hal::RxFrame& rx) const override {
    return rx.rx_epoch_us;
  }
  [[nodiscard]] std::uint32_t missed() const override { return missed_; }

 private:
  std::string iface_;
  std::uint32_t period_us_;
  hal::SocketCanPort port_;
  hal::MonotonicClock clock_;
  hal::LinuxPeriodicTimer timer_;
  std::uint64_t start_us_{0U};
  std::uint32_t missed_{0U};
  std::uint32_t backlog_{0U};  ///< cycles still to run for the last release
  std::uint64_t last_deadline_us_{0U};
};

// ------------------------------------------------------------------ helpers

double move_toward(double from, double to, double step) {
  if (to > from) {
    return std::min(to, from + step);
  }
  return std::max(to, from - step);
}

std::int32_t to_urad(double q_rad) {
  const double v = std::round(q_rad * 1e6);
  return static_cast<std::int32_t>(
      std::clamp(v, static_cast<double>(INT32_MIN), static_cast<double>(INT32_MAX)));
}

std::int16_t to_mrad_s(double qd_rad_s) {
  const double v = std::round(qd_rad_s * 1e3);
  return static_cast<std::int16_t>(
      std::clamp(v, static_cast<double>(INT16_MIN), static_cast<double>(INT16_MAX)));
}

/// Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivative.
void min_jerk(double tau, double& s, double& ds) {
  const double t = std::clamp(tau, 0.0, 1.0);
  s = t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
  ds = 30.0 * t * t * (1.0 - t) * (1.0 - t);
}

/// The STO pair's state bytes (ICD SRDO 1, byte 1) the simulator reads.
constexpr std::uint8_t kRun = canp::state_byte(canp::PlcState::kRun);
constexpr std::uint8_t kTripped = canp::state_byte(canp::PlcState::kTripped);
constexpr std::uint8_t kFault = canp::state_byte(canp::PlcState::kFault);
constexpr std::uint8_t kStartup = canp::state_byte(canp::PlcState::kStartup);

const char* state_label(std::uint8_t s) {
  switch (s) {
    case kRun:
      return "run";
    case kTripped:
      return "tripped";
    case kFault:
      return "fault";
    case kStartup:
      return "startup";
    default:
      return "invalid";
  }
}

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string{} : path.substr(0U, slash + 1U);
}

// ------------------------------------------------------------------ the simulation

/// What the simulator remembers of one cycle (a ring of kRing cycles).
struct CycleInfo {
  bool valid{false};
  std::uint32_t cycle{0U};
  double t_s{0.0};
  std::array<bool, kCauseCount> failed{};
  std::array<double, kCauseCount> value{};
  std::array<double, kCauseCount> bound{};
  canp::Enabling enabling{canp::Enabling::kEnabled};
};

/// The state of the phase that runs.
struct PhaseRun {
  std::size_t index{0U};
  double start_s{0.0};
  bool started{false};  ///< its motion has begun (first cycle with torque)
  double motion_start_s{0.0};
  bool done{false};
  StrokePath path;
  Joints prof_v{};
  Joints prof_a{};
  Joints move_from{};
  Joints move_to{};
  double move_s{0.0};
  bool approached{false};  ///< playback: at the program's start
  ProgramPlayer player;
};

class Simulation {
 public:
  Simulation(const plc::CellConfig& cell, const Scenario& sc, const RunOptions& opt, BusLink& link,
             std::string iface)
      : cell_{cell}, sc_{sc}, opt_{opt}, link_{link}, iface_{std::move(iface)} {}

  RunResult run();

 private:
  bool set_up(std::string& error);
  void take_frames();
  void on_sto_pair(const StoSeen& pair);
  void step_plant(std::uint64_t t0_us, std::uint64_t t1_us, const TorqueChanges& ch);
  void advance_phases(double t_s, bool went_off);
  void begin_phase(std::size_t index, double t_s);
  [[nodiscard]] const Phase& phase() const { return sc_.phases[run_.index]; }
  [[nodiscard]] bool in_tail() const { return run_.index >= sc_.phases.size(); }
  void send_cycle(std::uint64_t t_us, const canp::HandleSample& h,
                  const std::array<canp::EncoderSample, kJoints>& enc);
  void evaluate(double t_s, const std::array<canp::EncoderSample, kJoints>& enc,
                canp::Enabling enabling, bool estop_healthy);
  void command(double t_s);
  void hold_command();
  [[nodiscard]] Joints move_time_scaled(const Joints& from, const Joints& to, double fraction,
                                        double& duration_s) const;
  void attribute_trip(std::uint32_t trip_cycle);
  void write_row(double t_s, const CheckValues& v);
  void log_frame(const hal::CanFrame& f, std::uint64_t log_us);

  const plc::CellConfig& cell_;
  const Scenario& sc_;
  const RunOptions& opt_;
  BusLink& link_;
  std::string iface_;
  RunResult out_{};

  PlantKinematics kin_;
  SimLimits limits_{};
  Brakes brakes_;
  StoDrive drive_;
  AdmittanceController adm_;
  double period_s_{0.0};
  std::uint64_t period_us_{0U};
  std::uint64_t t0_us_{0U};

  // The plant.
  Joints q_{};
  Joints qd_{};
  Joints qd_cmd_{};
  bool direct_{false};  ///< the command sets the state (position-controlled motion)
  Joints q_direct_{};
  bool torque_{false};

  // Phases.
  PhaseRun run_{};
  double tail_start_s_{0.0};
  canp::Enabling last_enabling_{canp::Enabling::kEnabled};
  bool last_estop_healthy_{true};
  Program file_program_{};
  const Program* playing_{nullptr};

  // Samples and what was seen.
  std::uint32_t cycle_{0U};
  std::uint8_t counter_{0U};
  bool have_prev_sample_{false};
  std::array<canp::EncoderSample, kJoints> prev_sample_{};
  std::array<std::uint32_t, kRing> cycle_of_counter_{};
  std::array<bool, kRing> counter_sent_{};
  std::array<CycleInfo, kRing> ring_{};
  std::uint32_t accepted_seen_{0U};
  std::uint8_t prev_state_{kStartup};
  std::uint8_t prev_command_{canp::kSafeTorqueOff};
  std::uint32_t segment_start_cycle_{0U};
  bool event_pending_stop_{false};  ///< waiting for standstill after the first trip / torque off
  double event_time_s_{0.0};
  bool first_event_seen_{false};
  bool min_max_init_{false};

  struct FileCloser {
    void operator()(std::FILE* f) const { (void)std::fclose(f); }
  };
  std::unique_ptr<std::FILE, FileCloser> csv_{};
  canp::LogWriter log_;
  bool log_open_{false};
  bool log_ok_{true};
};

bool Simulation::set_up(std::string& error) {
  if (!kin_.init(cell_.robot)) {
    error = "the cell's DH table is not usable";
    return false;
  }
  limits_ = derive_limits(cell_, kin_);
  for (std::size_t k = 0U; k < kJoints; ++k) {
    if (!(limits_.qdot_ub_rad_s[k] > 0.0) || !(limits_.qddot_ub_rad_s2[k] > 0.0)) {
      error = "a derived bound is not positive";
      return false;
    }
    if (!(sc_.start_q_rad[k] >= cell_.robot.q_min_rad[k] &&
          sc_.start_q_rad[k] <= cell_.robot.q_max_rad[k])) {
      error = sc_.source + ": start_q_deg[" + std::to_string(k) + "] is outside the joint range";
      return false;
    }
  }
  period_us_ = cell_.cycle.period_us;
  period_s_ = static_cast<double>(period_us_) * 1e-6;
  brakes_.configure(default_brake_params(cell_.robot, sc_.brake_delay_s, sc_.brake_ramp_s,
                                         sc_.brake_cap_qddot_max),
                    cell_.robot);
  adm_.configure(sc_.admittance, cell_.robot);
  // A playback of a file: read it now, a missing file is bad input.
  for (const Phase& p : sc_.phases) {
    if (p.kind == PhaseKind::kPlayback && p.program != "taught") {
      if (p.program.empty()) {
        error = sc_.source + ": a playback phase names no program";
        return false;
      }
      const std::string path =
          p.program.front() == '/' ? p.program : folder_of(sc_.source) + p.program;
      if (!read_program_csv(path, file_program_, error)) {
        return false;
      }
      if (file_program_.samples.empty()) {
        error = path + ": the program has no cycles";
        return false;
      }
      if (file_program_.period_us != 0U && file_program_.period_us != period_us_) {
        error = path + ": recorded at another cycle period than the cell's";
        return false;
      }
    }
  }
  if (!opt_.csv_path.empty()) {
    csv_.reset(std::fopen(opt_.csv_path.c_str(), "w"));
    if (!csv_) {
      error = opt_.csv_path + ": cannot be written";
      return false;
    }
    (void)std::fprintf(csv_.get(), "time_s,counter");
    for (std::size_t k = 1U; k <= kJoints; ++k) {
      (void)std::fprintf(csv_.get(), ",q%zu_rad", k);
    }
    for (std::size_t k = 1U; k <= kJoints; ++k) {
      (void)std::fprintf(csv_.get(), ",qd%zu_rad_s", k);
    }
    (void)std::fprintf(csv_.get(),
                       ",tcp_speed_m_s,min_distance_m,max_approach_m_s,torque,sto_state\n");
  }
  if (!opt_.record_path.empty()) {
    if (!log_.open(opt_.record_path.c_str())) {
      error = opt_.record_path + ": cannot be written";
      return false;
    }
    log_open_ = true;
  }
  if (!link_.open(error)) {
    return false;
  }
  t0_us_ = link_.start_us();
  if (!drive_.configure(cell_.cycle.srvt_us, cell_.cycle.sct_us, t0_us_)) {
    error = "the drives refuse the cell's SRVT / SCT";
    return false;
  }
  q_ = sc_.start_q_rad;
  qd_ = Joints{};
  qd_cmd_ = Joints{};
  brakes_.torque_off(0.0, qd_);  // powered up with torque off: the brakes hold the arm
  out_.taught.period_us = static_cast<std::uint32_t>(period_us_);
  return true;
}

void Simulation::log_frame(const hal::CanFrame& f, std::uint64_t log_us) {
  if (!log_open_ || !log_ok_) {
    return;
  }
  canp::LogRecord rec;
  rec.seconds = log_us / 1000000U;
  rec.nanoseconds = static_cast<std::uint32_t>((log_us % 1000000U) * 1000U);
  const std::size_t n = std::min(iface_.size(), canp::kMaxInterfaceChars);
  std::copy_n(iface_.begin(), n, rec.iface.begin());
  rec.iface[n] = '\0';
  rec.frame = f;
  log_ok_ = log_.write(rec);
}

void Simulation::take_frames() {
  hal::RxFrame rx;
  for (std::size_t n = 0U; n < 4096U && link_.receive(rx); ++n) {
    if ((rx.frame.flags & hal::kFlagError) != 0U) {
      continue;
    }
    log_frame(rx.frame, link_.log_received_us(rx));
    drive_.on_frame(rx.frame, rx.rx_time_us);
    if (drive_.stats().accepted != accepted_seen_) {
      accepted_seen_ = drive_.stats().accepted;
      on_sto_pair(drive_.last_pair());
    }
  }
}

void Simulation::on_sto_pair(const StoSeen& pair) {
  Observed& o = out_.observed;
  const canp::StoSample& s = pair.sample;
  const std::uint32_t cycle =
      counter_sent_[s.counter] ? cycle_of_counter_[s.counter] : cycle_;  // decided on that cycle
  const CycleInfo& info = ring_[cycle % kRing];
  const double t_s = info.valid && info.cycle == cycle ? info.t_s : 0.0;
  if (s.command == canp::kTorquePermitted) {
    o.torque_released = true;
    if (o.tripped && s.state == kRun) {
      o.resumed = true;
    }
  }
  if (s.state == kRun && prev_state_ != kRun) {
    segment_start_cycle_ = cycle;  // torque released (or about to be): a new run segment
  }
  if (prev_state_ == kRun && (s.state == kTripped || s.state == kFault)) {
    if (!o.tripped) {
      o.tripped = true;
      o.trip_cycle = cycle;
      o.trip_counter = s.counter;
      o.trip_state = s.state;
      o.trip_time_s = t_s;
      attribute_trip(cycle);
      if (!first_event_seen_) {
        first_event_seen_ = true;
        event_pending_stop_ = true;
        event_time_s_ = t_s;
      }
    } else if (o.resumed) {
      o.second_trip = true;
    }
  }
  if (s.state == kRun && prev_state_ == kRun && prev_command_ == canp::kTorquePermitted &&
      s.command != canp::kTorquePermitted && !o.torque_off_without_trip && !o.tripped) {
    o.torque_off_without_trip = true;
    o.off_cycle = cycle;
    o.off_time_s = t_s;
    o.off_check = info.valid && info.cycle == cycle && info.enabling != canp::Enabling::kEnabled
                      ? "enabling"
                      : "unknown";
    if (!first_event_seen_) {
      first_event_seen_ = true;
      event_pending_stop_ = true;
      event_time_s_ = t_s;
    }
  }
  prev_state_ = s.state;
  prev_command_ = s.command;
}

void Simulation::attribute_trip(std::uint32_t trip_cycle) {
  Observed& o = out_.observed;
  o.trip_check = "unknown";
  o.trip_value = kNaN;
  o.trip_bound = kNaN;
  const std::uint32_t from =
      std::max(segment_start_cycle_, trip_cycle >= kRing - 1U ? trip_cycle - (kRing - 1U) : 0U);
  for (std::uint32_t c = from; c <= trip_cycle; ++c) {
    const CycleInfo& info = ring_[c % kRing];
    if (!info.valid || info.cycle != c) {
      continue;
    }
    for (std::size_t cause = 0U; cause < kCauseCount; ++cause) {
      if (info.failed[cause]) {
        o.trip_check = kCauseNames[cause];
        o.check_first_cycle = c;
        const CycleInfo& at_trip = ring_[trip_cycle % kRing];
        o.trip_value = at_trip.value[cause];
        o.trip_bound = at_trip.bound[cause];
        return;
      }
    }
  }
}

void Simulation::step_plant(std::uint64_t t0_us, std::uint64_t t1_us, const TorqueChanges& ch) {
  const double t0 = static_cast<double>(t0_us - t0_us_) * 1e-6;
  const double t1 = static_cast<double>(t1_us - t0_us_) * 1e-6;
  if (torque_) {
    const bool off_inside = ch.went_off && ch.first_off_us > t0_us && ch.first_off_us <= t1_us;
    if (!off_inside) {
      if (direct_) {
        q_ = q_direct_;
        qd_ = qd_cmd_;
      } else {
        for (std::size_t k = 0U; k < kJoints; ++k) {
          q_[k] += 0.5 * period_s_ * (qd_[k] + qd_cmd_[k]);  // constant acceleration over T
          qd_[k] = qd_cmd_[k];
          if (q_[k] > cell_.robot.q_max_rad[k] || q_[k] < cell_.robot.q_min_rad[k]) {
            q_[k] = std::clamp(q_[k], cell_.robot.q_min_rad[k], cell_.robot.q_max_rad[k]);
            qd_[k] = 0.0;  // at the limit: clamped, the velocity zeroed
          }
        }
      }
    } else {
      // As commanded until torque went off, then coasting and braking.
      const double t_off = static_cast<double>(ch.first_off_us - t0_us_) * 1e-6;
      const double dt = t_off - t0;
      for (std::size_t k = 0U; k < kJoints; ++k) {
        const double a = (qd_cmd_[k] - qd_[k]) / period_s_;
        const double v_off = qd_[k] + a * dt;
        q_[k] += 0.5 * dt * (qd_[k] + v_off);
        qd_[k] = v_off;
      }
      brakes_.torque_off(t_off, qd_);
      brakes_.advance(q_, qd_, t_off, t1);
      torque_ = false;
    }
  } else {
    brakes_.advance(q_, qd_, t0, t1);
  }
  direct_ = false;
}

Joints Simulation::move_time_scaled(const Joints& from, const Joints& to, double fraction,
                                    double& duration_s) const {
  // Minimum jerk: peak velocity 1.875 d / T, peak acceleration 5.774 d / T^2.
  double t = period_s_;
  for (std::size_t k = 0U; k < kJoints; ++k) {
    const double d = std::fabs(to[k] - from[k]);
    t = std::max(t, 1.875 * d / (fraction * limits_.qdot_ub_rad_s[k]));
    t = std::max(t, std::sqrt(5.774 * d / (fraction * limits_.qddot_ub_rad_s2[k])));
  }
  // And the TCP no faster than fraction * tcp_speed_max along the way.
  double peak = 0.0;
  for (int i = 1; i < 50; ++i) {
    double s = 0.0;
    double ds = 0.0;
    min_jerk(static_cast<double>(i) / 50.0, s, ds);
    Joints q{};
    Joints qd{};
    for (std::size_t k = 0U; k < kJoints; ++k) {
      q[k] = from[k] + s * (to[k] - from[k]);
      qd[k] = ds * (to[k] - from[k]) / t;
    }
    peak = std::max(peak, kin_.tcp_speed_m_s(q, qd));
  }
  const double allowed = fraction * limits_.tcp_speed_max_m_s;
  if (peak > allowed) {
    t *= peak / allowed;
  }
  duration_s = std::ceil(t / period_s_) * period_s_;
  return to;
}

void Simulation::begin_phase(std::size_t index, double t_s) {
  run_ = PhaseRun{};
  run_.index = index;
  run_.start_s = t_s;
  if (in_tail()) {
    tail_start_s_ = t_s;
  }
}

void Simulation::advance_phases(double t_s, bool went_off) {
  for (std::size_t guard = 0U; guard <= sc_.phases.size() && !in_tail(); ++guard) {
    const Phase& p = phase();
    const double in_phase = t_s - run_.start_s;
    bool over = false;
    switch (p.kind) {
      case PhaseKind::kHold:
      case PhaseKind::kReset:
        over = in_phase >= p.duration_s - 1e-9;
        break;
      default:
        over = run_.done || (p.duration_s > 0.0 && in_phase >= p.duration_s - 1e-9) ||
               (run_.started && went_off) || (!run_.started && in_phase >= kWaitForTorque_s);
        break;
    }
    if (!over) {
      return;
    }
    begin_phase(run_.index + 1U, t_s);
  }
}

void Simulation::hold_command() {
  for (std::size_t k = 0U; k < kJoints; ++k) {
    qd_cmd_[k] = move_toward(qd_[k], 0.0, kHoldDecelShare * limits_.qddot_ub_rad_s2[k] * period_s_);
  }
}

void Simulation::command(double t_s) {
  direct_ = false;
  if (in_tail()) {
    hold_command();
    return;
  }
  const Phase& p = phase();
  switch (p.kind) {
    case PhaseKind::kHold:
    case PhaseKind::kReset:
      hold_command();
      return;
    case PhaseKind::kStrokes: {
      if (!run_.started) {
        run_.started = true;
        run_.motion_start_s = t_s;
        const Vec3 tcp = kin_.pose(q_).points_m[kPoints - 1U];
        std::vector<Vec3> wp = p.waypoints_m;
        if (p.relative) {
          for (Vec3& w : wp) {
            w = tcp + w;
          }
        }
        run_.path.set(tcp, wp, p.speed_m_s, p.path_accel_m_s2, p.dwell_s);
        adm_.start(kin_, q_, qd_);
      }
      const double tau = t_s - run_.motion_start_s;
      const PathRef ref = run_.path.at(tau);
      const Vec3 tcp = kin_.pose(q_).points_m[kPoints - 1U];
      const Vec3 tcp_v = kin_.tcp_velocity_m_s(q_, qd_);
      const Vec3 f = operator_force_n(sc_.op, ref, tcp, tcp_v);
      qd_cmd_ = adm_.step(kin_, q_, qd_, f, period_s_);
      if (tau >= run_.path.duration_s() + p.settle_s) {
        run_.done = true;
      }
      return;
    }
    case PhaseKind::kJointProfile: {
      if (!run_.started) {
        run_.started = true;
        run_.motion_start_s = t_s;
        run_.prof_v = qd_;
        run_.prof_a = Joints{};
      }
      for (std::size_t k = 0U; k < kJoints; ++k) {
        if (!(p.accel_rad_s2[k] > 0.0)) {
          continue;  // this joint keeps its velocity
        }
        double& v = run_.prof_v[k];
        double& a = run_.prof_a[k];
        const double err = p.speed_rad_s[k] - v;
        if (!(p.jerk_rad_s3[k] > 0.0)) {
          v = move_toward(v, p.speed_rad_s[k], p.accel_rad_s2[k] * period_s_);
          continue;
        }
        // Jerk-limited: the acceleration follows its own braking curve to land on the speed.
        const double j = p.jerk_rad_s3[k];
        const double want =
            std::copysign(std::min(p.accel_rad_s2[k], std::sqrt(2.0 * j * std::fabs(err))), err);
        a = move_toward(a, want, j * period_s_);
        const double next = v + a * period_s_;
        v = (err > 0.0) ? std::min(next, p.speed_rad_s[k]) : std::max(next, p.speed_rad_s[k]);
      }
      qd_cmd_ = run_.prof_v;
      return;
    }
    case PhaseKind::kMoveTo:
    case PhaseKind::kPlayback: {
      const bool playback = p.kind == PhaseKind::kPlayback;
      if (!run_.started) {
        run_.started = true;
        run_.motion_start_s = t_s;
        run_.move_from = q_;
        if (playback) {
          playing_ = p.program == "taught" ? &out_.taught : &file_program_;
          if (playing_->samples.empty()) {
            run_.done = true;
            hold_command();
            return;
          }
          run_.player = ProgramPlayer{playing_};
          run_.move_to = move_time_scaled(q_, playing_->samples.front().q_rad, 0.3, run_.move_s);
        } else {
          run_.move_to = move_time_scaled(q_, p.target_rad, p.speed_fraction, run_.move_s);
        }
      }
      if (!run_.approached) {
        const double tau = (t_s + period_s_ - run_.motion_start_s) / run_.move_s;
        double s = 0.0;
        double ds = 0.0;
        min_jerk(tau, s, ds);
        direct_ = true;
        for (std::size_t k = 0U; k < kJoints; ++k) {
          const double d = run_.move_to[k] - run_.move_from[k];
          q_direct_[k] = tau >= 1.0 ? run_.move_to[k] : run_.move_from[k] + s * d;
          qd_cmd_[k] = tau >= 1.0 ? 0.0 : ds * d / run_.move_s;
        }
        if (tau >= 1.0 - 1e-12) {
          run_.approached = true;
          run_.done = !playback;
        }
        return;
      }
      ProgramSample sample;
      if (!run_.player.next(sample)) {
        run_.done = true;
        hold_command();
        return;
      }
      direct_ = true;
      q_direct_ = sample.q_rad;
      qd_cmd_ = sample.qd_rad_s;
      return;
    }
  }
}

void Simulation::send_cycle(std::uint64_t t_us, const canp::HandleSample& h,
                            const std::array<canp::EncoderSample, kJoints>& enc) {
  std::uint64_t at = t_us;
  auto put = [&](const canp::FramePair& pair) {
    (void)link_.send(pair.normal, at);
    log_frame(pair.normal, link_.log_sent_us(at));
    at += kFrameSpacingUs;
    (void)link_.send(pair.inverted, at);
    log_frame(pair.inverted, link_.log_sent_us(at));
    at += kFrameSpacingUs;
  };
  canp::FramePair pair;
  canp::encode_handle(h, pair);
  put(pair);
  for (std::size_t axis = 1U; axis <= kJoints; ++axis) {
    if (canp::encode_encoder(axis, enc[axis - 1U], pair)) {
      put(pair);
    }
  }
}

void Simulation::evaluate(double t_s, const std::array<canp::EncoderSample, kJoints>& enc,
                          canp::Enabling enabling, bool estop_healthy) {
  Joints q{};
  Joints v{};
  Joints a{};
  bool inputs_bad = false;
  for (std::size_t k = 0U; k < kJoints; ++k) {
    q[k] = static_cast<double>(enc[k].position_urad) * 1e-6;
    v[k] = static_cast<double>(enc[k].velocity_mrad_s) * 1e-3;
    if (!(q[k] >= cell_.robot.q_min_rad[k] && q[k] <= cell_.robot.q_max_rad[k])) {
      inputs_bad = true;
    }
    if (have_prev_sample_) {
      const double q_prev = static_cast<double>(prev_sample_[k].position_urad) * 1e-6;
      const double v_prev = static_cast<double>(prev_sample_[k].velocity_mrad_s) * 1e-3;
      a[k] = (v[k] - v_prev) / period_s_;
      // docs/CHECKS.md "Input stage": the step and the velocity agreement.
      const double step_max = 1.5 * cell_.robot.qdot_max_rad_s[k] * period_s_ + 2e-6;
      const double tolerance =
          cell_.robot.qddot_max_rad_s2[k] * period_s_ + 2e-6 / period_s_ + 1e-3;
      if (std::fabs(q[k] - q_prev) > step_max ||
          std::fabs((q[k] - q_prev) / period_s_ - v[k]) > tolerance) {
        inputs_bad = true;
      }
    }
  }
  const CheckValues c = evaluate_checks(cell_, limits_, kin_, q, v, a);
  CycleInfo& info = ring_[cycle_ % kRing];
  info = CycleInfo{};
  info.valid = true;
  info.cycle = cycle_;
  info.t_s = t_s;
  info.enabling = enabling;
  info.failed[kCauseEstop] = !estop_healthy;
  info.failed[kCauseInputs] = inputs_bad;
  info.value[kCauseEstop] = kNaN;
  info.bound[kCauseEstop] = kNaN;
  info.value[kCauseInputs] = kNaN;
  info.bound[kCauseInputs] = kNaN;
  const std::array<std::pair<Cause, Check>, 5> map{{{kCauseTcp, Check::kTcpSpeed},
                                                    {kCauseJvel, Check::kJointVelocity},
                                                    {kCauseJacc, Check::kJointAcceleration},
                                                    {kCauseDist, Check::kMinDistance},
                                                    {kCauseRelVel, Check::kApproachVelocity}}};
  for (const auto& [cause, check] : map) {
    info.failed[cause] = c.failed[static_cast<std::size_t>(check)];
  }
  info.value[kCauseTcp] = c.tcp_speed_m_s;
  info.bound[kCauseTcp] = limits_.tcp_speed_max_m_s;
  info.value[kCauseJvel] = c.joint_vel_ratio;
  info.bound[kCauseJvel] = 1.0;
  info.value[kCauseJacc] = c.joint_acc_ratio;
  info.bound[kCauseJacc] = 1.0;
  info.value[kCauseDist] = c.human.min_distance_m;
  info.bound[kCauseDist] = limits_.min_distance_m;
  info.value[kCauseRelVel] = c.human.max_approach_m_s;
  info.bound[kCauseRelVel] = limits_.max_rel_velocity_m_s;
  if (!have_prev_sample_) {
    // No derivative on the first cycle: neither the PLC nor the simulator judges it.
    info.failed[kCauseJacc] = false;
  }

  Observed& o = out_.observed;
  if (!first_event_seen_) {
    if (o.first_failed_check.empty()) {
      for (std::size_t cause = 0U; cause < kCauseCount; ++cause) {
        if (info.failed[cause]) {
          o.first_failed_check = kCauseNames[cause];
          o.first_failed_cycle = cycle_;
          o.first_failed_time_s = t_s;
          o.first_failed_value = info.value[cause];
          o.first_failed_bound = info.bound[cause];
          break;
        }
      }
    }
    if (!(c.joint_vel_ratio <= o.peak_joint_vel_ratio)) {
      o.peak_joint_vel_ratio = c.joint_vel_ratio;
      o.peak_joint_vel_joint = c.joint_vel_joint;
    }
    if (have_prev_sample_ && !(c.joint_acc_ratio <= o.peak_joint_acc_ratio)) {
      o.peak_joint_acc_ratio = c.joint_acc_ratio;
      o.peak_joint_acc_joint = c.joint_acc_joint;
    }
    const bool first = cycle_ == 0U;
    o.truth_peak_tcp_m_s =
        first ? c.tcp_speed_m_s : std::max(o.truth_peak_tcp_m_s, c.tcp_speed_m_s);
    o.truth_min_distance_m =
        first ? c.human.min_distance_m : std::min(o.truth_min_distance_m, c.human.min_distance_m);
    o.truth_max_approach_m_s = first ? c.human.max_approach_m_s
                                     : std::max(o.truth_max_approach_m_s, c.human.max_approach_m_s);
  }
  if (!min_max_init_) {
    min_max_init_ = true;
    o.peak_tcp_speed_m_s = c.tcp_speed_m_s;
    o.min_distance_m = c.human.min_distance_m;
    o.max_approach_m_s = c.human.max_approach_m_s;
  } else {
    o.peak_tcp_speed_m_s = std::max(o.peak_tcp_speed_m_s, c.tcp_speed_m_s);
    o.min_distance_m = std::min(o.min_distance_m, c.human.min_distance_m);
    o.max_approach_m_s = std::max(o.max_approach_m_s, c.human.max_approach_m_s);
  }
  prev_sample_ = enc;
  have_prev_sample_ = true;
  write_row(t_s, c);
}

void Simulation::write_row(double t_s, const CheckValues& v) {
  CycleRow row;
  row.time_s = t_s;
  row.counter = counter_;
  row.q_rad = q_;
  row.qd_rad_s = qd_;
  row.tcp_speed_m_s = v.tcp_speed_m_s;
  row.min_distance_m = v.human.min_distance_m;
  row.max_approach_m_s = v.human.max_approach_m_s;
  row.torque = torque_;
  row.sto_state = drive_.last_pair().valid ? drive_.last_pair().sample.state : kStartup;
  if (csv_) {
    (void)std::fprintf(csv_.get(), "%.6f,%u", row.time_s, static_cast<unsigned>(row.counter));
    for (const double x : row.q_rad) {
      (void)std::fprintf(csv_.get(), ",%.9f", x);
    }
    for (const double x : row.qd_rad_s) {
      (void)std::fprintf(csv_.get(), ",%.9f", x);
    }
    (void)std::fprintf(csv_.get(), ",%.9f,%.9f,%.9f,%d,%u\n", row.tcp_speed_m_s, row.min_distance_m,
                       row.max_approach_m_s, row.torque ? 1 : 0,
                       static_cast<unsigned>(row.sto_state));
  }
  if (opt_.keep_rows) {
    out_.rows.push_back(row);
  }
}

RunResult Simulation::run() {
  std::string error;
  if (!set_up(error)) {
    out_.error = error;
    return std::move(out_);
  }
  out_.ran = true;
  begin_phase(0U, 0.0);
  std::uint64_t t_prev_us = t0_us_;
  for (;; ++cycle_) {
    std::uint64_t t_us = 0U;
    if (!link_.wait_cycle(t0_us_ + cycle_ * period_us_, t_us)) {
      out_.ran = false;
      out_.error = "the periodic timer failed";
      break;
    }
    const double t_s = static_cast<double>(t_us - t0_us_) * 1e-6;
    take_frames();
    drive_.advance_to(t_us);
    const TorqueChanges ch = drive_.take_changes();
    if (cycle_ > 0U) {
      step_plant(t_prev_us, t_us, ch);
    }
    const bool permitted = drive_.torque_permitted();
    if (permitted && !torque_) {
      brakes_.release();  // torque is back: the controller has the joints from this cycle on
    } else if (!permitted && !brakes_.braking()) {
      brakes_.torque_off(t_s, qd_);
    }
    torque_ = permitted;

    advance_phases(t_s, ch.went_off);
    if (in_tail() && (t_s - tail_start_s_ >= kTailMax_s ||
                      (std::all_of(qd_.begin(), qd_.end(), [](double v) { return v == 0.0; }) &&
                       t_s - tail_start_s_ >= 2.0 * period_s_ && !event_pending_stop_))) {
      break;
    }
    if (t_s > kMaxRun_s) {
      break;
    }
    // The handle of this cycle.
    const canp::Enabling enabling = in_tail() ? last_enabling_ : phase().enabling;
    const bool estop_healthy = in_tail() ? last_estop_healthy_ : phase().estop_healthy;
    const bool reset = !in_tail() && phase().kind == PhaseKind::kReset &&
                       t_s - run_.start_s < phase().pulse_s - 1e-9;
    last_enabling_ = enabling;
    last_estop_healthy_ = estop_healthy;
    std::array<canp::EncoderSample, kJoints> enc{};
    for (std::size_t k = 0U; k < kJoints; ++k) {
      enc[k] = canp::EncoderSample{to_urad(q_[k]), to_mrad_s(qd_[k]), counter_};
    }
    cycle_of_counter_[counter_] = cycle_;
    counter_sent_[counter_] = true;
    send_cycle(t_us, canp::HandleSample{enabling, estop_healthy, reset, counter_}, enc);
    evaluate(t_s, enc, enabling, estop_healthy);

    if (event_pending_stop_ && brakes_.braking() && brakes_.at_standstill()) {
      event_pending_stop_ = false;
      out_.observed.stopped = true;
      out_.observed.stop_s = std::max(0.0, brakes_.standstill_s() - event_time_s_);
    }
    if (!in_tail() && phase().record && torque_) {
      out_.taught.samples.push_back(ProgramSample{q_, qd_});
    }
    if (torque_) {
      command(t_s);
    } else {
      direct_ = false;
      qd_cmd_ = Joints{};
    }
    counter_ = static_cast<std::uint8_t>(counter_ + 1U);
    t_prev_us = t_us;
  }
  out_.observed.cycles = cycle_;
  out_.observed.final_state = drive_.last_pair().valid ? drive_.last_pair().sample.state : kStartup;
  if (log_open_) {
    log_ok_ = log_.close() && log_ok_;
    if (!log_ok_ && out_.ran) {
      out_.ran = false;
      out_.error = opt_.record_path + ": write failed";
    }
  }
  if (csv_) {
    std::FILE* f = csv_.release();
    if (std::fclose(f) != 0 && out_.ran) {
      out_.ran = false;
      out_.error = opt_.csv_path + ": write failed";
    }
  }
  if (out_.ran && !opt_.program_out.empty() &&
      !write_program_csv(opt_.program_out, out_.taught, error)) {
    out_.ran = false;
    out_.error = error;
  }
  if (link_.missed() > 0U) {
    (void)std::fprintf(stderr,
                       "sim: %u cycles released late by the timer (each run at once, late)\n",
                       link_.missed());
  }
  if (out_.ran) {
    out_.matches = outcome_matches(sc_, out_.observed, cell_.limits.stop_time_s, out_.mismatch);
    out_.summary = summary_line(sc_, out_.observed, out_.matches, out_.mismatch);
  }
  return std::move(out_);
}

}  // namespace

bool outcome_matches(const Scenario& s, const Observed& o, double stop_time_s, std::string& why) {
  if (!o.torque_released) {
    why = "the PLC never released torque";
    return false;
  }
  const bool wants_trip = s.expect == Expect::kTrip || s.expect == Expect::kTripThenRun;
  if (s.expect == Expect::kNoTrip || s.expect == Expect::kTorqueOff) {
    if (o.tripped) {
      why = "the PLC tripped (" + o.trip_check + ")";
      return false;
    }
  }
  if (s.expect == Expect::kTorqueOff) {
    if (!o.torque_off_without_trip) {
      why = "torque never went off without a trip";
      return false;
    }
    if (o.off_check != s.check) {
      why = "torque went off for " + o.off_check + ", not " + s.check;
      return false;
    }
  }
  if (wants_trip) {
    if (!o.tripped) {
      why = "the PLC did not trip";
      return false;
    }
    if (o.trip_check != s.check) {
      why = "the trip was for " + o.trip_check + ", not " + s.check;
      return false;
    }
    if (o.check_first_cycle != o.trip_cycle) {
      why = "the PLC tripped on cycle " + std::to_string(o.trip_cycle) +
            ", the simulator saw the violation first on cycle " +
            std::to_string(o.check_first_cycle);
      return false;
    }
  }
  if (s.expect != Expect::kNoTrip) {
    if (!o.stopped) {
      why = "the robot did not come to standstill";
      return false;
    }
    if (!(o.stop_s <= stop_time_s)) {
      char buf[96];
      (void)std::snprintf(buf, sizeof buf, "standstill %.4f s after, more than stop_time_s %.3f s",
                          o.stop_s, stop_time_s);
      why = buf;
      return false;
    }
  }
  if (s.expect == Expect::kTripThenRun) {
    if (!o.resumed) {
      why = "no reset released torque after the trip";
      return false;
    }
    if (o.second_trip) {
      why = "the PLC tripped again after resuming";
      return false;
    }
  }
  why.clear();
  return true;
}

std::string summary_line(const Scenario& s, const Observed& o, bool matches,
                         const std::string& why) {
  char buf[512];
  std::string line = "sim: " + s.name + ": expected " + expect_name(s.expect);
  if (!s.check.empty()) {
    line += " " + s.check;
  }
  line += "; observed ";
  if (o.tripped) {
    (void)std::snprintf(buf, sizeof buf,
                        "trip %s at %.3f s, cycle %u (counter %u), PLC state %s, value %.4f "
                        "(bound %.4f)",
                        o.trip_check.c_str(), o.trip_time_s, o.trip_cycle,
                        static_cast<unsigned>(o.trip_counter), state_label(o.trip_state),
                        o.trip_value, o.trip_bound);
    line += buf;
    if (o.resumed) {
      line += o.second_trip ? ", resumed, tripped again" : ", then reset and ran again";
    }
  } else if (o.torque_off_without_trip) {
    (void)std::snprintf(buf, sizeof buf, "torque off without trip (%s) at %.3f s, cycle %u",
                        o.off_check.c_str(), o.off_time_s, o.off_cycle);
    line += buf;
  } else {
    line += o.torque_released ? "no trip" : "torque never released";
  }
  (void)std::snprintf(buf, sizeof buf, ", final PLC state %s", state_label(o.final_state));
  line += buf;
  if (o.stopped) {
    (void)std::snprintf(buf, sizeof buf, "; standstill %.3f s after", o.stop_s);
    line += buf;
  }
  (void)std::snprintf(buf, sizeof buf,
                      "; peak TCP %.3f m/s, min distance %.3f m, max approach %.3f m/s; %u cycles",
                      o.peak_tcp_speed_m_s, o.min_distance_m, o.max_approach_m_s, o.cycles);
  line += buf;
  line += matches ? " -> PASS" : " -> FAIL: " + why;
  return line;
}

std::string truth_line(const Scenario& s, const Observed& o) {
  char buf[320];
  std::string line = "sim: " + s.name + ": truth: ";
  if (o.first_failed_check.empty()) {
    line += "every check passed";
  } else {
    (void)std::snprintf(buf, sizeof buf,
                        "first failed %s at %.3f s, cycle %u, value %.4f (bound %.4f)",
                        o.first_failed_check.c_str(), o.first_failed_time_s, o.first_failed_cycle,
                        o.first_failed_value, o.first_failed_bound);
    line += buf;
  }
  (void)std::snprintf(buf, sizeof buf,
                      "; peak joint velocity %.4f (joint %u), peak joint acceleration %.4f "
                      "(joint %u) of their bounds; peak TCP %.4f m/s, min distance %.4f m, max "
                      "approach %.4f m/s",
                      o.peak_joint_vel_ratio, o.peak_joint_vel_joint, o.peak_joint_acc_ratio,
                      o.peak_joint_acc_joint, o.truth_peak_tcp_m_s, o.truth_min_distance_m,
                      o.truth_max_approach_m_s);
  line += buf;
  line += o.tripped || o.torque_off_without_trip ? ", before the PLC took torque away" : "";
  return line;
}

RunResult run_fast(const plc::CellConfig& cell, const Scenario& scenario,
                   const RunOptions& options) {
  FastLink link{cell, options.latency_us};
  Simulation sim{cell, scenario, options, link, cell.bus.field.data()};
  return sim.run();
}

RunResult run_realtime(const plc::CellConfig& cell, const Scenario& scenario,
                       const RunOptions& options) {
  const std::string iface = options.field_if.empty() ? cell.bus.field.data() : options.field_if;
  RealLink link{iface, cell.cycle.period_us};
  Simulation sim{cell, scenario, options, link, iface};
  return sim.run();
}

}  // namespace sim
