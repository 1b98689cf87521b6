/**
 * @file json_events.cpp
 * @brief JSON-lines event log; strings are the engine's fixed names (no
 * escaping needed beyond the ASCII identifiers they are).
 */
#include "firmware/linux/json_events.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>

namespace plc {
namespace {

/// A number or null (JSON has no NaN or infinity), printed into @p out.
void format_number(double v, std::array<char, 32>& out) {
  const int n = std::isfinite(v) ? std::snprintf(out.data(), out.size(), "%.9g", v)
                                 : std::snprintf(out.data(), out.size(), "null");
  if (n < 0) {
    out[0] = '\0';
  }
}

}  // namespace

bool JsonEventLog::make_non_blocking() const {
  if (fd_ < 0) {
    return true;
  }
  const int flags = ::fcntl(fd_, F_GETFL);
  return flags >= 0 && ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) == 0;
}

bool JsonEventLog::flush_held() {
  // Bounded: each round writes at least one byte or stops.
  while (held_from_ < held_to_) {
    const ssize_t n = ::write(fd_, held_.data() + held_from_, held_to_ - held_from_);
    if (n > 0) {
      held_from_ += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return false;  // the reader is behind; try again at the next drain
    }
    good_ = false;  // a real write error: the line is lost
    held_from_ = held_to_;
  }
  held_from_ = 0U;
  held_to_ = 0U;
  return true;
}

bool JsonEventLog::emit(const EngineEvent& e) {
  if (fd_ < 0) {
    return true;
  }
  if (!flush_held()) {
    return false;
  }
  std::array<char, 32> value{};
  std::array<char, 32> bound{};
  format_number(e.value, value);
  format_number(e.bound, bound);
  const int n = std::snprintf(
      held_.data(), held_.size(),
      "{\"time_us\":%llu,\"channel\":\"%c\",\"cycle\":%u,\"event\":\"%s\","
      "\"check\":\"%s\",\"value\":%s,\"bound\":%s,\"detail\":\"%s\",\"number\":%u}\n",
      static_cast<unsigned long long>(e.time_us), channel_, static_cast<unsigned>(e.cycle),
      event_kind_name(e.kind), e.check, value.data(), bound.data(), e.detail, e.number);
  if (n <= 0 || static_cast<std::size_t>(n) >= held_.size()) {
    good_ = false;  // cannot happen with the engine's names; never a torn line
    return true;
  }
  held_to_ = static_cast<std::size_t>(n);
  (void)flush_held();  // what is left waits for the next emit or drain
  return true;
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
