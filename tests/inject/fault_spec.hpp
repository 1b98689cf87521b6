/**
 * @file fault_spec.hpp
 * @brief The fault specifications of can-inject: one command-line
 * word per fault, parsed into a FaultSpec, with a precise message for every
 * word that is refused; and the list of --random-kinds.
 *
 * Grammar (times in seconds since the injector's origin, decimal, e.g. `2`
 * or `2.5`; COB-IDs hex standard identifiers `0x000`..`0x7FF`):
 *
 *     KIND[:PARAM[:PARAM...]]@START[+DURATION]
 *
 * | word | parameters |
 * |---|---|
 * | `drop:COB@T[+D]` | |
 * | `delay:COB:MS@T[+D]` | MS > 0, milliseconds (decimal) |
 * | `duplicate:COB@T[+D]` | |
 * | `replay:COB:N@T[+D]` | N = 1..kMaxReplayDepth frames back |
 * | `reorder:COB@T` | no duration |
 * | `flip:COB:BYTE:BIT@T[+D]` | BYTE 0..63, BIT 0..7 |
 * | `forge-stale:COB@T` | COB the normal COB-ID of an SRDO; no duration |
 * | `readdress:COB:NEWCOB@T[+D]` | |
 * | `insert:COB:HEXDATA@T` | 0..8 bytes as hex digits; no duration |
 * | `silence:COB[,COB...]@T[+D]` | up to kMaxSilenced COB-IDs |
 * | `silence-all@T[+D]` | |
 * | `flood:COB:RATE_HZ@T+D` | RATE_HZ in (0, kMaxFloodRateHz]; duration required |
 * | `error-frame:CLASS@T[+D]` | a class name (error_class_names()) or hex bits 0x001..0x1FF |
 * | `enc-freeze:J@T[+D]` | J = 1..6 |
 * | `enc-jump:J:URAD@T[+D]` | URAD signed integer; without +D it lasts forever |
 * | `enc-velocity:J:MRAD_S@T[+D]` | MRAD_S signed integer |
 * | `enc-range:J[:URAD]@T[+D]` | URAD default kOutOfRangeUrad |
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hal/can_frame.hpp"

namespace inject {

/// Every fault kind of the command line.
enum class FaultKind : std::uint8_t {
  kDrop,
  kDelay,
  kDuplicate,
  kReplay,
  kReorder,
  kFlip,
  kForgeStale,
  kReaddress,
  kInsert,
  kSilence,
  kSilenceAll,
  kFlood,
  kErrorFrame,
  kEncFreeze,
  kEncJump,
  kEncVelocity,
  kEncRange,
};

/// The command-line name of a kind ("drop", "forge-stale", ...).
[[nodiscard]] const char* fault_kind_name(FaultKind kind);

/// Largest N of `replay:COB:N` (frames of one COB-ID the injector remembers).
inline constexpr std::uint32_t kMaxReplayDepth = 256U;
/// Most COB-IDs of one `silence:` word.
inline constexpr std::size_t kMaxSilenced = 16U;
/// Highest rate of a flood (a 1 Mbit/s bus carries at most ~21 000 frames/s).
inline constexpr double kMaxFloodRateHz = 100000.0;
/// Default position of `enc-range`: 7 rad, beyond any revolute joint's
/// +-360 deg (6.28 rad), so outside every joint range of any cell.
inline constexpr std::int32_t kOutOfRangeUrad = 7000000;
/// Interval of the error frames of an `error-frame` window.
inline constexpr std::uint64_t kErrorFramePeriodUs = 1000U;

/// One parsed fault word.
struct FaultSpec {
  FaultKind kind{FaultKind::kDrop};
  std::string text;  ///< the word as given
  /// The COB-IDs it applies to: one for most kinds; the list of `silence`;
  /// the pair (normal, inverted) of an encoder fault's axis; none for
  /// `silence-all` and `error-frame`; the flood's identifier for `flood`.
  std::vector<std::uint16_t> cob_ids;
  std::uint64_t start_us{0U};                ///< START, since the origin
  std::optional<std::uint64_t> duration_us;  ///< +DURATION, absent: one frame / event
  std::uint64_t delay_us{0U};                ///< delay: MS in microseconds
  std::uint32_t replay_depth{0U};            ///< replay: N
  std::uint8_t byte_index{0U};               ///< flip: BYTE
  std::uint8_t bit_index{0U};                ///< flip: BIT
  std::uint16_t new_cob_id{0U};              ///< readdress: NEWCOB
  hal::CanFrame frame{};                     ///< insert: the frame
  double rate_hz{0.0};                       ///< flood: RATE_HZ
  std::uint64_t period_us{0U};               ///< flood: 1 / RATE_HZ, rounded, >= 1
  std::uint32_t error_class{0U};             ///< error-frame: CAN_ERR_* class bits
  std::uint8_t axis{0U};                     ///< encoder faults: J
  std::int32_t position_urad{0};    ///< enc-jump: URAD, the offset; enc-range: the position
  std::int32_t velocity_mrad_s{0};  ///< enc-velocity: MRAD_S, the offset
};

/**
 * @brief Parse one fault word.
 * @param text the word, e.g. `drop:0x103@2+0.5`
 * @param[out] out the fault, when accepted
 * @param[out] error when refused: the reason, naming the word and the part
 * @return true when accepted
 */
[[nodiscard]] bool parse_fault(std::string_view text, FaultSpec& out, std::string& error);

/// Error classes by name, for `error-frame:CLASS` and the help.
struct ErrorClassName {
  const char* name;
  std::uint32_t bits;
};

/// The names `error-frame:` accepts, with their CAN_ERR_* bits.
[[nodiscard]] const std::vector<ErrorClassName>& error_class_names();

/// Name of a class bit set, e.g. "busoff" or "0x044" when not a single named class.
[[nodiscard]] std::string error_class_text(std::uint32_t bits);

/// A fault kind random mode can draw.
enum class RandomKindId : std::uint8_t { kDrop, kDuplicate, kFlip, kDelay, kReplay, kReorder };

/// Command-line name of a random kind.
[[nodiscard]] const char* random_kind_name(RandomKindId id);

/// Shortest and longest random delay when `delay` has no MS.
inline constexpr std::uint64_t kRandomDelayMinUs = 1000U;
inline constexpr std::uint64_t kRandomDelayMaxUs = 5000U;

/// One entry of --random-kinds: `drop`, `duplicate`, `flip`, `delay[:MS]`,
/// `replay[:N]`, `reorder`.
struct RandomKind {
  RandomKindId id{RandomKindId::kDrop};
  /// delay: fixed delay in us (0: uniform in [kRandomDelayMinUs, kRandomDelayMaxUs]);
  /// replay: N (default 1).
  std::uint64_t param{0U};
};

/// A random kind as --random-kinds writes it: `delay`, `delay:2.5`, `replay:3`.
[[nodiscard]] std::string random_kind_text(const RandomKind& kind);

/// The default --random-kinds: drop, duplicate, flip, delay.
[[nodiscard]] std::vector<RandomKind> default_random_kinds();

/**
 * @brief Parse a comma-separated --random-kinds list.
 * @return true with @p out filled (no kind twice), or false with @p error
 */
[[nodiscard]] bool parse_random_kinds(std::string_view text, std::vector<RandomKind>& out,
                                      std::string& error);

/**
 * @brief Decimal seconds `DIGITS[.DIGITS]` (at most 6 decimals) to
 * microseconds, exactly.
 * @return true, or false with @p why (what is wrong with @p text)
 */
[[nodiscard]] bool parse_seconds(std::string_view text, std::uint64_t& us, std::string& why);

/// `0x103`: a standard identifier as the log and the messages write it.
[[nodiscard]] std::string cob_text(std::uint32_t id);

}  // namespace inject
