/**
 * @file virtual_bus.hpp
 * @brief A deterministic CAN bus in virtual time, for tests and fast simulation.
 *
 * Several nodes attach ports. A frame sent by one node is delivered to every
 * other node after a fixed latency; deliveries are ordered by time, then by
 * CAN priority (lower identifier first, a standard frame before an extended
 * one with the same base identifier), then in sending order. Fault hooks,
 * chosen per COB-ID, drop, delay, duplicate, reorder or bit-flip frames as
 * they are sent; inject() puts a frame from an outside transmitter on the
 * bus. Fixed storage throughout: nothing is allocated.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can_port.hpp"
#include "hal/clock.hpp"

namespace hal {

inline constexpr std::size_t kMaxVirtualNodes = 8U;
inline constexpr std::size_t kMaxPendingFrames = 512U;
inline constexpr std::size_t kNodeQueueFrames = 256U;
inline constexpr std::size_t kMaxFaultRules = 16U;
/// FaultRule::cob_id that matches every frame.
inline constexpr std::uint32_t kAnyCobId = 0xFFFFFFFFU;

/// What a fault hook does to a matching frame.
enum class FaultKind : std::uint8_t {
  kDrop,       ///< never delivered
  kDelay,      ///< delivered param microseconds late
  kDuplicate,  ///< delivered, and again param microseconds later
  kReorder,    ///< held back and delivered just after the next frame sent
  kFlipBit,    ///< data bit param (0 = bit 0 of byte 0) inverted
};

/// A fault hook: applies to frames with cob_id, after `skip` of them passed.
struct FaultRule {
  std::uint32_t cob_id{kAnyCobId};
  FaultKind kind{FaultKind::kDrop};
  std::uint32_t param{0U};
  std::uint32_t skip{0U};   ///< matching frames left alone first
  std::uint32_t count{0U};  ///< frames affected then; 0 = all that follow
};

class VirtualBus;

/// One node's port on the virtual bus.
class VirtualPort final : public CanPort {
 public:
  [[nodiscard]] CanStatus send(const CanFrame& frame) override;
  /// Delivers due frames, moving the bus's clock up to now + timeout if needed.
  [[nodiscard]] CanStatus receive(RxFrame& out, std::uint32_t timeout_us) override;
  [[nodiscard]] CanStatus set_filters(const CanFilter* filters, std::size_t count) override;
  [[nodiscard]] BusHealth health() const override { return health_; }
  [[nodiscard]] bool stamps_on_arrival() const override { return stamps_on_arrival_; }
  /// Say the stamps are read times, as a controller's driver that stamps a
  /// frame when it reads it (the flashed front end's CAN driver): for tests.
  void stamp_as_read() { stamps_on_arrival_ = false; }
  /// Frames waiting in this node's receive queue.
  [[nodiscard]] std::size_t queued() const { return size_; }

 private:
  friend class VirtualBus;
  void take(const RxFrame& rx);  // called by the bus on delivery
  [[nodiscard]] bool passes(const CanFrame& f) const;

  VirtualBus* bus_{nullptr};
  std::size_t index_{0U};
  std::array<RxFrame, kNodeQueueFrames> queue_{};
  std::size_t head_{0U};
  std::size_t size_{0U};
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t filter_count_{0U};
  BusHealth health_{};
  bool stamps_on_arrival_{true};
};

/// The bus itself: owns the ports, the pending frames and the clock.
class VirtualBus {
 public:
  /// @param latency_us time from send to delivery of every frame
  explicit VirtualBus(std::uint32_t latency_us = 0U) : latency_us_{latency_us} {}

  /// Change the send-to-delivery time of frames sent from now on.
  void set_latency_us(std::uint32_t latency_us) { latency_us_ = latency_us; }

  /// A new node's port; nullptr when kMaxVirtualNodes are attached.
  [[nodiscard]] VirtualPort* attach();

  /// Add a fault hook; false when kMaxFaultRules are set.
  [[nodiscard]] bool add_fault(const FaultRule& rule);
  void clear_faults();
  /// Frames a fault hook has acted on so far.
  [[nodiscard]] std::uint32_t faults_applied() const { return faults_applied_; }

  /**
   * @brief A frame from a transmitter outside the nodes (delivered to all
   * ports) at @p at_us, not earlier than now. No fault hook applies.
   * @return false when the pending queue is full
   */
  [[nodiscard]] bool inject(const CanFrame& frame, std::uint64_t at_us);

  /// Deliver every frame due up to @p t_us, in order, and move the clock there.
  void advance_to(std::uint64_t t_us);

  /// Delivery time of the next pending frame; UINT64_MAX when none.
  [[nodiscard]] std::uint64_t next_delivery_us() const;

  [[nodiscard]] VirtualClock& clock() { return clock_; }
  [[nodiscard]] const VirtualClock& clock() const { return clock_; }

  /// Frames lost because the pending queue was full.
  [[nodiscard]] std::uint32_t overflows() const { return overflows_; }

 private:
  friend class VirtualPort;
  static constexpr std::size_t kExternal = kMaxVirtualNodes;

  struct Pending {
    std::uint64_t at_us{0U};
    std::uint64_t seq{0U};
    std::size_t sender{0U};
    CanFrame frame{};
  };

  [[nodiscard]] bool submit(std::size_t sender, const CanFrame& frame);
  [[nodiscard]] bool enqueue(std::size_t sender, const CanFrame& frame, std::uint64_t at_us);
  [[nodiscard]] FaultRule* matching_rule(const CanFrame& frame);
  [[nodiscard]] std::size_t next_index() const;
  void deliver_next();

  std::uint32_t latency_us_;
  VirtualClock clock_{};
  std::array<VirtualPort, kMaxVirtualNodes> ports_{};
  std::size_t port_count_{0U};
  std::array<Pending, kMaxPendingFrames> pending_{};
  std::size_t pending_count_{0U};
  std::uint64_t seq_{0U};
  std::array<FaultRule, kMaxFaultRules> rules_{};
  std::array<std::uint32_t, kMaxFaultRules> rule_seen_{};
  std::size_t rule_count_{0U};
  std::uint32_t faults_applied_{0U};
  bool holding_{false};
  Pending held_{};
  std::uint32_t overflows_{0U};
};

}  // namespace hal
