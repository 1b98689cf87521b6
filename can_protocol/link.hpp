/**
 * @file link.hpp
 * @brief The internal cross-channel link (can_protocol/ICD.md, "Internal
 * link"): each channel's verdict for a cycle, which doubles as its heartbeat
 * and carries its configuration signature. Protected by a CRC-8, the cycle
 * counter and a timeout, like the field bus.
 */
#pragma once

#include <array>
#include <cstdint>

#include "can_protocol/icd.hpp"
#include "hal/can_frame.hpp"
#include "hal/expected.hpp"

namespace canp {

/// COB-IDs of the verdict frames on the link.
inline constexpr std::uint16_t kLinkVerdictA = 0x181U;
inline constexpr std::uint16_t kLinkVerdictB = 0x182U;
inline constexpr std::uint8_t kLinkDlc = 8U;

/// Bits of LinkVerdict::bits: each 1 = ok. The one definition of the verdict
/// bits: the channels' verdicts, the voter and the tools all use these.
enum VerdictBit : std::uint8_t {
  kVerdictTcp = 1U << 0U,
  kVerdictJointVel = 1U << 1U,
  kVerdictJointAcc = 1U << 2U,
  kVerdictRelDist = 1U << 3U,
  kVerdictRelVel = 1U << 4U,
  kVerdictInputs = 1U << 5U,  ///< the cycle's inputs were complete and plausible
  kVerdictHandle = 1U << 6U,  ///< handle sample present, enabling in the middle, e-stop healthy
};
/// The five checks' bits: what a channel's checks decide (the rest is the engine's).
inline constexpr std::uint8_t kVerdictChecks =
    kVerdictTcp | kVerdictJointVel | kVerdictJointAcc | kVerdictRelDist | kVerdictRelVel;
inline constexpr std::uint8_t kVerdictAllSafe = kVerdictTcp | kVerdictJointVel | kVerdictJointAcc |
                                                kVerdictRelDist | kVerdictRelVel | kVerdictInputs |
                                                kVerdictHandle;
static_assert(kVerdictAllSafe == 0x7FU, "ICD: bits 0..6 of the verdict byte, bit 7 reserved");
/// The verdict bits whose clearing names a trip's cause, in the order they
/// name it: the inputs first (the checks of inputs not trusted name
/// nothing), then the five checks by bit. The voter names its cause in this
/// order, and so does every tool that explains a trip from the link.
inline constexpr std::array<std::uint8_t, 6> kCauseOrder = {kVerdictInputs,   kVerdictTcp,
                                                            kVerdictJointVel, kVerdictJointAcc,
                                                            kVerdictRelDist,  kVerdictRelVel};

/// One channel's verdict for one cycle.
struct LinkVerdict {
  std::uint8_t counter{0U};  ///< the encoder cycle counter the verdict is for
  std::uint8_t bits{0U};     ///< VerdictBit set = ok; bit 7 is zero
  std::uint8_t state{state_byte(PlcState::kStartup)};  ///< the sender's PLC state, 0..3
  bool wants_torque{false};     ///< reserved for diagnostics: the sender's own checks all passed
  std::uint32_t signature{0U};  ///< configuration signature of the sender
};

/// Encode the verdict of channel A (@p from_a) or B into its link frame.
[[nodiscard]] hal::CanFrame encode_link_verdict(bool from_a, const LinkVerdict& v);

/// Why a link frame was refused.
enum class LinkFault : std::uint8_t { kWrongId, kWrongDlc, kWrongFormat, kCrc, kBadContent };

/// The name of a refusal, as the event log writes it.
[[nodiscard]] constexpr const char* link_fault_name(LinkFault f) {
  switch (f) {
    case LinkFault::kWrongId:
      return "wrong_id";
    case LinkFault::kWrongDlc:
      return "wrong_dlc";
    case LinkFault::kWrongFormat:
      return "wrong_format";
    case LinkFault::kCrc:
      return "crc";
    case LinkFault::kBadContent:
      return "reserved_bit";
  }
  return "unknown_fault";
}

/// Decode a link frame sent by channel A (@p from_a) or B: the verdict, or
/// why the frame was refused.
[[nodiscard]] hal::Expected<LinkVerdict, LinkFault> decode_link_verdict(bool from_a,
                                                                        const hal::CanFrame& f);

}  // namespace canp
