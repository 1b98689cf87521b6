/**
 * @file param_image.cpp
 * @brief The parameter image: one field list, walked by a sizer, a writer
 * and a reader, so that the three cannot disagree on the order.
 */
#include "firmware/config/param_image.hpp"

#include <array>
#include <cstring>

namespace plc {
namespace {

static_assert(sizeof(double) == 8U, "doubles travel as IEEE-754 binary64 bit patterns");

constexpr std::uint32_t kCrc32ReflectedPoly = 0xEDB88320U;
constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFU;
constexpr std::uint64_t kExponentMask = 0x7FF0000000000000ULL;  // all ones: NaN or infinity
constexpr std::size_t kMagicOffset = 0U;
constexpr std::size_t kVersionOffset = 4U;
constexpr std::size_t kHeaderSizeOffset = 6U;
constexpr std::size_t kPayloadLengthOffset = 8U;
constexpr std::size_t kSigAOffset = kParamHeaderSize + kParamPayloadSize;
constexpr std::size_t kSigBOffset = kSigAOffset + 4U;
constexpr std::size_t kCrcOffset = kSigBOffset + 4U;

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0U; n < 256U; ++n) {
    std::uint32_t c = n;
    for (int bit = 0; bit < 8; ++bit) {
      c = (c & 1U) != 0U ? kCrc32ReflectedPoly ^ (c >> 1U) : c >> 1U;
    }
    table[n] = c;
  }
  return table;
}

constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>((v >> 8U) & 0xFFU);
}

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (std::size_t i = 0U; i < 4U; ++i) {
    p[i] = static_cast<std::uint8_t>((v >> (8U * i)) & 0xFFU);
  }
}

std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8U));
}

std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0U;
  for (std::size_t i = 0U; i < 4U; ++i) {
    v |= static_cast<std::uint32_t>(p[i]) << (8U * i);
  }
  return v;
}

/**
 * Every safety field of the cell, in image order (PARAM_IMAGE.md's table).
 * BusConfig is left out: interface names mean nothing on the target and are
 * not part of the signature. @p cell is const for the sizer and the writer.
 */
template <typename Cell, typename Codec>
constexpr void fields(Cell& cell, Codec& k) {
  k.u32(cell.cycle.period_us);
  k.u32(cell.cycle.sct_us);
  k.u32(cell.cycle.srvt_us);
  k.u32(cell.cycle.discrepancy_us);
  for (auto& row : cell.robot.dh) {
    k.f64(row.a_m);
    k.f64(row.alpha_rad);
    k.f64(row.d_m);
    k.f64(row.theta_offset_rad);
  }
  k.f64s(cell.robot.tool_m);
  k.f64s(cell.robot.q_min_rad);
  k.f64s(cell.robot.q_max_rad);
  k.f64s(cell.robot.qdot_max_rad_s);
  k.f64s(cell.robot.qddot_max_rad_s2);
  k.f64s(cell.robot.q_ref_rad);
  k.f64s(cell.robot.capsule_radius_m);
  k.f64(cell.limits.tcp_speed_max_m_s);
  k.f64(cell.limits.stop_time_s);
  k.f64(cell.limits.min_distance_m);
  k.flag(cell.limits.min_distance_given);
  k.f64(cell.limits.max_rel_velocity_m_s);
  k.flag(cell.limits.max_rel_velocity_given);
  k.f64s(cell.op.offset_m);
  k.frame(cell.op.offset_frame);
  k.f64(cell.op.radius_m);
  k.f64(cell.op.height_m);
  k.u32(cell.op.monitored_mask);
}

/// Counts the payload's bytes (at compile time, against kParamPayloadSize).
struct Sizer {
  std::size_t n{0U};
  constexpr void u32(const std::uint32_t& /*v*/) { n += 4U; }
  constexpr void f64(const double& /*v*/) { n += 8U; }
  template <std::size_t N>
  constexpr void f64s(const std::array<double, N>& /*v*/) {
    n += 8U * N;
  }
  constexpr void flag(const bool& /*v*/) { n += 1U; }
  constexpr void frame(const OffsetFrame& /*v*/) { n += 4U; }
};

constexpr std::size_t payload_size() {
  const CellConfig cell{};
  Sizer s;
  fields(cell, s);
  return s.n;
}

static_assert(payload_size() == kParamPayloadSize, "the field list and the documented size differ");

bool finite_bits(std::uint64_t bits) {
  return (bits & kExponentMask) != kExponentMask;
}

/// Writes little-endian fields at p (the buffer holds the whole image: the
/// caller checked), and notes a non-finite double.
struct Writer {
  std::uint8_t* p{nullptr};
  bool finite{true};
  void u32(const std::uint32_t& v) {
    put_u32(p, v);
    p += 4U;
  }
  void f64(const double& v) {
    std::uint64_t bits = 0U;
    std::memcpy(&bits, &v, sizeof bits);
    finite = finite && finite_bits(bits);
    for (std::size_t i = 0U; i < 8U; ++i) {
      p[i] = static_cast<std::uint8_t>((bits >> (8U * i)) & 0xFFU);
    }
    p += 8U;
  }
  template <std::size_t N>
  void f64s(const std::array<double, N>& v) {
    for (const double x : v) {
      f64(x);
    }
  }
  void flag(const bool& v) {
    *p = v ? 1U : 0U;
    ++p;
  }
  void frame(const OffsetFrame& v) { u32(static_cast<std::uint32_t>(v)); }
};

/// Reads little-endian fields from p (the caller checked the length), and
/// notes any byte pattern that is no value of its field.
struct Reader {
  const std::uint8_t* p{nullptr};
  bool valid{true};
  void u32(std::uint32_t& v) {
    v = get_u32(p);
    p += 4U;
  }
  void f64(double& v) {
    std::uint64_t bits = 0U;
    for (std::size_t i = 0U; i < 8U; ++i) {
      bits |= static_cast<std::uint64_t>(p[i]) << (8U * i);
    }
    p += 8U;
    valid = valid && finite_bits(bits);
    std::memcpy(&v, &bits, sizeof v);
  }
  template <std::size_t N>
  void f64s(std::array<double, N>& v) {
    for (double& x : v) {
      f64(x);
    }
  }
  void flag(bool& v) {
    valid = valid && *p <= 1U;
    v = *p == 1U;
    ++p;
  }
  void frame(OffsetFrame& v) {
    std::uint32_t raw = 0U;
    u32(raw);
    valid = valid && raw <= static_cast<std::uint32_t>(OffsetFrame::kWorld);
    v = raw == static_cast<std::uint32_t>(OffsetFrame::kWorld) ? OffsetFrame::kWorld
                                                               : OffsetFrame::kFlange;
  }
};

}  // namespace

const char* param_error_name(ParamError e) {
  switch (e) {
    case ParamError::kMissing:
      return "param_missing";
    case ParamError::kBadLength:
      return "param_length";
    case ParamError::kBadVersion:
      return "param_version";
    case ParamError::kBadCrc:
      return "param_crc";
    case ParamError::kBadValue:
      return "param_value";
    case ParamError::kBadSignature:
      return "param_signature";
  }
  return "param_unknown";
}

std::uint32_t crc32_continue(std::uint32_t crc, const std::uint8_t* data, std::size_t length) {
  std::uint32_t c = crc ^ kCrc32Init;
  for (std::size_t i = 0U; i < length; ++i) {
    c = kCrcTable[(c ^ data[i]) & 0xFFU] ^ (c >> 8U);
  }
  return c ^ kCrc32Init;
}

std::uint32_t param_crc32(const std::uint8_t* data, std::size_t length) {
  return crc32_continue(0U, data, length);
}

hal::Expected<std::size_t, ParamError> encode(const CellConfig& cell, std::uint32_t sig_a,
                                              std::uint32_t sig_b, ParamBuffer& out) {
  // Never write an image the firmware would refuse.
  if (!cell_values_in_range(cell)) {
    return hal::make_error(ParamError::kBadValue);
  }
  std::uint8_t* const base = out.data();
  put_u32(base + kMagicOffset, kParamImageMagic);
  put_u16(base + kVersionOffset, kParamImageVersion);
  put_u16(base + kHeaderSizeOffset, static_cast<std::uint16_t>(kParamHeaderSize));
  put_u32(base + kPayloadLengthOffset, static_cast<std::uint32_t>(kParamPayloadSize));
  Writer w{base + kParamHeaderSize};
  fields(cell, w);
  if (!w.finite) {
    return hal::make_error(ParamError::kBadValue);
  }
  put_u32(base + kSigAOffset, sig_a);
  put_u32(base + kSigBOffset, sig_b);
  put_u32(base + kCrcOffset, param_crc32(base, kCrcOffset));
  return kParamImageSize;
}

bool peek_header(const std::uint8_t* data, std::size_t available, ParamHeader& out) {
  if (data == nullptr || available < kParamHeaderSize) {
    return false;
  }
  out.magic = get_u32(data + kMagicOffset);
  out.version = get_u16(data + kVersionOffset);
  out.header_size = get_u16(data + kHeaderSizeOffset);
  out.payload_length = get_u32(data + kPayloadLengthOffset);
  return true;
}

hal::Expected<DecodedImage, ParamError> decode(const std::uint8_t* data, std::size_t available) {
  ParamHeader h;
  if (!peek_header(data, available, h)) {
    return hal::make_error(ParamError::kBadLength);
  }
  if (h.magic != kParamImageMagic) {
    return hal::make_error(ParamError::kMissing);
  }
  if (h.version != kParamImageVersion) {
    return hal::make_error(ParamError::kBadVersion);
  }
  // Version 1 has exactly one layout; the lengths are checked before any
  // byte past the header is read (a corrupt length never leads past the block).
  if (h.header_size != kParamHeaderSize || h.payload_length != kParamPayloadSize ||
      available < kParamImageSize) {
    return hal::make_error(ParamError::kBadLength);
  }
  if (param_crc32(data, kCrcOffset) != get_u32(data + kCrcOffset)) {
    return hal::make_error(ParamError::kBadCrc);
  }
  DecodedImage image;
  Reader r{data + kParamHeaderSize};
  fields(image.cell, r);
  if (!r.valid || !cell_values_in_range(image.cell)) {
    return hal::make_error(ParamError::kBadValue);
  }
  image.sig_a = get_u32(data + kSigAOffset);
  image.sig_b = get_u32(data + kSigBOffset);
  return image;
}

hal::Expected<void, ParamError> check_signature(std::uint32_t recorded, std::uint32_t computed) {
  if (recorded != computed) {
    return hal::make_error(ParamError::kBadSignature);
  }
  return {};
}

}  // namespace plc
