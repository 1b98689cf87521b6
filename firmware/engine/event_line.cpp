/**
 * @file event_line.cpp
 * @brief JSON formatting of engine events; strings are the engine's fixed
 * names (ASCII identifiers: no escaping needed).
 */
#include "firmware/engine/event_line.hpp"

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

bool HeldLine::take(const EngineEvent& e, char channel) {
  if (!empty()) {
    return false;
  }
  std::array<char, 32> value{};
  std::array<char, 32> bound{};
  format_number(e.value, value);
  format_number(e.bound, bound);
  const int n = std::snprintf(
      text_.data(), text_.size(),
      "{\"time_us\":%llu,\"channel\":\"%c\",\"cycle\":%u,\"event\":\"%s\","
      "\"check\":\"%s\",\"value\":%s,\"bound\":%s,\"detail\":\"%s\",\"number\":%u}\n",
      static_cast<unsigned long long>(e.time_us), channel, static_cast<unsigned>(e.cycle),
      event_kind_name(e.kind), e.check, value.data(), bound.data(), e.detail, e.number);
  if (n <= 0 || static_cast<std::size_t>(n) >= text_.size()) {
    failed_ = true;  // never a torn line
    return false;
  }
  from_ = 0U;
  to_ = static_cast<std::size_t>(n);
  return true;
}

}  // namespace plc
