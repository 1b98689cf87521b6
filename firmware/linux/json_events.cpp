/**
 * @file json_events.cpp
 * @brief JSON-lines event log on a non-blocking file descriptor.
 */
#include "firmware/linux/json_events.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>

namespace plc {

bool JsonEventLog::make_non_blocking() const {
  if (fd_ < 0) {
    return true;
  }
  const int flags = ::fcntl(fd_, F_GETFL);
  return flags >= 0 && ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) == 0;
}

bool JsonEventLog::flush_held() {
  return line_.flush([this](const char* text, std::size_t size) -> long {
    for (int attempt = 0; attempt < 8; ++attempt) {  // a signal may interrupt a write
      const ssize_t n = ::write(fd_, text, size);
      if (n > 0) {
        return static_cast<long>(n);
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        return 0;  // the reader is behind; try again at the next drain
      }
      if (n < 0 && errno != EINTR) {
        return -1;  // a real write error: the line is lost
      }
    }
    return 0;
  });
}

bool JsonEventLog::emit(const EngineEvent& e) {
  if (fd_ < 0) {
    return true;
  }
  if (!flush_held()) {
    return false;
  }
  if (line_.take(e, channel_)) {
    (void)flush_held();  // what is left waits for the next emit or drain
  }
  return true;  // taken, or (it cannot happen with the engine's names) lost and counted
}

bool JsonEventLog::finish() {
  // At shutdown the STO half is out: waiting for the reader is allowed now.
  if (fd_ < 0 || flush_held()) {
    return true;
  }
  pollfd p{fd_, POLLOUT, 0};
  (void)::poll(&p, 1U, 10);
  return flush_held();
}

}  // namespace plc
