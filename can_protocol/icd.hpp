/**
 * @file icd.hpp
 * @brief The field-bus data objects of can_protocol/ICD.md: COB-IDs, payloads,
 * encode into SRDO pairs (normal + bit-inverted frame) and decode.
 *
 * Decoding here reads fields out of a payload that the pair receiver
 * (srdo_receiver.hpp) has already validated; the content rules that the ICD
 * adds on top (handle byte values, reserved bits) are checked here.
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/can_frame.hpp"
#include "hal/expected.hpp"

namespace canp {

inline constexpr std::size_t kAxisCount = 6U;

/// COB-IDs of the normal frames; the inverted frame is always normal + 1.
inline constexpr std::uint16_t kStoCobId = 0x101U;
inline constexpr std::uint16_t kFirstEncoderCobId = 0x103U;
inline constexpr std::uint16_t kHandleCobId = 0x10FU;

inline constexpr std::uint8_t kStoDlc = 4U;
inline constexpr std::uint8_t kEncoderDlc = 8U;
inline constexpr std::uint8_t kHandleDlc = 4U;

/// Normal COB-ID of the encoder of axis 1..6 (0 for an axis out of range).
[[nodiscard]] constexpr std::uint16_t encoder_cob_id(std::size_t axis) {
  return (axis >= 1U && axis <= kAxisCount)
             ? static_cast<std::uint16_t>(kFirstEncoderCobId + 2U * (axis - 1U))
             : std::uint16_t{0U};
}

/// The inverted frame's COB-ID of a normal COB-ID.
[[nodiscard]] constexpr std::uint16_t inverted_cob_id(std::uint16_t normal) {
  return static_cast<std::uint16_t>(normal + 1U);
}

/// One axis sample of one cycle (ICD: SRDO 2..7).
struct EncoderSample {
  std::int32_t position_urad{0};
  std::int16_t velocity_mrad_s{0};
  std::uint8_t counter{0U};
};

/// Enabling device of the handle (ICD: SRDO 8, byte 0).
enum class Enabling : std::uint8_t { kReleased = 0x00U, kEnabled = 0x01U, kPanic = 0x02U };

/// Handle sample of one cycle.
struct HandleSample {
  Enabling enabling{Enabling::kReleased};
  bool estop_healthy{false};  ///< true: the emergency stop is not pressed
  bool reset_pressed{false};
  std::uint8_t counter{0U};
};

/// STO command byte (ICD: SRDO 1, byte 0). Any value but 0xA5 means torque off.
inline constexpr std::uint8_t kTorquePermitted = 0xA5U;
inline constexpr std::uint8_t kSafeTorqueOff = 0x00U;

/// PLC state reported with the STO command (ICD: SRDO 1, byte 1) and on
/// the internal link; the voter's state machine runs on it.
enum class PlcState : std::uint8_t { kRun = 0U, kTripped = 1U, kFault = 2U, kStartup = 3U };

/// The byte that stands for @p state on the bus.
[[nodiscard]] constexpr std::uint8_t state_byte(PlcState state) {
  return static_cast<std::uint8_t>(state);
}

/// The stable name of a state byte as logs and tables print it ("run",
/// "tripped", "fault", "startup"); "invalid" for a byte the ICD gives no meaning.
[[nodiscard]] constexpr const char* state_name(std::uint8_t byte) {
  switch (byte) {
    case state_byte(PlcState::kRun):
      return "run";
    case state_byte(PlcState::kTripped):
      return "tripped";
    case state_byte(PlcState::kFault):
      return "fault";
    case state_byte(PlcState::kStartup):
      return "startup";
    default:
      return "invalid";
  }
}

/// The STO command as the PLC decided it for one cycle.
struct StoSample {
  std::uint8_t command{kSafeTorqueOff};
  std::uint8_t state{state_byte(PlcState::kStartup)};  ///< as received: may be any byte
  std::uint8_t counter{0U};  ///< counter of the encoder data the decision used
};

/// Both frames of an SRDO pair.
struct FramePair {
  hal::CanFrame normal{};
  hal::CanFrame inverted{};
};

/**
 * @brief The inverted companion of a normal frame: COB-ID + 1, every data
 * byte bitwise NOT, same length.
 */
[[nodiscard]] hal::CanFrame invert(const hal::CanFrame& normal);

/**
 * @brief Encode an encoder sample of axis 1..6 as its SRDO pair.
 * @return false when @p axis is out of range (@p out untouched)
 */
[[nodiscard]] bool encode_encoder(std::size_t axis, const EncoderSample& sample, FramePair& out);

/// Encode a handle sample as its SRDO pair.
void encode_handle(const HandleSample& sample, FramePair& out);

/// Encode an STO command as its SRDO pair (channel A sends .normal, B .inverted).
void encode_sto(const StoSample& sample, FramePair& out);

/// Fields of a validated 8-byte encoder payload.
[[nodiscard]] EncoderSample decode_encoder(const std::uint8_t* payload);

/// Why the content of a handle payload is refused.
enum class HandleFault : std::uint8_t {
  kUndefinedEnabling,  ///< byte 0 is none of 0x00, 0x01, 0x02
  kReservedBitSet,     ///< a reserved bit (2..7) of byte 1 is set
};

/// Fields of a validated 4-byte handle payload, or why its content is invalid.
[[nodiscard]] hal::Expected<HandleSample, HandleFault> decode_handle(const std::uint8_t* payload);

/// Fields of a validated 4-byte STO payload.
[[nodiscard]] StoSample decode_sto(const std::uint8_t* payload);

/**
 * @brief True when the content of a validated payload of @p normal_cob_id obeys
 * the ICD: handle as decode_handle(); STO state byte 0..3; encoders always.
 */
[[nodiscard]] bool content_valid(std::uint16_t normal_cob_id, const std::uint8_t* payload);

}  // namespace canp
