/**
 * @file runner.cpp
 * @brief The simulation loop (see runner.hpp): set-up, the cycle, the plant's
 * motion over a period, the frames a cycle sends. The phases' commands are in
 * phases.cpp, what the simulator observes and the outcome in observer.cpp,
 * the bus links in bus_links.cpp.
 */
#include "sim/runner.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "sim/bus_links.hpp"
#include "sim/simulation.hpp"

namespace sim {
namespace detail {
namespace {

constexpr double kTailMax_s = 1.0;              ///< after the last phase, at most this long
constexpr double kMaxRun_s = 4000.0;            ///< no scenario runs longer (1 h: availability)
constexpr std::uint32_t kFrameSpacingUs = 10U;  ///< between the frames a cycle sends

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

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string{} : path.substr(0U, slash + 1U);
}

}  // namespace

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
      error = opt_.csv_path + ": " + std::strerror(errno);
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
      error = log_.error().message.data();
      return false;
    }
    log_open_ = true;
  }
  if (!link_.open(error)) {
    return false;
  }
  if (!opt_.record_link_path.empty() && !open_link_log(error)) {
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

bool Simulation::open_link_log(std::string& error) {
  if (!link_log_.open(opt_.record_link_path.c_str())) {
    error = link_log_.error().message.data();
    return false;
  }
  link_log_open_ = true;
  return link_.tap_link(error);
}

void Simulation::log_link_frames() {
  canp::LogRecord rec;
  const char* name = cell_.bus.link.data();
  const std::size_t n = std::min(std::strlen(name), canp::kMaxInterfaceChars);
  std::copy_n(name, n, rec.iface.begin());
  rec.iface[n] = '\0';
  hal::RxFrame rx;
  for (std::size_t i = 0U; i < 4096U && link_.receive_link(rx); ++i) {
    if (!link_log_ok_) {
      continue;
    }
    const std::uint64_t log_us = link_.log_received_us(rx);
    rec.seconds = log_us / 1000000U;
    rec.nanoseconds = static_cast<std::uint32_t>((log_us % 1000000U) * 1000U);
    rec.frame = rx.frame;
    link_log_ok_ = link_log_.write(rec);
  }
}

void Simulation::take_frames() {
  if (link_log_open_) {
    log_link_frames();
  }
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

void Simulation::step_plant(std::uint64_t t0_us, std::uint64_t t1_us,
                            const canp::TorqueChanges& ch) {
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

void Simulation::send_cycle(std::uint64_t t_us, const canp::HandleSample& h,
                            const std::array<canp::EncoderSample, kJoints>& enc) {
  // The handle pair, then the encoder pairs of axes 1..6: sent together.
  std::array<hal::CanFrame, 2U * (kJoints + 1U)> frames{};
  std::size_t n = 0U;
  auto put = [&](const canp::FramePair& pair) {
    frames[n++] = pair.normal;
    frames[n++] = pair.inverted;
  };
  canp::FramePair pair;
  canp::encode_handle(h, pair);
  put(pair);
  for (std::size_t axis = 1U; axis <= kJoints; ++axis) {
    if (canp::encode_encoder(axis, enc[axis - 1U], pair)) {
      put(pair);
    }
  }
  (void)link_.send_cycle(frames.data(), n, t_us, kFrameSpacingUs);
  for (std::size_t i = 0U; i < n; ++i) {
    log_frame(frames[i], link_.log_sent_us(t_us + i * kFrameSpacingUs));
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
    const canp::TorqueChanges ch = drive_.take_changes();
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
      out_.observed.reaction_s = std::max(0.0, brakes_.torque_off_s() - event_time_s_);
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
  const canp::DriveStats& drive = drive_.stats();
  out_.observed.drive_torque_losses = drive.torque_losses;
  if (drive.torque_losses > 0U) {
    out_.observed.drive_first_loss_cause = drive.first_loss_cause;
    out_.observed.drive_first_loss_s = static_cast<double>(drive.first_loss_us - t0_us_) * 1e-6;
  }
  if (log_open_) {
    log_ok_ = log_.close() && log_ok_;
    if (!log_ok_ && out_.ran) {
      out_.ran = false;
      out_.error = opt_.record_path + ": write failed";
    }
  }
  if (link_log_open_) {
    log_link_frames();
    link_log_ok_ = link_log_.close() && link_log_ok_;
    if (!link_log_ok_ && out_.ran) {
      out_.ran = false;
      out_.error = opt_.record_link_path + ": write failed";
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
    // The PLC's reaction bound (docs/SAFETY.md: SCT + T), then the brakes' stop_time_s.
    const double reaction_bound_s =
        static_cast<double>(cell_.cycle.sct_us + cell_.cycle.period_us) * 1e-6;
    out_.matches = outcome_matches(sc_, out_.observed, cell_.limits.stop_time_s, reaction_bound_s,
                                   out_.mismatch);
    out_.summary = summary_line(sc_, out_.observed, out_.matches, out_.mismatch);
  }
  return std::move(out_);
}

}  // namespace detail

RunResult run_fast(const plc::CellConfig& cell, const Scenario& scenario,
                   const RunOptions& options) {
  FastLink link{cell, options.latency_us};
  detail::Simulation sim{cell, scenario, options, link, cell.bus.field.data()};
  return sim.run();
}

RunResult run_realtime(const plc::CellConfig& cell, const Scenario& scenario,
                       const RunOptions& options) {
  const std::string iface = options.field_if.empty() ? cell.bus.field.data() : options.field_if;
  RealLink link{iface, cell.cycle.period_us};
  detail::Simulation sim{cell, scenario, options, link, iface};
  return sim.run();
}

}  // namespace sim
