/**
 * @file main.cpp
 * @brief The flashed channel's program (both images): the board brought
 * up, the parameter block checked, then the cyclic executive for ever.
 *
 * The one loop: take the controller's received frames (the engine sends its
 * link verdict and STO half from there), let time pass, then the
 * self-tests and the UART log (FlashedPlc::pass(): not while a
 * decided cycle's STO half waits for the peer's verdict), then sleep in WFI
 * until the engine's next deadline, a received frame (the
 * controller's receive interrupt, forwarded by the GIC but never taken) or
 * the fallback poll, whichever is first.
 * A pass reads the counter twice: before the engine's step (the time of the
 * step and of every frame it drains) and after it (the step's duration, the
 * log's pacing and the next sleep). Under an emulator each read is a system
 * call of the host's, and a pass per received frame would otherwise pay
 * one for every frame and every reader. A frame's stamp is the time its pass
 * began: for one that waited in the FIFO, later than its arrival (as any
 * stamp taken when the frame is read); for one stored during the step,
 * earlier by at most the step's duration (its data look older, never
 * fresher, to SCT; two halves may look closer by that much to SRVT). A
 * board whose controller stamps frames itself would use those stamps
 * (QEMU's model writes zeros).
 * A fault of the core (an exception, among them an access to the unmapped
 * page below the stack), the stack found written into its last reserve at
 * the end of a pass, or a sweep of the image's CRC-32 over its code and
 * constants that no longer matches, halts it: its STO half stops, and the
 * drive times out into safe torque off SCT later. An image whose code or
 * constants do not match at boot is refused like a bad parameter block, and
 * so is one whose RAM failed start.S's test (firmware/target/ram_test.hpp).
 * While it runs, each pass also takes one step of the runtime RAM test
 * (target::ram_sweep_step(), a block of RAM marched and restored): a word
 * that does not keep what is written halts it.
 * The console is set up first (8N1, FIFO on), before anything is logged: a
 * PL011 leaves reset with its transmitter off.
 */
#include <cstddef>
#include <cstdint>

#include "firmware/config/param_image.hpp"
#include "firmware/engine/line_log.hpp"
#include "firmware/flashed/flashed_plc.hpp"
#include "firmware/flashed/image_check.hpp"
#include "firmware/target/image.hpp"
#include "firmware/target/runtime.hpp"
#include "firmware/target/virt_board.hpp"
#include "hal/byte_writer.hpp"
#include "hal/clock.hpp"
#include "hal/target/ctucan_port.hpp"
#include "hal/target/generic_timer.hpp"
#include "hal/target/gic.hpp"
#include "hal/target/pci_ecam.hpp"

namespace {

/// How often the controller's receive buffer is looked at when nothing is due
/// and its interrupt cannot wake the core (no interrupt pin, or not routed).
constexpr std::uint64_t kPoll_us = 2000U;
/**
 * The same with the receive interrupt routed: a received frame wakes the core
 * at once, so this poll only bounds how long a lost wake-up (a model or a
 * board that drops the line) could delay a frame. The engine's own next
 * deadline (its watchdog at most 1.5 T after the last decision) wakes the
 * core sooner at short cycles; 10 ms is half the longest cycle a
 * configuration may have (20 ms), and an idle bus costs a hundred wake-ups a
 * second instead of five hundred.
 */
constexpr std::uint64_t kFallbackPoll_us = 10'000U;
/**
 * The image's code and constants read per pass for their CRC-32 (never while
 * an STO half waits; the pass that ends such a wait reads again). A pass
 * comes at least every fallback poll after the last one's step, so a sweep
 * of channel B's 105,184 bytes takes at most 206 passes, about 2.1 s, and a
 * byte that changes behind the sweep is found by the end of the next: 4.1 s
 * at most (channel A's 64,976 bytes: 2.5 s). A table-driven CRC-32 costs
 * about 4 µs for 512 bytes on a Cortex-A53 at 1 GHz.
 */
constexpr std::size_t kImageSliceBytes = 512U;

/// The console line's rate: 115200 baud, 8N1, ten bit times a byte.
constexpr std::uint64_t kUartByte_ns = 86806U;
/// What the transmit FIFO holds (the PL011's is 32 bytes deep).
constexpr std::uint64_t kUartFifoBytes = 32U;

/**
 * The console as the event log's byte stream: what the line could have sent
 * since the last write, at most a FIFO's worth. A real UART's FIFO takes no
 * more; QEMU's takes everything at once and costs a system call a byte,
 * which paced like this stays a bounded share of the cycle.
 */
class ConsoleWriter final : public hal::ByteWriter {
 public:
  explicit ConsoleWriter(const hal::Clock& clock) : clock_{clock} {}

  [[nodiscard]] long try_write(const char* data, std::size_t size) override {
    const std::uint64_t now_ns = clock_.now_us() * 1000U;
    constexpr std::uint64_t kFifo_ns = kUartFifoBytes * kUartByte_ns;
    if (now_ns > kFifo_ns && line_free_ns_ < now_ns - kFifo_ns) {
      line_free_ns_ = now_ns - kFifo_ns;  // an idle line: the FIFO is empty
    }
    const std::uint64_t room =
        line_free_ns_ < now_ns ? (now_ns - line_free_ns_) / kUartByte_ns : 0U;
    const std::size_t n = room < size ? static_cast<std::size_t>(room) : size;
    const std::size_t taken = target::console().try_write(data, n);
    line_free_ns_ += taken * kUartByte_ns;
    return static_cast<long>(taken);
  }

 private:
  const hal::Clock& clock_;
  std::uint64_t line_free_ns_{0U};  ///< when the bytes taken so far are out
};

/// Let both cores' receive interrupts wake the core: true when routed.
bool route_rx_interrupt(const hal::target::PciDevice& dev, hal::target::CtuCanPort& core0,
                        hal::target::CtuCanPort& core1) {
  const std::uint8_t intx = hal::target::pci_host_intx(dev);
  if (intx == hal::target::kPciNoIntx) {
    return false;
  }
  if (!hal::target::gic_enable_interrupt(hal::target::kVirtGicdBase, target::kPcieIntaIntid + intx,
                                         hal::target::kGicWakePriority,
                                         hal::target::GicTrigger::kLevel)) {
    return false;
  }
  core0.enable_rx_wakeup();
  core1.enable_rx_wakeup();
  return true;
}

/// A frame to drain on either core (null: no controller, nothing to drain).
bool rx_waiting(const hal::target::CtuCanPort* field, const hal::target::CtuCanPort* link) {
  return field != nullptr && link != nullptr && (field->rx_pending() || link->rx_pending());
}

/// The CAN controller's two cores, or the name of what failed.
struct Controller {
  hal::target::CtuCanPort* field{nullptr};  ///< core 0: the field bus
  hal::target::CtuCanPort* link{nullptr};   ///< core 1: the internal link
  const char* fault{nullptr};
  bool rx_interrupt{false};  ///< a received frame wakes the core
};

/// The counter's time now: every call reads it afresh (the two reads of a
/// pass differ by the step's duration).
std::uint64_t read_now_us(const hal::Clock& counter) {
  return counter.now_us();
}

/// @p rx_clock stamps the received frames (the loop's time of the pass).
Controller start_controller(const hal::Clock& rx_clock) {
  hal::target::PciWindow window{target::kPciWindowBase, target::kPciWindowEnd};
  const hal::Expected<hal::target::PciDevice, hal::target::PciError> dev =
      hal::target::pci_enable_device(target::kEcamBase, target::kCtuVendor, target::kCtuCanDevice,
                                     window);
  if (!dev) {
    return Controller{nullptr, nullptr, hal::target::pci_error_name(dev.error())};
  }
  const auto base = static_cast<std::uintptr_t>(dev.value().bar_address[target::kCoresBar]);
  static hal::target::CtuCanPort core0{base, rx_clock};
  static hal::target::CtuCanPort core1{base + target::kCoreStride, rx_clock};
  const hal::Expected<void, hal::target::CtuCanError> up0 =
      core0.init(hal::target::kCtuCanClockHz, target::kBitrateBps);
  if (!up0) {
    return Controller{nullptr, nullptr, hal::target::ctucan_error_name(up0.error())};
  }
  const hal::Expected<void, hal::target::CtuCanError> up1 =
      core1.init(hal::target::kCtuCanClockHz, target::kBitrateBps);
  if (!up1) {
    return Controller{nullptr, nullptr, hal::target::ctucan_error_name(up1.error())};
  }
  const bool rx_interrupt = route_rx_interrupt(dev.value(), core0, core1);
  return Controller{&core0, &core1, nullptr, rx_interrupt};
}

/// Start the engine, or refuse with what failed: the image's own code and
/// constants (checked first thing, @p image_intact), the RAM start.S
/// tested (@p ram), the clock, the controller, the parameter block (boot()
/// names it).
void start_plc(plc::FlashedPlc& plc, bool image_intact, target::RamVerdict ram,
               const hal::target::GenericTimerClock& clock, const Controller& can,
               plc::ChannelId id) {
  if (!image_intact) {
    // Not the code the build made: nothing it would compute can be trusted.
    plc.refuse("image", "crc", clock.now_us());
  } else if (ram != target::RamVerdict::kPassed) {
    // Variables and stacks in memory that does not keep what is written.
    plc.refuse("ram", target::ram_verdict_name(ram), clock.now_us());
  } else if (!clock.frequency_plausible()) {
    // Every SCT, SRVT, deadline and discrepancy time would be scaled by it.
    plc.refuse("clock", "counter_frequency", clock.now_us());
  } else if (can.fault != nullptr || can.field == nullptr || can.link == nullptr) {
    plc.refuse("can_controller", can.fault != nullptr ? can.fault : "none", clock.now_us());
  } else {
    // A refused boot leaves the channel sending nothing (the drives hold
    // safe torque off) with the fault logged every second: the loop is the
    // same, and boot() has logged why.
    (void)plc.boot(target::param_block(), target::param_block_bytes(), id, target::image_core(),
                   *can.field, *can.link, clock.now_us());
  }
}

/// A step of the runtime RAM test; a word that does not keep what is
/// written, or a round that lost its place, halts the core.
void ram_sweep_step_or_halt() {
  const std::uintptr_t fault = target::ram_sweep_step();
  if (fault == target::kRamSweepPlaceLost) {
    target::panic("ram: the runtime test's position names no block");
  }
  if (fault == target::kRamSweepBackupChanged) {
    target::panic("ram: the backup changed while its block was marched");
  }
  if (fault != 0U) {
    target::panic_at("ram: a word does not keep what is written: ", fault);
  }
}

/// The board's part of each pass (FlashedPlc::pass() calls it in order).
class BoardLoop final : public plc::BoardPass {
 public:
  BoardLoop(plc::FlashedPlc& plc, plc::LineLog& log, plc::ImageCheck& image, bool image_intact,
            bool ram_tested, const hal::Clock& clock, hal::VirtualClock& pass_time,
            plc::FlashedPlc::Health& health)
      : plc_{plc},
        log_{log},
        image_{image},
        image_intact_{image_intact},
        ram_tested_{ram_tested},
        clock_{clock},
        pass_time_{pass_time},
        health_{health} {}

 private:
  std::uint64_t after_step(std::uint64_t now_us) override {
    const std::uint64_t stepped_us = read_now_us(clock_);
    pass_time_.advance_to(stepped_us);
    const std::uint64_t took_us = stepped_us - now_us;
    if (took_us > health_.longest_step_us) {
      health_.longest_step_us = static_cast<std::uint32_t>(took_us);
    }
    if (!target::stack_reserve_intact()) {
      target::panic("stack overflow: its last reserve is written");
    }
    return stepped_us;
  }

  void background(std::uint64_t stepped_us) override {
    self_tests(stepped_us);
    scan_and_log(stepped_us);
  }

  /// The image's CRC slice and a step of the runtime RAM test, each halting
  /// the core on a fault, their time since @p stepped_us into the health.
  void self_tests(std::uint64_t stepped_us) {
    // An image refused at boot keeps naming why instead.
    if (image_intact_ && image_.slice() == plc::ImageCheck::Result::kCorrupt) {
      target::panic("image_crc: the code or its constants changed");
    }
    if (ram_tested_) {
      ram_sweep_step_or_halt();
    }
    const std::uint64_t took_us = read_now_us(clock_) - stepped_us;
    if (took_us > health_.longest_background_us) {
      health_.longest_background_us = static_cast<std::uint32_t>(took_us);
    }
  }

  /// The stack scan when a health record is due, then the log to the UART.
  void scan_and_log(std::uint64_t stepped_us) {
    if (plc_.health_due(stepped_us)) {  // the scan reads the whole painted stack
      health_.stack_high_water_bytes = target::stack_high_water_bytes();
    }
    if (plc_.drain(log_, health_, stepped_us)) {
      health_.longest_step_us = 0U;
      health_.longest_background_us = 0U;
    }
    (void)log_.flush();  // a full UART keeps the rest for the next pass
  }

  plc::FlashedPlc& plc_;
  plc::LineLog& log_;
  plc::ImageCheck& image_;
  bool image_intact_;
  bool ram_tested_;
  const hal::Clock& clock_;
  hal::VirtualClock& pass_time_;
  plc::FlashedPlc::Health& health_;
};

}  // namespace

extern "C" void target_main() {
  target::console().init();
  // Before anything else of the image runs that need not (only start.S and
  // the console did).
  static plc::ImageCheck image{target::checked_image(), target::checked_image_bytes(),
                               target::recorded_image_crc(), kImageSliceBytes};
  const bool image_intact = image.whole_intact();
  static hal::target::GenericTimerClock clock;
  clock.enable_wakeup(hal::target::kVirtGicdBase, hal::target::kVirtGiccBase);
  // The time of the current pass, for the ports' receive stamps and the console.
  static hal::VirtualClock pass;
  pass.advance_to(clock.now_us());
  static ConsoleWriter uart{pass};
  const plc::ChannelId id = target::image_channel();
  static plc::LineLog log{uart, id == plc::ChannelId::kA ? 'a' : 'b'};
  static plc::FlashedPlc plc;

  const Controller can = start_controller(pass);
  const std::uint64_t poll_us = can.rx_interrupt ? kFallbackPoll_us : kPoll_us;
  // The record read once, for the refusal and for the runtime RAM test,
  // which follows only start.S's pass: an image refused for its RAM keeps
  // naming that fault instead of halting on it.
  const target::RamVerdict ram = target::ram_test_result();
  start_plc(plc, image_intact, ram, clock, can, id);
  plc::FlashedPlc::Health health{};
  BoardLoop board{plc,   log,  image, image_intact, ram == target::RamVerdict::kPassed,
                  clock, pass, health};
  for (;;) {  // the cyclic executive: the MCU's whole life
    const std::uint64_t now = read_now_us(clock);
    pass.advance_to(now);
    if (can.field != nullptr && can.link != nullptr) {
      // Acknowledged before the drain: a frame stored from here on latches
      // the interrupt again, so none waits for the fallback poll.
      can.field->acknowledge_rx();
      can.link->acknowledge_rx();
    }
    // The step, then the board's figures, then (not while the cycle's STO
    // half waits) its self-tests and log.
    const std::uint64_t stepped = plc.pass(can.field, can.link, now, board);
    const std::uint64_t due = plc.next_deadline_us(now);
    const std::uint64_t poll = stepped + poll_us;
    const std::uint64_t until = due < poll ? due : poll;
    if (!can.rx_interrupt) {
      (void)clock.wait_until(until);  // early or cut short: the next pass judges the time
    } else if (!rx_waiting(can.field, can.link)) {
      // A frame stored after this check raises the line, and WFI does not
      // sleep on a pending interrupt: none is missed between check and sleep.
      clock.sleep_until_event(stepped, until);
    }
  }
}
