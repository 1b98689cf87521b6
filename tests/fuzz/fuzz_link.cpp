/**
 * @file fuzz_link.cpp
 * @brief libFuzzer harness: the internal link's verdict frames (0x181 channel
 * A, 0x182 channel B; can_protocol/link.hpp).
 *
 * Input: [from_a][flags][len][id (4 bytes)][data (up to 64)]. The decoder's
 * answer is compared with the ICD's table, written again here in the order the
 * decoder documents (COB-ID, format, DLC, CRC, reserved bits); a frame it
 * accepts must re-encode to itself, and must not be accepted as the other
 * channel's. The same bytes, read as a verdict, must survive encode -> decode
 * with only the undefined bits dropped.
 */
#include <cstddef>
#include <cstdint>
#include <optional>

#include "can_protocol/link.hpp"
#include "hal/can_frame.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

using canp::LinkFault;

/// The decoder's verdict as the ICD's "internal link" section defines it
/// (nothing: the frame is accepted).
std::optional<LinkFault> expected_fault(bool from_a, const hal::CanFrame& f) {
  if (f.id != (from_a ? 0x181U : 0x182U)) {
    return LinkFault::kWrongId;
  }
  if (f.flags != 0U) {  // a classic data frame carries no flag at all
    return LinkFault::kWrongFormat;
  }
  if (f.len != 8U) {
    return LinkFault::kWrongDlc;
  }
  if (fuzz::reference_crc(static_cast<std::uint16_t>(f.id), f.data.data(), 7U) != f.data[7]) {
    return LinkFault::kCrc;
  }
  if ((f.data[1] & 0x80U) != 0U || (f.data[2] & 0xF8U) != 0U) {
    return LinkFault::kBadContent;
  }
  return std::nullopt;
}

/// Decoding a frame: the fault the ICD predicts; on success, the frame again.
void check_decode(bool from_a, const hal::CanFrame& f) {
  const auto decoded = canp::decode_link_verdict(from_a, f);
  const std::optional<LinkFault> expected = expected_fault(from_a, f);
  FUZZ_CHECK(decoded.has_value() == !expected.has_value());
  if (!decoded) {
    FUZZ_CHECK(decoded.error() == *expected);
    return;
  }
  const canp::LinkVerdict& v = decoded.value();
  FUZZ_CHECK(v.counter == f.data[0] && v.bits == f.data[1]);
  FUZZ_CHECK(v.state == (f.data[2] & 0x03U) && v.wants_torque == ((f.data[2] & 0x04U) != 0U));
  const std::uint32_t sig = static_cast<std::uint32_t>(f.data[3]) |
                            (static_cast<std::uint32_t>(f.data[4]) << 8U) |
                            (static_cast<std::uint32_t>(f.data[5]) << 16U) |
                            (static_cast<std::uint32_t>(f.data[6]) << 24U);
  FUZZ_CHECK(v.signature == sig);
  FUZZ_CHECK(hal::same_frame(canp::encode_link_verdict(from_a, v), f));
  // The COB-ID is inside the CRC: the other channel never accepts it.
  const auto other = canp::decode_link_verdict(!from_a, f);
  FUZZ_CHECK(!other.has_value() && other.error() == LinkFault::kWrongId);
}

/// Encoding any verdict gives a frame that decodes to it, undefined bits dropped.
void check_encode(bool from_a, const canp::LinkVerdict& v) {
  const hal::CanFrame f = canp::encode_link_verdict(from_a, v);
  FUZZ_CHECK(f.id == (from_a ? canp::kLinkVerdictA : canp::kLinkVerdictB));
  FUZZ_CHECK(f.len == canp::kLinkDlc && f.flags == 0U);
  const auto decoded = canp::decode_link_verdict(from_a, f);
  FUZZ_CHECK(decoded.has_value());
  const canp::LinkVerdict& back = decoded.value();
  FUZZ_CHECK(back.counter == v.counter && back.signature == v.signature);
  FUZZ_CHECK(back.bits == (v.bits & canp::kVerdictAllSafe));
  FUZZ_CHECK(back.state == (v.state & 0x03U) && back.wants_torque == v.wants_torque);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in{data, size};
  const std::uint8_t sel = in.u8();
  const bool from_a = (sel & 1U) != 0U;
  hal::CanFrame f;
  f.flags = in.u8();
  f.len = in.u8();
  const std::uint32_t raw_id = in.u32();
  // Mostly one of the two link IDs, so that the fuzzer spends its time past
  // the ID check; bit 1 of the selector asks for any 29-bit ID instead.
  f.id = (sel & 2U) != 0U ? raw_id & 0x1FFFFFFFU : 0x181U + ((sel >> 2U) & 1U);
  for (std::size_t i = 0U; i < f.data.size(); ++i) {
    f.data[i] = in.u8();  // beyond len too: a short frame must be refused on its DLC
  }
  check_decode(from_a, f);
  check_decode(!from_a, f);

  canp::LinkVerdict v;
  v.counter = f.data[0];
  v.bits = f.data[1];
  v.state = f.data[2];
  v.wants_torque = (f.data[3] & 1U) != 0U;
  v.signature = raw_id;
  check_encode(from_a, v);
  return 0;
}
