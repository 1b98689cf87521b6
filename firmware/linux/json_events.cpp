/**
 * @file json_events.cpp
 * @brief JSON-lines event log on a non-blocking file descriptor.
 */
#include "firmware/linux/json_events.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "firmware/engine/cycle_engine.hpp"

namespace plc {

bool JsonEventLog::make_non_blocking() const {
  if (out_.fd() < 0) {
    return true;
  }
  const int flags = ::fcntl(out_.fd(), F_GETFL);
  return flags >= 0 && ::fcntl(out_.fd(), F_SETFL, flags | O_NONBLOCK) == 0;
}

long JsonEventLog::FdBuffer::try_write(const char* data, std::size_t size) {
  const std::size_t room = bytes_.size() - size_;
  const std::size_t n = size < room ? size : room;
  std::memcpy(bytes_.data() + size_, data, n);
  size_ += n;
  return static_cast<long>(n);
}

bool JsonEventLog::FdBuffer::commit() {
  for (int attempt = 0; attempt < 8 && size_ > 0U; ++attempt) {  // a signal may interrupt a write
    ++calls_;
    const ssize_t n = ::write(fd_, bytes_.data(), size_);
    if (n > 0) {
      const auto written = static_cast<std::size_t>(n);
      std::memmove(bytes_.data(), bytes_.data() + written, size_ - written);
      size_ -= written;
      return size_ == 0U;  // a short write: the reader is behind, the rest waits
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return false;  // the reader is behind; try again at the next commit
    }
    if (n < 0 && errno != EINTR) {
      failed_ = true;  // a real write error: what was gathered is lost
      size_ = 0U;
    }
  }
  return size_ == 0U;
}

bool JsonEventLog::emit(const EngineEvent& e) {
  return out_.fd() < 0 || line_.emit(e);
}

bool JsonEventLog::commit() {
  if (out_.fd() < 0) {
    return true;
  }
  const bool written = out_.commit();
  // A line that did not fit before goes into the room the write made.
  return line_.flush() && written && (out_.empty() || out_.commit());
}

bool JsonEventLog::finish() {
  // At shutdown the STO half is out: waiting for the reader is allowed now.
  if (out_.fd() < 0 || commit()) {
    return true;
  }
  pollfd p{out_.fd(), POLLOUT, 0};
  (void)::poll(&p, 1U, 10);
  return commit();
}

bool log_after_wake(CycleEngine& engine, JsonEventLog& log) {
  if (engine.vote_pending()) {
    return false;
  }
  (void)engine.drain_events(log);  // what the sink refused stays in the ring
  (void)log.commit();              // a full pipe keeps the rest for the next wake
  return true;
}

}  // namespace plc
