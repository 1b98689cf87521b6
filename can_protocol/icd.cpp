/**
 * @file icd.cpp
 * @brief ICD payload layouts, little-endian, CRC in the last byte.
 */
#include "can_protocol/icd.hpp"

#include "can_protocol/crc8.hpp"

namespace canp {
namespace {

/// Handle byte 1 (ICD: SRDO 8).
constexpr std::uint8_t kEstopHealthyBit = 0x01U;
constexpr std::uint8_t kResetPressedBit = 0x02U;
constexpr auto kHandleReservedBits =
    static_cast<std::uint8_t>(0xFFU ^ (kEstopHealthyBit | kResetPressedBit));
static_assert(kHandleReservedBits == 0xFCU, "ICD: bits 2..7 of handle byte 1 are reserved");

hal::CanFrame classic(std::uint16_t id, std::uint8_t len) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}

/// Fill the CRC byte (last) of a normal frame and derive its pair.
void seal(hal::CanFrame& normal, FramePair& out) {
  const std::uint8_t crc_index = static_cast<std::uint8_t>(normal.len - 1U);
  normal.data[crc_index] =
      icd_crc(static_cast<std::uint16_t>(normal.id), normal.data.data(), crc_index);
  out.normal = normal;
  out.inverted = invert(normal);
}

}  // namespace

hal::CanFrame invert(const hal::CanFrame& normal) {
  hal::CanFrame inv = normal;
  inv.id = normal.id + 1U;
  for (std::uint8_t i = 0U; i < normal.len && i < hal::kMaxPayload; ++i) {
    inv.data[i] = static_cast<std::uint8_t>(~normal.data[i]);
  }
  return inv;
}

bool encode_encoder(std::size_t axis, const EncoderSample& sample, FramePair& out) {
  const std::uint16_t id = encoder_cob_id(axis);
  if (id == 0U) {
    return false;
  }
  hal::CanFrame f = classic(id, kEncoderDlc);
  const auto pos = static_cast<std::uint32_t>(sample.position_urad);
  const auto vel = static_cast<std::uint16_t>(sample.velocity_mrad_s);
  f.data[0] = static_cast<std::uint8_t>(pos & 0xFFU);
  f.data[1] = static_cast<std::uint8_t>((pos >> 8U) & 0xFFU);
  f.data[2] = static_cast<std::uint8_t>((pos >> 16U) & 0xFFU);
  f.data[3] = static_cast<std::uint8_t>((pos >> 24U) & 0xFFU);
  f.data[4] = static_cast<std::uint8_t>(vel & 0xFFU);
  f.data[5] = static_cast<std::uint8_t>((vel >> 8U) & 0xFFU);
  f.data[6] = sample.counter;
  seal(f, out);
  return true;
}

void encode_handle(const HandleSample& sample, FramePair& out) {
  hal::CanFrame f = classic(kHandleCobId, kHandleDlc);
  f.data[0] = static_cast<std::uint8_t>(sample.enabling);
  f.data[1] = static_cast<std::uint8_t>((sample.estop_healthy ? kEstopHealthyBit : 0U) |
                                        (sample.reset_pressed ? kResetPressedBit : 0U));
  f.data[2] = sample.counter;
  seal(f, out);
}

void encode_sto(const StoSample& sample, FramePair& out) {
  hal::CanFrame f = classic(kStoCobId, kStoDlc);
  f.data[0] = sample.command;
  f.data[1] = sample.state;
  f.data[2] = sample.counter;
  seal(f, out);
}

EncoderSample decode_encoder(const std::uint8_t* p) {
  const std::uint32_t pos =
      static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8U) |
      (static_cast<std::uint32_t>(p[2]) << 16U) | (static_cast<std::uint32_t>(p[3]) << 24U);
  const auto vel = static_cast<std::uint16_t>(
      static_cast<std::uint16_t>(p[4]) |
      static_cast<std::uint16_t>(static_cast<std::uint16_t>(p[5]) << 8U));
  EncoderSample s;
  s.position_urad = static_cast<std::int32_t>(pos);  // two's complement (C++20)
  s.velocity_mrad_s = static_cast<std::int16_t>(vel);
  s.counter = p[6];
  return s;
}

hal::Expected<HandleSample, HandleFault> decode_handle(const std::uint8_t* p) {
  if (p[0] > static_cast<std::uint8_t>(Enabling::kPanic)) {
    return hal::make_error(HandleFault::kUndefinedEnabling);
  }
  if ((p[1] & kHandleReservedBits) != 0U) {
    return hal::make_error(HandleFault::kReservedBitSet);
  }
  HandleSample out;
  out.enabling = static_cast<Enabling>(p[0]);
  out.estop_healthy = (p[1] & kEstopHealthyBit) != 0U;
  out.reset_pressed = (p[1] & kResetPressedBit) != 0U;
  out.counter = p[2];
  return out;
}

StoSample decode_sto(const std::uint8_t* p) {
  StoSample s;
  s.command = p[0];
  s.state = p[1];
  s.counter = p[2];
  return s;
}

bool content_valid(std::uint16_t normal_cob_id, const std::uint8_t* payload) {
  if (normal_cob_id == kHandleCobId) {
    return decode_handle(payload).has_value();
  }
  if (normal_cob_id == kStoCobId) {
    // Every command byte has a meaning (anything but 0xA5 is torque off);
    // a state byte beyond the four the ICD defines does not.
    return payload[1] <= state_byte(PlcState::kStartup);
  }
  return true;  // encoder fields use their whole range
}

}  // namespace canp
