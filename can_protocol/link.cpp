/**
 * @file link.cpp
 * @brief Link verdict frame layout (DLC 8):
 *   0 counter, 1 bits, 2 state (bits 0-1) and vote (bit 2), 3..6 signature
 *   (little-endian), 7 CRC-8/AUTOSAR over [COB-ID lo, COB-ID hi, bytes 0..6].
 */
#include "can_protocol/link.hpp"

#include "can_protocol/crc8.hpp"

namespace canp {
namespace {

/// Byte 2 of the frame: the state in bits 0-1, the vote in bit 2, the rest reserved.
constexpr std::uint8_t kStateMask = 0x03U;
constexpr std::uint8_t kWantsTorqueBit = 0x04U;
constexpr auto kStateByteReserved =
    static_cast<std::uint8_t>(0xFFU ^ (kStateMask | kWantsTorqueBit));
constexpr auto kVerdictReserved = static_cast<std::uint8_t>(0xFFU ^ kVerdictAllSafe);
static_assert(state_byte(PlcState::kStartup) <= kStateMask, "every PLC state fits its two bits");

}  // namespace

hal::CanFrame encode_link_verdict(bool from_a, const LinkVerdict& v) {
  hal::CanFrame f;
  f.id = from_a ? kLinkVerdictA : kLinkVerdictB;
  f.len = kLinkDlc;
  f.data[0] = v.counter;
  f.data[1] = static_cast<std::uint8_t>(v.bits & kVerdictAllSafe);
  f.data[2] =
      static_cast<std::uint8_t>((v.state & kStateMask) | (v.wants_torque ? kWantsTorqueBit : 0U));
  for (std::uint32_t i = 0U; i < 4U; ++i) {
    f.data[3U + i] = static_cast<std::uint8_t>((v.signature >> (8U * i)) & 0xFFU);
  }
  f.data[7] = icd_crc(static_cast<std::uint16_t>(f.id), f.data.data(), 7U);
  return f;
}

hal::Expected<LinkVerdict, LinkFault> decode_link_verdict(bool from_a, const hal::CanFrame& f) {
  if (f.id != (from_a ? kLinkVerdictA : kLinkVerdictB)) {
    return hal::make_error(LinkFault::kWrongId);
  }
  if (f.flags != 0U) {  // a classic data frame carries no flag at all
    return hal::make_error(LinkFault::kWrongFormat);
  }
  if (f.len != kLinkDlc) {
    return hal::make_error(LinkFault::kWrongDlc);
  }
  if (icd_crc(static_cast<std::uint16_t>(f.id), f.data.data(), 7U) != f.data[7]) {
    return hal::make_error(LinkFault::kCrc);
  }
  if ((f.data[1] & kVerdictReserved) != 0U || (f.data[2] & kStateByteReserved) != 0U) {
    return hal::make_error(LinkFault::kBadContent);
  }
  LinkVerdict out;
  out.counter = f.data[0];
  out.bits = f.data[1];
  out.state = static_cast<std::uint8_t>(f.data[2] & kStateMask);
  out.wants_torque = (f.data[2] & kWantsTorqueBit) != 0U;
  out.signature = 0U;
  for (std::uint32_t i = 0U; i < 4U; ++i) {
    out.signature |= static_cast<std::uint32_t>(f.data[3U + i]) << (8U * i);
  }
  return out;
}

}  // namespace canp
