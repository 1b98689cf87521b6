/**
 * @file link.cpp
 * @brief Link verdict frame layout (DLC 8):
 *   0 counter, 1 bits, 2 state (bits 0-1) and vote (bit 2), 3..6 signature
 *   (little-endian), 7 CRC-8/AUTOSAR over [COB-ID lo, COB-ID hi, bytes 0..6].
 */
#include "can_protocol/link.hpp"

#include "can_protocol/crc8.hpp"

namespace canp {

hal::CanFrame encode_link_verdict(bool from_a, const LinkVerdict& v) {
  hal::CanFrame f;
  f.id = from_a ? kLinkVerdictA : kLinkVerdictB;
  f.len = kLinkDlc;
  f.data[0] = v.counter;
  f.data[1] = static_cast<std::uint8_t>(v.bits & kVerdictAllSafe);
  f.data[2] = static_cast<std::uint8_t>((v.state & 0x03U) | (v.wants_torque ? 0x04U : 0x00U));
  for (std::uint32_t i = 0U; i < 4U; ++i) {
    f.data[3U + i] = static_cast<std::uint8_t>((v.signature >> (8U * i)) & 0xFFU);
  }
  f.data[7] = icd_crc(static_cast<std::uint16_t>(f.id), f.data.data(), 7U);
  return f;
}

LinkFault decode_link_verdict(bool from_a, const hal::CanFrame& f, LinkVerdict& out) {
  if (f.id != (from_a ? kLinkVerdictA : kLinkVerdictB)) {
    return LinkFault::kWrongId;
  }
  if (f.flags != 0U) {  // a classic data frame carries no flag at all
    return LinkFault::kWrongFormat;
  }
  if (f.len != kLinkDlc) {
    return LinkFault::kWrongDlc;
  }
  if (icd_crc(static_cast<std::uint16_t>(f.id), f.data.data(), 7U) != f.data[7]) {
    return LinkFault::kCrc;
  }
  if ((f.data[1] & 0x80U) != 0U || (f.data[2] & 0xF8U) != 0U) {
    return LinkFault::kBadContent;
  }
  out.counter = f.data[0];
  out.bits = f.data[1];
  out.state = static_cast<std::uint8_t>(f.data[2] & 0x03U);
  out.wants_torque = (f.data[2] & 0x04U) != 0U;
  out.signature = 0U;
  for (std::uint32_t i = 0U; i < 4U; ++i) {
    out.signature |= static_cast<std::uint32_t>(f.data[3U + i]) << (8U * i);
  }
  return LinkFault::kNone;
}

}  // namespace canp
