/**
 * @file byte_writer.hpp
 * @brief A byte stream that never waits: a UART's transmit FIFO, a pipe.
 */
#pragma once

#include <cstddef>

namespace hal {

class ByteWriter {
 public:
  ByteWriter() = default;
  ByteWriter(const ByteWriter&) = delete;
  ByteWriter& operator=(const ByteWriter&) = delete;
  ByteWriter(ByteWriter&&) = delete;
  ByteWriter& operator=(ByteWriter&&) = delete;
  virtual ~ByteWriter() = default;

  /// Take what fits of @p size bytes now. @return bytes taken (0: full for
  /// now), < 0 when the stream failed
  [[nodiscard]] virtual long try_write(const char* data, std::size_t size) = 0;
};

}  // namespace hal
