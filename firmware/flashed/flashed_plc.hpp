/**
 * @file flashed_plc.hpp
 * @brief One channel as flashed firmware, above the board: the parameter
 * block checked at boot, the cycle engine started on it, and the cyclic
 * part (frames, time, log) the board's main loop runs.
 *
 * The same cycle engine, voter and channel cores as the Linux process; only
 * the board (hal/target, firmware/target) and this front end differ. Nothing here touches a
 * register, so the boot rules are tested on the host.
 *
 * A fault at boot (the parameter block missing, corrupt, of another version,
 * recording another signature than this channel computes; a CAN controller
 * that did not start) keeps the channel in safe torque off: the engine is
 * not started and nothing is sent, so the drive holds no valid STO pair.
 * The fault is named on the log at once and again every second, for a
 * reader that attaches later.
 *
 * Contexts: everything runs in the one loop of the board's main(); nothing
 * waits, and the cycle's sends leave before its log lines: none is written
 * while the cycle's STO half waits for the peer's verdict.
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/engine/cycle_engine.hpp"
#include "firmware/engine/events.hpp"
#include "hal/can_port.hpp"

namespace plc {

/**
 * @brief What the board does in each pass of its loop around the engine's
 * step; FlashedPlc::pass() calls it, in its order, and nothing else does.
 */
class BoardPass {
 public:
  BoardPass() = default;
  BoardPass(const BoardPass&) = delete;
  BoardPass& operator=(const BoardPass&) = delete;
  BoardPass(BoardPass&&) = delete;
  BoardPass& operator=(BoardPass&&) = delete;
  virtual ~BoardPass() = default;

 private:
  friend class FlashedPlc;
  /// After every step, also while an STO half waits: the step's end (the
  /// board reads its counter), its figures, the stack check. @return the
  /// time the step ended
  [[nodiscard]] virtual std::uint64_t after_step(std::uint64_t now_us) = 0;
  /// Once the pass's STO half has left: the board's self-tests (the
  /// image's CRC slice, a step of the runtime RAM test) and its log.
  virtual void background(std::uint64_t stepped_us) = 0;
};

class FlashedPlc {
 public:
  /// Health figures are logged this often (the stack's high-water mark).
  static constexpr std::uint64_t kHealthPeriod_us = 5000000U;
  /// The records of a health report: stack_high_water, longest_step,
  /// longest_background.
  static constexpr std::uint8_t kHealthRecords = 3U;
  /// A boot fault is named again this often.
  static constexpr std::uint64_t kFaultRepeat_us = 1000000U;

  /**
   * @brief Check the parameter block (@p size bytes at @p block) and start
   * channel @p id's engine on it.
   * @return false when the channel stays in safe torque off (fault logged)
   */
  [[nodiscard]] bool boot(const std::uint8_t* block, std::size_t size, ChannelId id,
                          ChannelCore& core, hal::CanPort& field, hal::CanPort& link,
                          std::uint64_t now_us);

  /// A fault of the board before or instead of boot (e.g. "can_controller"):
  /// the channel stays in safe torque off, the fault named.
  void refuse(const char* check, const char* detail, std::uint64_t now_us);

  /// Receive and time context: the queued frames of both ports, then time.
  void step(hal::CanPort& field, hal::CanPort& link, std::uint64_t now_us);

  /// The board's figures the health events report.
  struct Health {
    std::size_t stack_high_water_bytes{0U};
    std::uint32_t longest_step_us{0U};  ///< the longest pass of step() since the last report
    /// The longest background work of a pass since the last report: what the
    /// board does after the pass's STO half and before its log (the image's
    /// CRC slice, the runtime RAM test's step), in front of the next pass.
    std::uint32_t longest_background_us{0U};
  };

  /// Front-end context: the fault, the health figures when due (@return
  /// true when they were logged: the board starts its next period), then
  /// the engine's events; nothing while log_held().
  [[nodiscard]] bool drain(EventSink& log, const Health& health, std::uint64_t now_us);

  /**
   * @brief One pass of the board's loop at @p now_us: step() on the ports
   * (none when the controller did not start: the channel was refused),
   * then @p board's after_step(), then its background() unless a decided
   * cycle's STO half waits for the peer's verdict (log_held()). The safety
   * output never waits for a self-test or a log line; the pass that ends
   * the wait (the verdict, or the peer deadline) runs them.
   * @return the time the step ended (after_step())
   */
  [[nodiscard]] std::uint64_t pass(hal::CanPort* field, hal::CanPort* link, std::uint64_t now_us,
                                   BoardPass& board);

  /// The log waits: the STO half of a decided cycle waits for the peer's
  /// verdict, and no UART byte may delay it (the board's loop holds its
  /// flush too). At most until the peer deadline.
  [[nodiscard]] bool log_held() const { return running_ && engine_.vote_pending(); }

  /// A health record is due at @p now_us (the board measures its figures
  /// then, not on every pass: the stack scan reads the whole painted stack).
  [[nodiscard]] bool health_due(std::uint64_t now_us) const { return now_us >= health_next_us_; }
  /// When step() next has something to do without a frame: a health record
  /// not yet due is, one already due is not (held for the vote, or its UART
  /// still sending the last line: the next pass offers it again).
  [[nodiscard]] std::uint64_t next_deadline_us(std::uint64_t now_us) const;

  [[nodiscard]] bool running() const { return running_; }
  [[nodiscard]] const CycleEngine& engine() const { return engine_; }

 private:
  CycleEngine engine_{};
  bool running_{false};
  EngineEvent fault_{};
  bool fault_due_{false};
  std::uint64_t fault_next_us_{0U};
  std::uint64_t health_next_us_{0U};
  std::uint8_t health_step_{0U};  ///< the next health record: 0 stack, 1 step, 2 background

  /// The health record health_step_ names, of @p health, at @p now_us.
  [[nodiscard]] EngineEvent health_record(const Health& health, std::uint64_t now_us) const;
};

}  // namespace plc
