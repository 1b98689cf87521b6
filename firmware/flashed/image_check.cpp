/**
 * @file image_check.cpp
 * @brief The image's CRC-32, whole and in slices.
 */
#include "firmware/flashed/image_check.hpp"

#include "firmware/config/param_image.hpp"

namespace plc {

ImageCheck::ImageCheck(const std::uint8_t* begin, std::size_t length, std::uint32_t recorded,
                       std::size_t slice_bytes)
    : begin_{begin},
      length_{begin == nullptr ? 0U : length},
      recorded_{recorded},
      slice_bytes_{slice_bytes == 0U ? 1U : slice_bytes} {}

bool ImageCheck::whole_intact() const {
  return length_ != 0U && param_crc32(begin_, length_) == recorded_;
}

ImageCheck::Result ImageCheck::slice() {
  if (length_ == 0U) {
    return Result::kCorrupt;
  }
  const std::size_t left = length_ - done_;
  const std::size_t n = left < slice_bytes_ ? left : slice_bytes_;
  crc_ = crc32_continue(crc_, begin_ + done_, n);
  done_ += n;
  if (done_ < length_) {
    return Result::kRunning;
  }
  const bool intact = crc_ == recorded_;
  done_ = 0U;
  crc_ = 0U;
  ++sweeps_;
  return intact ? Result::kIntact : Result::kCorrupt;
}

}  // namespace plc
