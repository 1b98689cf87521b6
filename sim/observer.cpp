/**
 * @file observer.cpp
 * @brief What the simulator sees of the PLC (the STO pairs the drives accept:
 * trips, torque off, resumption), its own checks on every sample sent (the
 * cause of a trip, its own truth), the CSV row, and the outcome of the run
 * and its summary.
 */
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "sim/simulation.hpp"

namespace sim {
namespace detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// The names of the causes (Cause order), as the summary and the truth line give them.
constexpr std::array<const char*, kCauseCount> kCauseNames{
    "estop",        "inputs",           "tcp_speed", "joint_velocity", "joint_acceleration",
    "min_distance", "approach_velocity"};

}  // namespace

void Simulation::on_sto_pair(const canp::StoSeen& pair) {
  Observed& o = out_.observed;
  const canp::StoSample& s = pair.sample;
  const std::uint32_t cycle =
      counter_sent_[s.counter] ? cycle_of_counter_[s.counter] : cycle_;  // decided on that cycle
  const CycleInfo& info = ring_[cycle % kRing];
  const double t_s = info.valid && info.cycle == cycle ? info.t_s : 0.0;
  if (s.command == canp::kTorquePermitted) {
    o.torque_released = true;
    if (o.tripped && s.state == 0U) {
      o.resumed = true;
    }
  }
  if (s.state == 0U && prev_state_ != 0U) {
    segment_start_cycle_ = cycle;  // torque released (or about to be): a new run segment
  }
  if (prev_state_ == 0U && (s.state == 1U || s.state == 2U)) {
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
  if (s.state == 0U && prev_state_ == 0U && prev_command_ == canp::kTorquePermitted &&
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
  row.sto_state = drive_.last_pair().valid ? drive_.last_pair().sample.state : std::uint8_t{3U};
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

}  // namespace detail

bool outcome_matches(const Scenario& s, const Observed& o, double stop_time_s,
                     double reaction_bound_s, std::string& why) {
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
    // As the safety case states it: torque off within the PLC's reaction
    // bound, then standstill within stop_time_s of the torque off.
    if (!(o.reaction_s <= reaction_bound_s)) {
      char buf[112];
      (void)std::snprintf(buf, sizeof buf,
                          "torque off %.4f s after the cycle, more than SCT + T %.3f s",
                          o.reaction_s, reaction_bound_s);
      why = buf;
      return false;
    }
    if (!(o.stop_s - o.reaction_s <= stop_time_s)) {
      char buf[112];
      (void)std::snprintf(buf, sizeof buf,
                          "standstill %.4f s after the torque off, more than stop_time_s %.3f s",
                          o.stop_s - o.reaction_s, stop_time_s);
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
                        static_cast<unsigned>(o.trip_counter), canp::state_name(o.trip_state),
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
  (void)std::snprintf(buf, sizeof buf, ", final PLC state %s", canp::state_name(o.final_state));
  line += buf;
  if (o.stopped) {
    (void)std::snprintf(buf, sizeof buf, "; standstill %.3f s after", o.stop_s);
    line += buf;
  }
  if (o.drive_torque_losses > 0U) {
    // Torque taken off by the drive because the PLC's halves came late or
    // apart: a trip that follows may be the PLC seeing the brake.
    (void)std::snprintf(
        buf, sizeof buf, "; the drive took torque off itself %u times, first at %.3f s (%s)",
        o.drive_torque_losses, o.drive_first_loss_s, o.drive_first_loss_cause.c_str());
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

}  // namespace sim
