/**
 * @file dbc.hpp
 * @brief The frames of can_protocol/ICD.md as a CAN database (DBC): every
 * message of the field bus and of the internal link, its signals to the bit,
 * and the DBC text `build/bin/plc-dbc` prints (can_protocol/plc.dbc).
 *
 * The COB-IDs, DLCs, value tables and verdict bits come from
 * can_protocol/icd.hpp and link.hpp; the bit positions are written here once,
 * and tests/unit/test_dbc.cpp holds them against canp::encode_* and
 * canp::decode_* (a signal extracted from an encoded frame equals the field
 * the codec decodes).
 *
 * Inverted frames: every byte is the bitwise NOT of the normal frame's, so
 * every field of n bits holds NOT(raw) over its n bits: 2^n - 1 - raw when
 * unsigned, -1 - raw when signed (two's complement). A DBC has no NOT, but
 * that is linear in raw, so each inverted signal has the normal signal's bits
 * with factor -f and offset f * (2^n - 1) (unsigned) or -f (signed): a DBC
 * tool shows the same physical value for both halves of a pair, exactly.
 * Host-side tool: the heap and the standard library are fine here.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace canp::dbc {

/// Nodes of the database (BU_): the drives send the encoders, PLC_A and
/// PLC_B are the two channels.
inline constexpr const char* kDrives = "DRIVES";
inline constexpr const char* kHandle = "HANDLE";
inline constexpr const char* kPlcA = "PLC_A";
inline constexpr const char* kPlcB = "PLC_B";

/// One named raw value of a signal (VAL_).
struct ValueName {
  std::uint32_t raw{0U};
  const char* name{""};
};

/// One signal, little-endian (Intel) as every field of the ICD.
struct Signal {
  std::string name;
  std::uint8_t start_bit{0U};  ///< the least significant bit, counted from byte 0 bit 0
  std::uint8_t length_bits{0U};
  bool is_signed{false};
  /// Physical = factor * raw + offset, factor = factor_units * 10^-decimals,
  /// offset = offset_units * 10^-decimals: exact decimals, no rounding in the text.
  std::int64_t factor_units{1};
  std::int64_t offset_units{0};
  std::uint8_t decimals{0U};
  std::int64_t min_units{0};  ///< physical range, in units of 10^-decimals
  std::int64_t max_units{0};
  const char* unit{""};
  std::vector<ValueName> values;  ///< raw values as on this frame's bus
  std::string comment;
};

/// One frame of the database.
struct Message {
  std::uint16_t id{0U};
  std::string name;
  std::uint8_t dlc{0U};
  const char* sender{""};
  std::vector<const char*> receivers;
  bool inverted{false};          ///< the inverted half of an SRDO pair
  std::uint16_t partner_id{0U};  ///< the other half of its pair; 0 for a link frame
  std::string comment;
  std::vector<Signal> signals;
};

/// Every message, by identifier: STO pair, six encoder pairs, handle pair, link verdicts.
[[nodiscard]] std::vector<Message> messages();

/// Bit mask of a signal's raw value (length_bits ones).
[[nodiscard]] std::uint64_t raw_mask(const Signal& s);

/// The raw value of @p s in @p data (at least the message's DLC bytes), sign-extended.
[[nodiscard]] std::int64_t extract_raw(const Signal& s, const std::uint8_t* data);

/// factor * raw + offset, in units of 10^-decimals (exact).
[[nodiscard]] std::int64_t physical_units(const Signal& s, std::int64_t raw);

/// @p units * 10^-decimals as exact decimal text: "-0.000001", "255", "1.5707".
[[nodiscard]] std::string decimal_text(std::int64_t units, std::uint8_t decimals);

/// The whole DBC text.
[[nodiscard]] std::string dbc_text(const std::vector<Message>& all);

}  // namespace canp::dbc
