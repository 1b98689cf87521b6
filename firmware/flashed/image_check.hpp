/**
 * @file image_check.hpp
 * @brief The flashed image's code and constants against the CRC-32 the
 * build recorded in it (scripts/image-crc): once whole at boot, then again
 * and again in slices from the board's loop, so that a bit that flips in
 * them while the channel runs is found by the end of the next sweep (within
 * the sweep it flips in when the slices have not passed it yet).
 *
 * The memory is only read; the recorded value is read once, when the check
 * is made. An empty range is no check at all and counts as corrupt.
 *
 * Contexts: everything runs in the one loop of the board's main(), after
 * the pass's STO half has left (never while one waits for the peer).
 */
#pragma once

#include <cstddef>
#include <cstdint>

namespace plc {

class ImageCheck {
 public:
  /// What a slice found.
  enum class Result : std::uint8_t {
    kRunning,  ///< the sweep goes on
    kIntact,   ///< a sweep ended and matched; the next starts from the beginning
    kCorrupt,  ///< a sweep ended and did not match (or there is nothing to check)
  };

  /// @p length bytes from @p begin, recorded CRC-32 @p recorded; each
  /// slice() reads at most @p slice_bytes of them (at least 1).
  ImageCheck(const std::uint8_t* begin, std::size_t length, std::uint32_t recorded,
             std::size_t slice_bytes);

  /// The whole range at once (boot): true when it matches.
  [[nodiscard]] bool whole_intact() const;

  /// The next slice of the sweep.
  [[nodiscard]] Result slice();

  /// Sweeps ended so far (matched or not).
  [[nodiscard]] std::uint32_t sweeps() const { return sweeps_; }

 private:
  const std::uint8_t* begin_;
  std::size_t length_;
  std::uint32_t recorded_;
  std::size_t slice_bytes_;
  std::size_t done_{0U};
  std::uint32_t crc_{0U};
  std::uint32_t sweeps_{0U};
};

}  // namespace plc
