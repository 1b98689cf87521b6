/**
 * @file flashed_plc.cpp
 * @brief Boot checks and the cyclic part of a flashed channel.
 */
#include "firmware/flashed/flashed_plc.hpp"

#include <limits>

#include "firmware/config/param_image.hpp"

namespace plc {
namespace {

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// Frames taken from one port per pass, so that the other is not starved.
constexpr std::size_t kMaxFramesPerPass = 64U;

}  // namespace

void FlashedPlc::refuse(const char* check, const char* detail, std::uint64_t now_us) {
  running_ = false;
  fault_ = EngineEvent{now_us,
                       0U,
                       EventKind::kFault,
                       check,
                       kNoValue,
                       kNoValue,
                       detail,
                       static_cast<std::uint32_t>(canp::state_byte(PlcState::kStartup))};
  fault_due_ = true;
  fault_next_us_ = now_us;
}

bool FlashedPlc::boot(const std::uint8_t* block, std::size_t size, ChannelId id, ChannelCore& core,
                      hal::CanPort& field, hal::CanPort& link, std::uint64_t now_us) {
  health_next_us_ = now_us;
  const hal::Expected<DecodedImage, ParamError> image = decode(block, size);
  if (!image) {
    refuse(param_error_name(image.error()), "param_image", now_us);
    return false;
  }
  const DecodedImage& p = image.value();
  // The engine takes the cell once (the channel derives its limits there);
  // until running_ is set it sends nothing and its events stay unread.
  const hal::Expected<void, StartRefusal> up = engine_.init(p.cell, id, core, field, link, now_us);
  if (!up) {
    refuse(up.error().by_channel ? "param_refused" : "engine_refused", "param_image", now_us);
    return false;
  }
  // The image records what the host's build of this channel computed from
  // the cell: another value here means the two did not read the same cell.
  const hal::Expected<void, ParamError> same =
      check_signature(id == ChannelId::kA ? p.sig_a : p.sig_b, core.signature());
  if (!same) {
    refuse(param_error_name(same.error()), "param_image", now_us);
    return false;
  }
  running_ = true;
  return true;
}

void FlashedPlc::step(hal::CanPort& field, hal::CanPort& link, std::uint64_t now_us) {
  if (!running_) {
    return;  // safe torque off: nothing is sent
  }
  // A controller's FIFO is read frame by frame with no system call to
  // save: batches of one keep the cycle task's stack small.
  engine_.receive_queued<1U>(link, true, field, true, kMaxFramesPerPass);
  engine_.poll(now_us);
}

std::uint64_t FlashedPlc::pass(hal::CanPort* field, hal::CanPort* link, std::uint64_t now_us,
                               BoardPass& board) {
  if (field != nullptr && link != nullptr) {
    step(*field, *link, now_us);
  }
  const std::uint64_t stepped_us = board.after_step(now_us);
  if (!log_held()) {
    board.background(stepped_us);
  }
  return stepped_us;
}

EngineEvent FlashedPlc::health_record(const Health& health, std::uint64_t now_us) const {
  switch (health_step_) {
    case 0U:
      return EngineEvent{now_us,
                         0U,
                         EventKind::kHealth,
                         "stack_high_water",
                         kNoValue,
                         kNoValue,
                         "bytes",
                         static_cast<std::uint32_t>(health.stack_high_water_bytes)};
    case 1U:
      return EngineEvent{now_us,   0U,   EventKind::kHealth,    "longest_step", kNoValue,
                         kNoValue, "us", health.longest_step_us};
    default:
      return EngineEvent{
          now_us,   0U,   EventKind::kHealth,          "longest_background", kNoValue,
          kNoValue, "us", health.longest_background_us};
  }
}

bool FlashedPlc::drain(EventSink& log, const Health& health, std::uint64_t now_us) {
  if (log_held()) {
    return false;
  }
  if (!running_ && now_us >= fault_next_us_) {
    fault_due_ = true;
    fault_next_us_ = now_us + kFaultRepeat_us;
  }
  if (fault_due_) {
    EngineEvent e = fault_;
    e.time_us = now_us;
    fault_due_ = !log.emit(e);
  }
  bool reported = false;
  // One record at a time, as many as the log takes: a record it refused is
  // offered again, one it took is not.
  for (std::uint8_t i = 0U; i < kHealthRecords && health_due(now_us); ++i) {
    if (!log.emit(health_record(health, now_us))) {
      break;
    }
    ++health_step_;
    if (health_step_ == kHealthRecords) {
      health_step_ = 0U;
      health_next_us_ = now_us + kHealthPeriod_us;
      reported = true;
    }
  }
  if (running_) {
    // What the log did not take stays in the ring for the next pass (the
    // ring counts and logs what it has to drop): the count says nothing more.
    (void)engine_.drain_events(log);
  }
  return reported;
}

std::uint64_t FlashedPlc::next_deadline_us(std::uint64_t now_us) const {
  const std::uint64_t own = running_ ? engine_.next_deadline_us() : fault_next_us_;
  // A record already due is offered again at every pass (a frame, the
  // engine's deadline, the board's poll), whether the log is held for the
  // vote or its UART still sends the last line: a deadline of now would make
  // the board's loop spin meanwhile, and under an emulator that spin keeps
  // the CPU the peer's board needs for its half.
  if (health_due(now_us)) {
    return own;
  }
  return own < health_next_us_ ? own : health_next_us_;
}

}  // namespace plc
