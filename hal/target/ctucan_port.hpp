/**
 * @file ctucan_port.hpp
 * @brief hal::CanPort on one core of the CTU CAN FD controller, register by
 * register as its datasheet describes (as QEMU's `ctucan_pci` models it on
 * the `virt` board, two cores behind BAR1 at 0x0 and 0x4000). receive() is
 * only ever called with timeout 0 on the target (a poll); the receive
 * interrupt (enable_rx_wakeup) only wakes the core from WFI, no handler runs.
 *
 * What a real board adds and this file does not: the transceiver's enable and
 * standby pins, the controller's real clock (here assumed 100 MHz, the
 * datasheet's reference), an interrupt handler, the hardware
 * timestamp counter input (the receive time is taken at the poll instead),
 * and the transmitter delay compensation for a CAN FD data phase (frames are
 * sent at the nominal rate only).
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can_port.hpp"
#include "hal/clock.hpp"
#include "hal/expected.hpp"

namespace hal::target {

/// Why a core refused to start.
enum class CtuCanError : std::uint8_t {
  kNoDevice = 1U,  ///< DEVICE_ID is not 0xCAFD: no controller at that address
  kBitTiming,      ///< the bit rate cannot be made from the clock
};

/// Stable lower-case name of an error, for messages.
[[nodiscard]] const char* ctucan_error_name(CtuCanError error);

/// The controller's fault confinement state (ISO 11898-1).
enum class FaultState : std::uint8_t {
  kErrorActive = 0U,
  kErrorPassive,
  kBusOff,
  kUnknown,  ///< no state bit set (QEMU's model does not implement the register)
};

/// Stable lower-case name of a fault confinement state.
[[nodiscard]] const char* fault_state_name(FaultState state);

/// Nominal bit timing in time quanta, as the BTR register takes it.
struct CtuCanBitTiming {
  std::uint32_t brp{0U};   ///< prescaler: one quantum = brp clock cycles
  std::uint32_t prop{0U};  ///< propagation segment
  std::uint32_t ph1{0U};   ///< phase segment 1
  std::uint32_t ph2{0U};   ///< phase segment 2
  std::uint32_t sjw{0U};   ///< synchronisation jump width
};

/**
 * @brief Bit timing for @p bitrate_bps from @p clock_hz with the sample point
 * near 80 % (CiA 301's recommendation for 1 Mbit/s is 75..90 %).
 */
[[nodiscard]] hal::Expected<CtuCanBitTiming, CtuCanError> ctucan_bit_timing(
    std::uint32_t clock_hz, std::uint32_t bitrate_bps);

/// TXT buffers of a core.
inline constexpr std::size_t kCtuCanTxBuffers = 4U;

/// Retransmissions of a frame before it is given up (SETTINGS.RTRTH, the
/// most it takes): an error frame and a lost arbitration each count one, so
/// a half that only lost arbitration to higher-priority frames is not
/// dropped early; 16 attempts at 1 Mbit/s are about 2.5 ms, after which the
/// channel's next half supersedes it. A frame given up is an error frame
/// (kErrTxTimeout) at the next receive().
inline constexpr std::uint32_t kTxRetransmitLimit = 15U;

/**
 * @brief TX_PRIORITY for the buffers @p waiting to be sent, each ranked by
 * @p queued_at (an order number that wraps): the first queued gets priority
 * 7, the next 6, and so on; buffers not waiting get 0. The controller sends
 * the waiting buffer of highest priority, so frames leave in the order they
 * were queued whichever buffer each took.
 */
[[nodiscard]] std::uint32_t tx_priority_word(
    const std::array<bool, kCtuCanTxBuffers>& waiting,
    const std::array<std::uint32_t, kCtuCanTxBuffers>& queued_at);

/// The datasheet's reference clock; a real board states its own.
inline constexpr std::uint32_t kCtuCanClockHz = 100'000'000U;

/// Frame and error counters as the controller keeps them.
struct CtuCanCounters {
  std::uint32_t rx_errors{0U};  ///< REC
  std::uint32_t tx_errors{0U};  ///< TEC
  std::uint32_t rx_frames{0U};  ///< RX_FR_CTR
  std::uint32_t tx_frames{0U};  ///< TX_FR_CTR
};

class CtuCanPort final : public hal::CanPort {
 public:
  /// The core whose registers start at @p core_base; receive times from @p clock.
  CtuCanPort(std::uintptr_t core_base, const hal::Clock& clock);

  /**
   * @brief Reset the core (MODE.RST), set the nominal bit timing for
   * @p bitrate_bps at @p clock_hz, accept every frame, enable it
   * (SETTINGS.ENA). After this the port is open.
   */
  [[nodiscard]] hal::Expected<void, CtuCanError> init(std::uint32_t clock_hz,
                                                      std::uint32_t bitrate_bps);

  /// DEVICE_ID register (0xCAFD for the controller; version in the upper half).
  [[nodiscard]] std::uint32_t device_id() const;

  /**
   * @brief Let every received frame raise the core's interrupt line
   * (INT_ENA_SET.RXI, unmasked in INT_MASK_CLR), to wake WFI (gic.hpp
   * routes the line). init() disables it again (the reset clears INT_ENA).
   * The line stays high until acknowledge_rx().
   */
  void enable_rx_wakeup();

  /**
   * @brief Clear the latched receive interrupt (write one to INT_STAT.RXI).
   * Call it before draining the RX FIFO with receive(): a frame stored after
   * the acknowledgement sets RXI again, so none is left without a wake-up;
   * one stored between the acknowledgement and the drain is drained and
   * costs at most one extra, empty wake-up.
   */
  void acknowledge_rx();

  /**
   * @brief A frame waits in the RX FIFO, or RXI is latched (a frame arrived
   * since the last acknowledge_rx()). Check both cores before sleeping:
   * QEMU's ctucan_pci drives its one PCI line from whichever core last
   * updated its interrupt state, so a register write to one core can lower
   * the line while the other still has RXI set; and a drain that stopped at
   * its bound leaves frames whose RXI was already acknowledged.
   */
  [[nodiscard]] bool rx_pending() const;

  [[nodiscard]] FaultState fault_state() const;
  [[nodiscard]] CtuCanCounters counters() const;

  /**
   * @brief Copy @p frame into a free TXT buffer and command it ready.
   * kTxFull when all four buffers are waiting or sending; kBusOff when the
   * controller is bus-off.
   */
  [[nodiscard]] hal::CanStatus send(const hal::CanFrame& frame) override;

  /**
   * @brief One frame from the RX FIFO, or kTimeout when it is empty. Only
   * @p timeout_us == 0 is supported (a poll): anything else is treated as 0.
   * A change of fault confinement state is returned first, as an error
   * frame (kErrController for error-passive, kErrBusOff, kErrRestarted);
   * then a rise of the controller's error counters (ERR_NORM, ERR_FD) since
   * the last receive, as one error frame (kErrProtocol | kErrBusError), as
   * SocketCAN reports every bus error with all error classes subscribed (on
   * a controller whose driver reports bus errors); then each frame the
   * controller gave up at the retransmit limit (kErrTxTimeout).
   */
  [[nodiscard]] hal::CanStatus receive(hal::RxFrame& out, std::uint32_t timeout_us) override;

  /**
   * @brief Standard-identifier filters, as SocketCanPort: up to kMaxFilters;
   * 0 receives everything. Up to three go to the controller's filters A, B
   * and C exactly; more set the range filter to the span they cover. Either
   * way every received frame is checked against the list in software too, so
   * the result is exact (and the same on QEMU, whose model has no filters).
   */
  [[nodiscard]] hal::CanStatus set_filters(const hal::CanFilter* filters,
                                           std::size_t count) override;

  /// Bus-off from the fault state; error frames = the controller's error counters.
  [[nodiscard]] hal::BusHealth health() const override;
  /// A frame is stamped when the main loop reads it from the RX buffer.
  [[nodiscard]] bool stamps_on_arrival() const override { return false; }

 private:
  [[nodiscard]] std::uint32_t reg(std::uintptr_t offset) const;
  void set_reg(std::uintptr_t offset, std::uint32_t value);
  [[nodiscard]] bool passes_filters(const hal::CanFrame& frame) const;
  [[nodiscard]] bool take_state_change(hal::RxFrame& out);
  [[nodiscard]] bool take_error_rise(hal::RxFrame& out);
  [[nodiscard]] bool take_tx_failure(hal::RxFrame& out);
  /// An error frame of @p error_class (hal::kErr...), received now.
  [[nodiscard]] hal::RxFrame error_frame(std::uint32_t error_class) const;
  /// The lowest TXT buffer free to refill, kCtuCanTxBuffers when none is.
  [[nodiscard]] static std::size_t free_buffer(std::uint32_t tx_status);
  void write_payload(std::uintptr_t txt, const hal::CanFrame& frame);
  /// TX_PRIORITY for @p buffer about to be queued behind those waiting.
  void rank_by_queue_order(std::uint32_t tx_status, std::size_t buffer);
  void note_tx_failed(std::size_t buffer);
  [[nodiscard]] std::uint32_t error_count() const;
  [[nodiscard]] hal::CanStatus read_one(hal::RxFrame& out);
  void note_overrun();

  std::uintptr_t base_;
  const hal::Clock& clock_;
  bool open_{false};
  std::uint32_t mode_{0U};  ///< MODE/SETTINGS as last written
  FaultState last_state_{FaultState::kErrorActive};
  std::uint32_t rx_overflows_{0U};
  std::uint32_t last_errors_{0U};  ///< ERR_NORM + ERR_FD at the last receive
  /// When each TXT buffer was last queued (an order number, wrapping).
  std::array<std::uint32_t, kCtuCanTxBuffers> tx_order_{};
  std::uint32_t next_tx_order_{0U};
  std::uint8_t tx_failed_seen_{0U};  ///< bit i: buffer i's failure counted
  std::uint32_t tx_failures_unreported_{0U};
  std::size_t filter_count_{0U};
  std::array<hal::CanFilter, hal::kMaxFilters> filters_{};
};

}  // namespace hal::target
