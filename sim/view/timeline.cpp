/**
 * @file timeline.cpp
 * @brief Frames to samples (timeline.hpp): the receivers, the STO halves,
 * the verdicts, the trip cause, the simulator's pose and distances.
 */
#include "sim/view/timeline.hpp"

#include <bit>
#include <cmath>
#include <limits>
#include <utility>

#include "can_protocol/crc8.hpp"
#include "sim/plant_geometry.hpp"

namespace view {
namespace {

/// Every axis of a cycle accepted.
constexpr std::uint8_t kAllAxes = (1U << canp::kAxisCount) - 1U;
/// A verdict counts for its cycle when it is at most this many periods older
/// than the STO half that decided the cycle (the counter wraps after 256).
constexpr std::uint64_t kVerdictAgePeriods = 8U;

bool is_plain_standard(const hal::CanFrame& f) {
  return (f.flags & (hal::kFlagExtended | hal::kFlagError)) == 0U;
}

/// The name of a cleared verdict bit of canp::kCauseOrder (the handle's needs
/// the handle sample).
const char* verdict_bit_name(std::uint8_t bit) {
  if (bit == canp::kVerdictInputs) {
    return "inputs";
  }
  const auto index = static_cast<unsigned>(std::countr_zero(bit));
  return index < sim::kCheckCount ? sim::check_name(static_cast<sim::Check>(index)) : "unknown";
}

bool is_trip_state(std::uint8_t state) {
  return state == canp::state_byte(canp::PlcState::kTripped) ||
         state == canp::state_byte(canp::PlcState::kFault);
}

}  // namespace

const char* sto_half_name(StoHalf h) {
  switch (h) {
    case StoHalf::kPermitted:
      return "permitted";
    case StoHalf::kOff:
      return "off";
    case StoHalf::kMissing:
      break;
  }
  return "missing";
}

Scene make_scene(const plc::CellConfig& cell, const sim::PlantKinematics& kin, std::string source,
                 std::string name) {
  Scene s;
  s.source = std::move(source);
  s.name = std::move(name);
  s.period_s = static_cast<double>(cell.cycle.period_us) * 1e-6;
  s.capsule_radius_m = cell.robot.capsule_radius_m;
  for (std::uint32_t k = 1U; k <= plc::kCapsuleCount; ++k) {
    if ((cell.op.monitored_mask & (1U << (k - 1U))) != 0U) {
      s.monitored.push_back(k);
    }
  }
  s.operator_radius_m = cell.op.radius_m;
  s.operator_height_m = cell.op.height_m;
  s.limits = sim::derive_limits(cell, kin);
  return s;
}

bool Timeline::init(const plc::CellConfig& cell, std::string& error) {
  cell_ = cell;
  if (!kin_.init(cell_.robot)) {
    error = "the cell's DH table is not usable";
    return false;
  }
  sct_us_ = cell_.cycle.sct_us;
  verdict_age_us_ = kVerdictAgePeriods * cell_.cycle.period_us;
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    const canp::SrdoConfig c{canp::encoder_cob_id(axis), canp::kEncoderDlc, cell_.cycle.srvt_us,
                             cell_.cycle.sct_us};
    if (!encoder_rx_[axis - 1U].configure(c, 0U)) {
      error = "the cell's SRVT / SCT are not usable";
      return false;
    }
  }
  const canp::SrdoConfig h{canp::kHandleCobId, canp::kHandleDlc, cell_.cycle.srvt_us,
                           cell_.cycle.sct_us};
  if (!handle_rx_.configure(h, 0U) ||
      !drive_.configure(cell_.cycle.srvt_us, cell_.cycle.sct_us, 0U)) {
    error = "the cell's SRVT / SCT are not usable";
    return false;
  }
  return true;
}

void Timeline::feed(canp::SrdoReceiver& rx, const hal::CanFrame& frame, std::uint64_t t_us,
                    canp::PairEvent& ev) {
  // As the PLC does: a producer silent for longer than SCT is followed anew
  // (its next pair is taken with any counter).
  if (rx.has_accepted() && rx.timed_out(t_us)) {
    rx.reset(t_us);
  }
  ev = rx.on_frame(frame, t_us);
}

bool Timeline::on_frame(const hal::CanFrame& frame, std::uint64_t rx_us, Sample& out) {
  if (!started_) {
    started_ = true;
    first_us_ = rx_us;
    for (canp::SrdoReceiver& rx : encoder_rx_) {
      rx.reset(rx_us);
    }
    handle_rx_.reset(rx_us);
    if (!drive_.configure(cell_.cycle.srvt_us, cell_.cycle.sct_us, rx_us)) {
      return false;  // not reached: init() configured it with the same timing
    }
  }
  if (!is_plain_standard(frame)) {
    return false;  // another identifier (extended) or the controller's error report
  }
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    if (encoder_rx_[axis - 1U].owns(frame.id)) {
      on_encoder(axis, frame, rx_us);
      if (cycle_mask_ == kAllAxes && !cycle_emitted_) {
        cycle_emitted_ = true;
        fill(out, rx_us);
        return true;
      }
      return false;
    }
  }
  if (handle_rx_.owns(frame.id)) {
    on_handle(frame, rx_us);
  } else if (frame.id == canp::kStoCobId || frame.id == canp::inverted_cob_id(canp::kStoCobId)) {
    on_sto_half(frame.id == canp::kStoCobId, frame, rx_us);
  } else if (frame.id == canp::kLinkVerdictA || frame.id == canp::kLinkVerdictB) {
    on_verdict(frame.id == canp::kLinkVerdictA, frame, rx_us);
  }
  return false;
}

void Timeline::on_encoder(std::size_t axis, const hal::CanFrame& frame, std::uint64_t t_us) {
  canp::PairEvent ev;
  feed(encoder_rx_[axis - 1U], frame, t_us, ev);
  if (ev.kind != canp::PairEvent::Kind::kAccepted) {
    return;
  }
  const canp::EncoderSample s = canp::decode_encoder(ev.payload.data());
  if (s.counter != cycle_counter_ || cycle_mask_ == 0U) {
    cycle_counter_ = s.counter;
    cycle_mask_ = 0U;
    cycle_emitted_ = false;
  }
  cycle_mask_ = static_cast<std::uint8_t>(cycle_mask_ | (1U << (axis - 1U)));
  encoder_[axis - 1U] = s;
}

void Timeline::on_handle(const hal::CanFrame& frame, std::uint64_t t_us) {
  canp::PairEvent ev;
  feed(handle_rx_, frame, t_us, ev);
  if (ev.kind != canp::PairEvent::Kind::kAccepted) {
    return;
  }
  const hal::Expected<canp::HandleSample, canp::HandleFault> h =
      canp::decode_handle(ev.payload.data());
  if (h) {
    handle_of_[h.value().counter] = HandleSeen{true, t_us, h.value().estop_healthy};
  }
}

void Timeline::on_sto_half(bool from_a, const hal::CanFrame& frame, std::uint64_t t_us) {
  // The drive judges every frame of the object, a malformed one included
  // (it rejects it, and torque goes off as on a real drive).
  drive_.on_frame(frame, t_us);
  HalfSeen h;
  const bool well_formed =
      (frame.flags & (hal::kFlagRemote | hal::kFlagFd)) == 0U && frame.len == canp::kStoDlc;
  for (std::size_t i = 0U; well_formed && i < canp::kStoDlc; ++i) {
    // Channel B's half is the inverted image: back to the normal one.
    h.normal[i] = from_a ? frame.data[i] : static_cast<std::uint8_t>(~frame.data[i]);
  }
  const std::size_t crc_at = canp::kStoDlc - 1U;
  h.valid =
      well_formed && canp::icd_crc(canp::kStoCobId, h.normal.data(), crc_at) == h.normal[crc_at];
  if (h.valid) {
    h.at_us = t_us;
    (from_a ? sto_a_ : sto_b_) = h;
  }
  // A half that is no half names no cycle: the last accepted pair's stands in.
  update_torque(h.valid ? h.normal[2] : drive_.last_pair().sample.counter, t_us);
}

void Timeline::on_verdict(bool from_a, const hal::CanFrame& frame, std::uint64_t t_us) {
  const hal::Expected<canp::LinkVerdict, canp::LinkFault> v =
      canp::decode_link_verdict(from_a, frame);
  if (!v) {
    return;
  }
  verdict_of_[from_a ? 0U : 1U][v.value().counter] = VerdictSeen{true, t_us, v.value().bits};
  link_seen_ = true;
}

bool Timeline::fresh(std::uint64_t at_us, std::uint64_t t_us) const {
  // ICD: a pair older than SCT has timed out; exactly SCT has not yet.
  return t_us >= at_us && t_us - at_us <= sct_us_;
}

StoHalf Timeline::half_view(const HalfSeen& h, std::uint64_t t_us) const {
  if (!h.valid || !fresh(h.at_us, t_us)) {
    return StoHalf::kMissing;
  }
  return h.normal[0] == canp::kTorquePermitted ? StoHalf::kPermitted : StoHalf::kOff;
}

std::uint8_t Timeline::state_byte(std::uint64_t t_us) const {
  // The state byte of channel A's half, else of B's; 0xFF: none within SCT.
  if (sto_a_.valid && fresh(sto_a_.at_us, t_us)) {
    return sto_a_.normal[1];
  }
  if (sto_b_.valid && fresh(sto_b_.at_us, t_us)) {
    return sto_b_.normal[1];
  }
  return 0xFFU;
}

void Timeline::update_torque(std::uint8_t counter, std::uint64_t t_us) {
  const bool permitted = drive_.torque_permitted();
  const std::uint8_t state = state_byte(t_us);
  if (permitted) {
    cause_ = nullptr;
  } else if (permitted_ || (is_trip_state(state) && !(state_seen_ && is_trip_state(last_state_)))) {
    // Torque went off, or the PLC entered tripped / fault: on cycle `counter`.
    cause_ = cause_of(counter, t_us);
  }
  permitted_ = permitted;
  last_state_ = state;
  state_seen_ = true;
}

const char* Timeline::cause_of(std::uint8_t counter, std::uint64_t t_us) const {
  if (!link_seen_) {
    return "unknown";
  }
  const VerdictSeen& a = verdict_of_[0U][counter];
  const VerdictSeen& b = verdict_of_[1U][counter];
  const auto recent = [&](const VerdictSeen& v) {
    return v.valid && t_us >= v.at_us && t_us - v.at_us <= verdict_age_us_;
  };
  if (!recent(a) || !recent(b)) {
    return "peer_missing";
  }
  const std::uint8_t bits = a.bits & b.bits;
  // The voter's order (canp::kCauseOrder), then the handle.
  for (const std::uint8_t bit : canp::kCauseOrder) {
    if ((bits & bit) == 0U) {
      return verdict_bit_name(bit);
    }
  }
  if ((bits & canp::kVerdictHandle) == 0U) {
    const HandleSeen& h = handle_of_[counter];
    const bool pressed =
        h.valid && t_us >= h.at_us && t_us - h.at_us <= verdict_age_us_ && !h.estop_healthy;
    return pressed ? "estop" : "enabling";
  }
  return "unknown";
}

void Timeline::fill(Sample& out, std::uint64_t t_us) {
  out = Sample{};
  out.t_s = static_cast<double>(t_us - first_us_) * 1e-6;
  out.counter = cycle_counter_;
  sim::Joints qd{};
  for (std::size_t k = 0U; k < canp::kAxisCount; ++k) {
    out.q_rad[k] = static_cast<double>(encoder_[k].position_urad) * 1e-6;
    qd[k] = static_cast<double>(encoder_[k].velocity_mrad_s) * 1e-3;
  }
  const sim::PlantPose pose = kin_.pose(out.q_rad);
  const sim::PointVelocities v = kin_.point_velocities(out.q_rad, qd);
  out.points_m = pose.points_m;
  out.tcp_speed_m_s = sim::norm(v[sim::kPoints - 1U]);
  const sim::HumanRobotMetrics m = sim::human_robot_metrics(cell_, pose, v);
  const sim::OperatorCapsule op = sim::operator_capsule(cell_.op, pose);
  out.operator_bottom_m = op.bottom_m;
  out.operator_top_m = op.top_m;
  out.min_distance_m = m.min_distance_m;
  out.approach_m_s = m.max_approach_m_s;
  out.closest_capsule = m.capsule;
  if (m.capsule >= 1U && m.capsule <= plc::kCapsuleCount) {
    const sim::SegmentClosest c = sim::segment_closest_points(
        pose.points_m[m.capsule - 1U], pose.points_m[m.capsule], op.bottom_m, op.top_m);
    out.closest_robot_m = c.on_first_m;
    out.closest_operator_m = c.on_second_m;
  }
  out.sto_a = half_view(sto_a_, t_us);
  out.sto_b = half_view(sto_b_, t_us);
  drive_.advance_to(t_us);  // a waiting half's SRVT, the held pair's SCT
  out.torque_permitted = drive_.torque_permitted();
  out.state = canp::state_name(state_byte(t_us));
  if (out.torque_permitted) {
    out.cause = nullptr;
  } else {
    if (permitted_) {
      // Torque was permitted and the drive lost it without a half since (a
      // half left unpaired past SRVT, no pair within SCT): no verdict explains it.
      permitted_ = false;
      cause_ = "unknown";
    }
    out.cause = cause_;
  }
}

}  // namespace view
