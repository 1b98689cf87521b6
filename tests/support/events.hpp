/**
 * @file events.hpp
 * @brief Engine events for the event log's tests.
 */
#pragma once

#include <cstdint>

#include "firmware/engine/events.hpp"

namespace testsupport {

/// A rejection event numbered @p n (its time and its number).
inline plc::EngineEvent numbered(std::uint32_t n) {
  plc::EngineEvent e;
  e.time_us = n;
  e.kind = plc::EventKind::kRejected;
  e.check = "test";
  e.number = n;
  return e;
}

}  // namespace testsupport
