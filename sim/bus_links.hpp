/**
 * @file bus_links.hpp
 * @brief The field bus as the simulator uses it: both PLC channels in-process
 * on a virtual bus in virtual time (FastLink), or SocketCAN and
 * CLOCK_MONOTONIC against the PLC processes (RealLink).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "firmware/config/cell_config.hpp"
#include "firmware/tools/virtual_plc.hpp"
#include "hal/can_frame.hpp"
#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"

namespace sim {

/// The field bus as the simulator uses it, in virtual or in real time.
class BusLink {
 public:
  BusLink() = default;
  BusLink(const BusLink&) = delete;
  BusLink& operator=(const BusLink&) = delete;
  BusLink(BusLink&&) = delete;
  BusLink& operator=(BusLink&&) = delete;
  virtual ~BusLink() = default;
  /// Set up; @return false with @p error.
  virtual bool open(std::string& error) = 0;
  /// Time of cycle 0.
  [[nodiscard]] virtual std::uint64_t start_us() const = 0;
  /// Get to the release of the next cycle, planned at @p planned_us; its actual time in @p t_us.
  virtual bool wait_cycle(std::uint64_t planned_us, std::uint64_t& t_us) = 0;
  /// One frame received so far; false when none is left.
  virtual bool receive(hal::RxFrame& out) = 0;
  /// Send @p f (at @p at_us in virtual time; now in real time).
  virtual bool send(const hal::CanFrame& f, std::uint64_t at_us) = 0;
  /// Send a cycle's @p count frames in order, the first at @p at_us and
  /// each @p spacing_us after the one before in virtual time; in real time
  /// all now, together (one system call). @return whether all went
  virtual bool send_cycle(const hal::CanFrame* frames, std::size_t count, std::uint64_t at_us,
                          std::uint32_t spacing_us) {
    bool ok = true;
    for (std::size_t i = 0U; i < count; ++i) {
      ok = send(frames[i], at_us + i * spacing_us) && ok;
    }
    return ok;
  }
  /// Timestamp for the bus log of a frame sent at @p at_us.
  [[nodiscard]] virtual std::uint64_t log_sent_us(std::uint64_t at_us) const = 0;
  /// Timestamp for the bus log of a received frame.
  [[nodiscard]] virtual std::uint64_t log_received_us(const hal::RxFrame& rx) const = 0;
  /// Cycles the timer could not release on time (real time only).
  [[nodiscard]] virtual std::uint32_t missed() const { return 0U; }
  /**
   * @brief Listen to the internal link too (its verdict frames), for the
   * record only: the simulator never sends there. After open().
   * @return false with @p error when the link cannot be listened to
   */
  virtual bool tap_link(std::string& error) {
    error = "this link cannot listen to the internal link";
    return false;
  }
  /// One internal-link frame received so far (after tap_link()); false when none is left.
  virtual bool receive_link(hal::RxFrame& /*out*/) { return false; }
};

/// Both channels in-process on a virtual bus (plc::VirtualPlc), virtual time.
class FastLink final : public BusLink {
 public:
  FastLink(const plc::CellConfig& cell, std::uint32_t latency_us)
      : cell_{cell}, latency_us_{latency_us} {}
  bool open(std::string& error) override;
  [[nodiscard]] std::uint64_t start_us() const override;
  bool wait_cycle(std::uint64_t planned_us, std::uint64_t& t_us) override;
  bool receive(hal::RxFrame& out) override;
  bool send(const hal::CanFrame& f, std::uint64_t at_us) override;
  [[nodiscard]] std::uint64_t log_sent_us(std::uint64_t at_us) const override { return at_us; }
  [[nodiscard]] std::uint64_t log_received_us(const hal::RxFrame& rx) const override {
    return rx.rx_time_us;
  }
  bool tap_link(std::string& error) override;
  bool receive_link(hal::RxFrame& out) override;

 private:
  const plc::CellConfig& cell_;
  std::uint32_t latency_us_;
  std::unique_ptr<plc::VirtualPlc> plc_;
  hal::VirtualPort* port_{nullptr};
  hal::VirtualPort* link_tap_{nullptr};  ///< a listener on the virtual link; it never sends
};

/// SocketCAN and CLOCK_MONOTONIC: against the PLC processes.
class RealLink final : public BusLink {
 public:
  RealLink(std::string iface, std::uint32_t period_us)
      : iface_{std::move(iface)}, period_us_{period_us} {}
  bool open(std::string& error) override;
  [[nodiscard]] std::uint64_t start_us() const override { return start_us_; }
  bool wait_cycle(std::uint64_t planned_us, std::uint64_t& t_us) override;
  bool receive(hal::RxFrame& out) override;
  bool send(const hal::CanFrame& f, std::uint64_t at_us) override;
  bool send_cycle(const hal::CanFrame* frames, std::size_t count, std::uint64_t at_us,
                  std::uint32_t spacing_us) override;
  [[nodiscard]] std::uint64_t log_sent_us(std::uint64_t at_us) const override;
  [[nodiscard]] std::uint64_t log_received_us(const hal::RxFrame& rx) const override {
    return rx.rx_epoch_us;
  }
  [[nodiscard]] std::uint32_t missed() const override { return missed_; }

 private:
  std::string iface_;
  std::uint32_t period_us_;
  hal::SocketCanPort port_;
  hal::MonotonicClock clock_;
  hal::LinuxPeriodicTimer timer_;
  std::uint64_t start_us_{0U};
  std::uint32_t missed_{0U};
  std::uint32_t backlog_{0U};  ///< cycles still to run for the last release
  std::uint64_t last_deadline_us_{0U};
};

}  // namespace sim
