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
  if (out_.fd() < 0) {
    return true;
  }
  const int flags = ::fcntl(out_.fd(), F_GETFL);
  return flags >= 0 && ::fcntl(out_.fd(), F_SETFL, flags | O_NONBLOCK) == 0;
}

long JsonEventLog::FdWriter::try_write(const char* data, std::size_t size) {
  for (int attempt = 0; attempt < 8; ++attempt) {  // a signal may interrupt a write
    ++calls_;
    const ssize_t n = ::write(fd_, data, size);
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
}

bool JsonEventLog::emit(const EngineEvent& e) {
  return out_.fd() < 0 || line_.emit(e);
}

bool JsonEventLog::finish() {
  // At shutdown the STO half is out: waiting for the reader is allowed now.
  if (out_.fd() < 0 || line_.flush()) {
    return true;
  }
  pollfd p{out_.fd(), POLLOUT, 0};
  (void)::poll(&p, 1U, 10);
  return line_.flush();
}

}  // namespace plc
