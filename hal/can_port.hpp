/**
 * @file can_port.hpp
 * @brief The one CAN interface the firmware talks to, whatever is behind it:
 * SocketCAN (socketcan_port.hpp) or the virtual bus (virtual_bus.hpp).
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can_frame.hpp"

namespace hal {

/// Outcome of a CAN operation.
enum class CanStatus : std::uint8_t {
  kOk = 0U,
  kTimeout,          ///< nothing received within the timeout
  kNotOpen,          ///< the port is not open
  kNoCanSupport,     ///< the kernel has no AF_CAN (no CAN modules)
  kNoSuchInterface,  ///< the named interface does not exist
  kInterfaceDown,    ///< the interface exists but is not up
  kPermission,       ///< not allowed (e.g. raw sockets need CAP_NET_RAW elsewhere)
  kBusOff,           ///< the controller is bus-off: nothing can be sent
  kTxFull,           ///< the transmit queue is full; the frame was not sent
  kBadFrame,         ///< the frame cannot be sent (length, flags)
  kTooManyFilters,   ///< more filters than the port holds
  kIoError,          ///< any other system error
};

/// Stable lower-case name of a status, for messages.
[[nodiscard]] const char* can_status_name(CanStatus status);

/// A received frame with its receive time.
struct RxFrame {
  CanFrame frame{};
  std::uint64_t rx_time_us{0U};   ///< monotonic time base of hal::Clock
  std::uint64_t rx_epoch_us{0U};  ///< wall-clock time (for bus logs)
};

/// Acceptance filter: a frame passes when (frame.id & mask) == (id & mask).
struct CanFilter {
  std::uint32_t id{0U};
  std::uint32_t mask{0U};
};

inline constexpr std::size_t kMaxFilters = 16U;

/// Error classes carried in the id of an error frame (as SocketCAN's CAN_ERR_*).
inline constexpr std::uint32_t kErrTxTimeout = 0x001U;
inline constexpr std::uint32_t kErrLostArbitration = 0x002U;
inline constexpr std::uint32_t kErrController = 0x004U;
inline constexpr std::uint32_t kErrProtocol = 0x008U;
inline constexpr std::uint32_t kErrTransceiver = 0x010U;
inline constexpr std::uint32_t kErrNoAck = 0x020U;
inline constexpr std::uint32_t kErrBusOff = 0x040U;
inline constexpr std::uint32_t kErrBusError = 0x080U;
inline constexpr std::uint32_t kErrRestarted = 0x100U;

/// Bus state as a port learns it from error frames.
struct BusHealth {
  bool bus_off{false};  ///< set by kErrBusOff, cleared by kErrRestarted
  std::uint32_t error_frames{0U};
  std::uint32_t rx_overflows{0U};  ///< frames lost because a receive queue was full
};

/// Update @p health from one error frame (the same rules for every backend).
void note_error_frame(const CanFrame& error_frame, BusHealth& health);

/**
 * @brief What a batch call did: how many frames it moved, and why it stopped.
 * Receive: kOk with count >= 1 (count below the capacity asked for: the
 * queue is empty now), kTimeout with count 0 (nothing was queued), or an
 * error after count frames. Send: kOk when all went, else the status of the
 * first frame that did not (count frames went before it).
 */
struct [[nodiscard]] BatchResult {
  std::size_t count{0U};
  CanStatus status{CanStatus::kOk};
};

/**
 * @brief A CAN port. Error frames, when the backend reports them, arrive
 * through receive() as frames with kFlagError set; the port also folds them
 * into its BusHealth.
 */
class CanPort {
 public:
  CanPort() = default;
  CanPort(const CanPort&) = delete;
  CanPort& operator=(const CanPort&) = delete;
  CanPort(CanPort&&) = delete;
  CanPort& operator=(CanPort&&) = delete;
  virtual ~CanPort() = default;

  /// Queue one frame for transmission (never blocks).
  [[nodiscard]] virtual CanStatus send(const CanFrame& frame) = 0;

  /**
   * @brief Wait up to @p timeout_us for one frame (0: only what is there now).
   * @return kOk with @p out filled, kTimeout, or an error
   */
  [[nodiscard]] virtual CanStatus receive(RxFrame& out, std::uint32_t timeout_us) = 0;

  // The two batch defaults are defined here, not in can_port.cpp: an
  // out-of-line virtual would make can_port.cpp (built without RTTI) the one
  // home of the class's type information, which code built with RTTI (the
  // tests) cannot link against.

  /**
   * @brief Take up to @p capacity frames already queued into @p out, in
   * arrival order, never waiting. A port whose every receive is a system
   * call takes them with as few as it can; this default asks receive() one
   * frame at a time (a controller's FIFO, the virtual bus).
   */
  virtual BatchResult receive_batch(RxFrame* out, std::size_t capacity) {
    BatchResult r{0U, CanStatus::kTimeout};
    while (r.count < capacity) {
      const CanStatus s = receive(out[r.count], 0U);
      if (s != CanStatus::kOk) {
        r.status = r.count > 0U && s == CanStatus::kTimeout ? CanStatus::kOk : s;
        return r;
      }
      ++r.count;
    }
    r.status = r.count > 0U ? CanStatus::kOk : CanStatus::kTimeout;
    return r;
  }

  /// Queue @p count frames for transmission in order, never blocking (the
  /// default: send() each; a port with a system call per send batches them).
  virtual BatchResult send_batch(const CanFrame* frames, std::size_t count) {
    BatchResult r{0U, CanStatus::kOk};
    while (r.count < count) {
      r.status = send(frames[r.count]);
      if (r.status != CanStatus::kOk) {
        return r;
      }
      ++r.count;
    }
    return r;
  }

  /**
   * @brief Receive only frames that pass one of @p count filters (0: receive all).
   * Error frames are always received.
   */
  [[nodiscard]] virtual CanStatus set_filters(const CanFilter* filters, std::size_t count) = 0;

  /// What the port learnt about the bus from error frames and its queues.
  [[nodiscard]] virtual BusHealth health() const = 0;

  /**
   * @brief Whether a frame's rx_time_us is when it arrived (the kernel's
   * stamp, the virtual bus's delivery), rather than when the port read it
   * (a controller's FIFO read by the main loop). Only an arrival time says
   * that a frame came after a deadline that passed before it was read.
   */
  [[nodiscard]] virtual bool stamps_on_arrival() const { return true; }
};

/// Frames a front end takes from a port per receive_batch() call by default:
/// a cycle's field-bus frames (14) fit in one.
inline constexpr std::size_t kRxBatchFrames = 16U;

/**
 * @brief Hand the frames already queued on @p port to @p handle, at most
 * @p max_frames of them (a front end's bound per wake-up), never waiting,
 * taking them in batches of up to Batch frames. A batch that comes back
 * short means the queue was empty: no further call is made to learn it.
 * @return count: the number handed over; status: kOk, or the port's failure
 * that ended the read (an empty queue, kTimeout, is no failure)
 */
template <std::size_t Batch = kRxBatchFrames, typename Handle>
BatchResult receive_queued(CanPort& port, std::size_t max_frames, Handle handle) {
  static_assert(Batch >= 1U, "a batch holds at least one frame");
  std::array<RxFrame, Batch> batch{};
  std::size_t n = 0U;
  // Bounded: every pass but the last hands over a full batch.
  while (n < max_frames) {
    const std::size_t want = max_frames - n < Batch ? max_frames - n : Batch;
    const BatchResult got = port.receive_batch(batch.data(), want);
    const std::size_t count = got.count < want ? got.count : want;
    for (std::size_t i = 0U; i < count; ++i) {
      handle(batch[i]);
    }
    n += count;
    if (got.status != CanStatus::kOk && got.status != CanStatus::kTimeout) {
      return BatchResult{n, got.status};
    }
    if (got.status != CanStatus::kOk || count < want) {
      break;
    }
  }
  return BatchResult{n, CanStatus::kOk};
}

}  // namespace hal
