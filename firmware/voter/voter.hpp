/**
 * @file voter.hpp
 * @brief The voter and the PLC state machine, shared by both channels.
 *
 * Each channel runs its own instance on the same inputs (its own verdict and
 * the peer's), so both decide alike and their STO halves form a valid pair.
 * Torque is permitted for cycle k only when: both verdicts for k are present
 * and safe (five checks, inputs, handle), the configuration signatures are
 * equal, the enabling device is in the middle position (and has passed
 * through released since a panic), the e-stop is healthy, and the state is
 * run. States (ICD STO byte 1):
 *   start-up (3) after power-up, until the first valid reset;
 *   run (0);
 *   tripped (1), latched after any failed check, input fault, missing peer
 *     verdict, missing handle or e-stop, until a valid reset;
 *   fault (2), when the verdicts differ in any bit for longer than
 *     discrepancy_us, or the signatures differ; only a restart clears it.
 * A valid reset is a rising edge of the handle's reset button while every
 * check of both channels passes and the e-stop is healthy. The enabling
 * device released or in panic only withholds torque: it does not latch, and
 * while it withholds torque a failing motion check (TCP speed, joint
 * velocity or acceleration, distance, approach) does not latch either: the
 * arm is braking on the STO, faster than eq. (2) allows. Input faults, a
 * missing peer verdict or handle and the e-stop latch in any case.
 * Pure logic: time is a parameter, nothing is allocated.
 */
#pragma once

#include <cstdint>

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"

namespace plc {

/// The PLC state is the bus's (ICD STO byte 1): one definition, in can_protocol.
using PlcState = canp::PlcState;

/// The enabling device position is the bus's (ICD handle byte 0).
using EnablingPosition = canp::Enabling;

/// Why the voter latched (or why torque is withheld in this cycle).
enum class VoteCause : std::uint8_t {
  kNone = 0U,
  kTcpSpeed,
  kJointVel,
  kJointAcc,
  kRelDist,
  kRelVel,
  kInputs,
  kHandleMissing,
  kPeerMissing,
  kEstop,
  kDiscrepancy,
  kSignature,
  kNotReset,      ///< start-up: waiting for the first reset
  kEnabling,      ///< enabling device not in the middle (no latch)
  kPanicRelease,  ///< after a panic, waiting for the device to pass through released
};

/// Stable name of a cause for event logs ("tcp_speed", "peer_missing", ...).
[[nodiscard]] const char* vote_cause_name(VoteCause cause);

/// Everything the voter weighs for one cycle.
struct VoteInput {
  std::uint64_t time_us{0U};
  std::uint8_t own_bits{0U};  ///< canp::VerdictBit set = ok
  bool peer_present{false};   ///< the peer's verdict for this cycle arrived in time
  std::uint8_t peer_bits{0U};
  bool signatures_equal{false};
  bool handle_present{false};  ///< an accepted handle sample not older than SCT
  EnablingPosition enabling{EnablingPosition::kReleased};
  bool estop_healthy{false};
  bool reset_pressed{false};
};

/// The voter's decision for one cycle.
struct VoteOutput {
  bool torque_permitted{false};
  PlcState state{PlcState::kStartup};
  VoteCause cause{VoteCause::kNotReset};  ///< why not, when torque is withheld
  bool tripped_now{false};                ///< this cycle latched a trip or a fault
};

/// The voter with its state; one per channel.
class Voter {
 public:
  explicit Voter(std::uint32_t discrepancy_us) : discrepancy_us_{discrepancy_us} {}
  /// Decide one cycle.
  [[nodiscard]] VoteOutput step(const VoteInput& in);
  [[nodiscard]] PlcState state() const { return state_; }
  /// The cause of the last latch (trip or fault).
  [[nodiscard]] VoteCause latched_cause() const { return latched_; }

 private:
  /// The enabling device does not give torque in this cycle (released, panic,
  /// or back in the middle without having passed through released).
  [[nodiscard]] bool withheld_by_enabling(const VoteInput& in) const;
  /// Track the reset button and the panic latch. @return a rising reset edge
  [[nodiscard]] bool note_handle(const VoteInput& in);
  /// Track the disagreement timer. @return the fault this cycle shows, if any
  [[nodiscard]] VoteCause fault_cause(const VoteInput& in);
  /// The state machine's transition for @p problem. @return a trip latched now
  [[nodiscard]] bool advance(VoteCause problem, bool reset_edge, const VoteInput& in);
  /// Why torque is withheld after the transition (kNone: it is permitted).
  [[nodiscard]] VoteCause withholding_cause(VoteCause problem, const VoteInput& in) const;

  std::uint32_t discrepancy_us_;
  PlcState state_{PlcState::kStartup};
  VoteCause latched_{VoteCause::kNotReset};
  bool reset_was_pressed_{true};  ///< a button held at power-up is no rising edge
  bool panic_latched_{false};
  bool disagreeing_{false};
  std::uint64_t disagree_since_us_{0U};
};

}  // namespace plc
