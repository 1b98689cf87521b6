/**
 * @file voter.cpp
 * @brief Voter: truth table and state machine (see voter.hpp).
 */
#include "firmware/voter/voter.hpp"

#include <algorithm>

namespace plc {
namespace {

/// The cause a cleared verdict bit names.
VoteCause cause_of_bit(std::uint8_t bit) {
  switch (bit) {
    case canp::kVerdictInputs:
      return VoteCause::kInputs;
    case canp::kVerdictTcp:
      return VoteCause::kTcpSpeed;
    case canp::kVerdictJointVel:
      return VoteCause::kJointVel;
    case canp::kVerdictJointAcc:
      return VoteCause::kJointAcc;
    case canp::kVerdictRelDist:
      return VoteCause::kRelDist;
    case canp::kVerdictRelVel:
      return VoteCause::kRelVel;
    default:
      return VoteCause::kNone;
  }
}

/// The first failing check of a verdict, in canp::kCauseOrder (the
/// inputs, then the paper's checks).
VoteCause first_failure(std::uint8_t bits) {
  const auto end = canp::kCauseOrder.end();
  const auto first = std::find_if(canp::kCauseOrder.begin(), end,
                                  [bits](std::uint8_t bit) { return (bits & bit) == 0U; });
  return first != end ? cause_of_bit(*first) : VoteCause::kNone;
}

/// What latches a trip in this cycle; the first cause wins.
VoteCause trip_cause(const VoteInput& in) {
  if (!in.peer_present) {
    return VoteCause::kPeerMissing;
  }
  if (!in.handle_present) {
    return VoteCause::kHandleMissing;
  }
  if (!in.estop_healthy) {
    return VoteCause::kEstop;
  }
  const VoteCause own = first_failure(in.own_bits);
  return own != VoteCause::kNone ? own : first_failure(in.peer_bits);
}

bool is_motion_check(VoteCause c) {
  return c == VoteCause::kTcpSpeed || c == VoteCause::kJointVel || c == VoteCause::kJointAcc ||
         c == VoteCause::kRelDist || c == VoteCause::kRelVel;
}

/// The bits compared between the channels for a discrepancy: all but the handle's.
constexpr auto kCheckBits =
    static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictHandle);

}  // namespace

const char* vote_cause_name(VoteCause cause) {
  switch (cause) {
    case VoteCause::kNone:
      return "none";
    case VoteCause::kTcpSpeed:
      return "tcp_speed";
    case VoteCause::kJointVel:
      return "joint_velocity";
    case VoteCause::kJointAcc:
      return "joint_acceleration";
    case VoteCause::kRelDist:
      return "min_distance";
    case VoteCause::kRelVel:
      return "approach_velocity";
    case VoteCause::kInputs:
      return "inputs";
    case VoteCause::kHandleMissing:
      return "handle_missing";
    case VoteCause::kPeerMissing:
      return "peer_missing";
    case VoteCause::kEstop:
      return "estop";
    case VoteCause::kDiscrepancy:
      return "discrepancy";
    case VoteCause::kSignature:
      return "signature";
    case VoteCause::kNotReset:
      return "not_reset";
    case VoteCause::kEnabling:
      return "enabling";
    case VoteCause::kPanicRelease:
      return "panic_release";
  }
  return "unknown";
}

bool Voter::withheld_by_enabling(const VoteInput& in) const {
  return in.enabling != EnablingPosition::kEnabled || panic_latched_;
}

bool Voter::note_handle(const VoteInput& in) {
  const bool reset_edge = in.handle_present && in.reset_pressed && !reset_was_pressed_;
  if (in.handle_present) {
    reset_was_pressed_ = in.reset_pressed;
    if (in.enabling == EnablingPosition::kPanic) {
      panic_latched_ = true;
    } else if (in.enabling == EnablingPosition::kReleased) {
      panic_latched_ = false;
    }
  }
  return reset_edge;
}

VoteCause Voter::fault_cause(const VoteInput& in) {
  if (in.peer_present && (in.own_bits & kCheckBits) != (in.peer_bits & kCheckBits)) {
    if (!disagreeing_) {
      disagreeing_ = true;
      disagree_since_us_ = in.time_us;
    }
  } else {
    disagreeing_ = false;
  }
  if (in.peer_present && !in.signatures_equal) {
    return VoteCause::kSignature;
  }
  // A vote timed before the disagreement began counts as no time passed,
  // never as an unsigned wrap to a discrepancy fault: the link's queue is
  // read before the field's, so a vote at a link frame's receive time can
  // be followed by one at an earlier field frame's.
  if (disagreeing_ && in.time_us > disagree_since_us_ &&
      in.time_us - disagree_since_us_ > discrepancy_us_) {
    return VoteCause::kDiscrepancy;
  }
  return VoteCause::kNone;
}

bool Voter::advance(VoteCause problem, bool reset_edge, const VoteInput& in) {
  switch (state_) {
    case PlcState::kFault:
      break;
    case PlcState::kRun:
      // While the enabling device withholds torque the arm brakes on the
      // drives' STO, and a stop within stop_time_s decelerates beyond the
      // eq. (2) bounds: a motion check failing then does not latch (torque is
      // off either way, and it comes back only when every check passes).
      // Input faults, a missing peer or handle, and the e-stop always latch.
      if (problem != VoteCause::kNone && !(is_motion_check(problem) && withheld_by_enabling(in))) {
        state_ = PlcState::kTripped;
        latched_ = problem;
        return true;
      }
      break;
    case PlcState::kTripped:
    case PlcState::kStartup:
      if (reset_edge && problem == VoteCause::kNone) {
        state_ = PlcState::kRun;
        latched_ = VoteCause::kNone;
      }
      break;
  }
  return false;
}

VoteCause Voter::withholding_cause(VoteCause problem, const VoteInput& in) const {
  if (state_ != PlcState::kRun) {
    return state_ == PlcState::kStartup ? VoteCause::kNotReset : latched_;
  }
  if (problem != VoteCause::kNone) {
    return problem;  // a motion check while the enabling device withholds torque
  }
  if (in.enabling != EnablingPosition::kEnabled) {
    return VoteCause::kEnabling;
  }
  if (panic_latched_) {
    return VoteCause::kPanicRelease;
  }
  return VoteCause::kNone;
}

VoteOutput Voter::step(const VoteInput& in) {
  VoteOutput out;
  const bool reset_edge = note_handle(in);

  // Fault: a lasting disagreement of the channels, or different signatures.
  const VoteCause fault = fault_cause(in);
  if (fault != VoteCause::kNone && state_ != PlcState::kFault) {
    state_ = PlcState::kFault;
    latched_ = fault;
    out.tripped_now = true;
  }

  const VoteCause problem = trip_cause(in);
  if (advance(problem, reset_edge, in)) {
    out.tripped_now = true;
  }

  out.state = state_;
  out.cause = withholding_cause(problem, in);
  out.torque_permitted = out.cause == VoteCause::kNone;
  return out;
}

}  // namespace plc
