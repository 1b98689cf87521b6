/**
 * @file param_image.hpp
 * @brief The binary parameter image of a cell (docs/PARAM_IMAGE.md): what
 * the flashed PLC reads at boot instead of the TOML cell file.
 *
 * The bare-metal target has no TOML parser. The host tool plc-param loads
 * and validates the cell file, computes both channels' configuration
 * signatures and writes this image; it is flashed as a block of its own at
 * the board's parameter address, and the firmware decodes and checks it at
 * boot. Fixed little-endian layout, serialized field by field (never a copy
 * of the struct: its padding and ABI are the compiler's), then both
 * signatures, then a CRC-32 over everything before it.
 *
 * Runtime code of the target: no heap, no stdio, no exceptions; only
 * <array>, <cstdint>, <cstddef>, <cstring> and project headers.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/config/cell_config.hpp"
#include "hal/expected.hpp"

namespace plc {

/// Format version written and the only one decode() accepts (PARAM_IMAGE.md: versioning).
inline constexpr std::uint16_t kParamImageVersion = 1U;
/// "PLCP" as the first four bytes of the image (0x50434C50 read little-endian).
inline constexpr std::uint32_t kParamImageMagic = 0x50434C50U;
/// magic u32, version u16, header size u16, payload length u32.
inline constexpr std::size_t kParamHeaderSize = 12U;
/// The safety parameters of a CellConfig in format version 1 (offsets in PARAM_IMAGE.md).
inline constexpr std::size_t kParamPayloadSize = 610U;
/// Signature of channel A u32, signature of channel B u32, CRC-32 u32.
inline constexpr std::size_t kParamTrailerSize = 12U;
/// A whole version 1 image.
inline constexpr std::size_t kParamImageSize =
    kParamHeaderSize + kParamPayloadSize + kParamTrailerSize;
/// Bytes the firmware reserves for the parameter block (and encode()'s buffer).
inline constexpr std::size_t kParamImageCapacity = 4096U;
static_assert(kParamImageSize <= kParamImageCapacity);

/// Why an image was refused.
enum class ParamError : std::uint8_t {
  kMissing,       ///< no image: wrong magic (erased flash reads all 0xFF or all 0x00)
  kBadLength,     ///< truncated, or a header/payload length this version does not have
  kBadVersion,    ///< a format version other than kParamImageVersion
  kBadCrc,        ///< the CRC-32 does not match the bytes before it
  kBadValue,      ///< a decoded value out of range (NaN, infinity, period 0, bad flag)
  kBadSignature,  ///< the channel computes another signature than the image records
};

/// Stable snake_case name for the UART log: "param_missing", "param_length",
/// "param_version", "param_crc", "param_value", "param_signature".
[[nodiscard]] const char* param_error_name(ParamError e);

/// The header fields as stored, before any check (for plc-param --show).
struct ParamHeader {
  std::uint32_t magic{0U};
  std::uint16_t version{0U};
  std::uint16_t header_size{0U};
  std::uint32_t payload_length{0U};
};

/// A checked image: the cell (BusConfig left empty: the image does not carry
/// the interface names) and the signatures the host computed.
struct DecodedImage {
  CellConfig cell{};
  std::uint32_t sig_a{0U};
  std::uint32_t sig_b{0U};
};

/// The buffer encode() writes into.
using ParamBuffer = std::array<std::uint8_t, kParamImageCapacity>;

/// CRC-32 (IEEE 802.3: reflected, polynomial 0xEDB88320, init and xorout
/// 0xFFFFFFFF); "123456789" gives 0xCBF43926.
[[nodiscard]] std::uint32_t param_crc32(const std::uint8_t* data, std::size_t length);

/// The same CRC-32 continued over @p length more bytes: @p crc is the CRC-32
/// of the bytes before (0 for none), so that the CRC-32 of a ++ b is
/// crc32_continue(param_crc32(a), b). For a check spread over several calls.
[[nodiscard]] std::uint32_t crc32_continue(std::uint32_t crc, const std::uint8_t* data,
                                           std::size_t length);

/**
 * @brief Write the image of @p cell with the signatures @p sig_a, @p sig_b.
 * @return the number of bytes written at the start of @p out
 *         (kParamImageSize), or kBadValue if a field is out of range
 */
[[nodiscard]] hal::Expected<std::size_t, ParamError> encode(const CellConfig& cell,
                                                            std::uint32_t sig_a,
                                                            std::uint32_t sig_b, ParamBuffer& out);

/**
 * @brief Decode and check an image.
 * @param data      start of the parameter block
 * @param available bytes readable from @p data (the block's size: the
 *                  image's own length fields say how much of it is used)
 * @return the cell and the recorded signatures, or the first problem found:
 *         length < header, magic, version, lengths, CRC, values, in this order
 */
[[nodiscard]] hal::Expected<DecodedImage, ParamError> decode(const std::uint8_t* data,
                                                             std::size_t available);

/// The header fields of @p data as stored. @return false when fewer than kParamHeaderSize bytes
[[nodiscard]] bool peek_header(const std::uint8_t* data, std::size_t available, ParamHeader& out);

/// After the channel took the decoded cell: @p computed (its own signature)
/// must equal @p recorded (the host's for that channel), else kBadSignature.
[[nodiscard]] hal::Expected<void, ParamError> check_signature(std::uint32_t recorded,
                                                              std::uint32_t computed);

}  // namespace plc
